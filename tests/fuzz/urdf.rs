//! Target `urdf`: gripper descriptions through urdf-rs and
//! [`gripper_from_robot`], as the simulated gripper loads them.
//!
//! Inputs are the shipped URDF with hostile limit values, renamed or
//! retyped joints and XML-significant edits, plus random text. A file that
//! loads gives a finite, positive jaw opening; one that does not gets an
//! error naming it.

use std::path::Path;

use darling_grasp::ros::gripper_sim::urdf::gripper_from_robot;
use proptest::prelude::*;
use proptest::sample::select;

use crate::generators::{apply_text_edits, text_edits};
use crate::{check, check_reason, fuzz};

const SHIPPED: &str = include_str!("../../urdf/parallel_jaw_gripper.urdf");

const XML_DICTIONARY: &[&str] = &[
    "<",
    ">",
    "/>",
    "</joint>",
    "<joint name=\"left_finger_joint\" type=\"prismatic\">",
    "\"",
    "'",
    "=",
    "&amp;",
    "&bogus;",
    "<![CDATA[",
    "]]>",
    "<!--",
    "-->",
    "<?xml version=\"1.0\"?>",
    "<!DOCTYPE r [<!ENTITY e \"x\">]>",
    "&e;",
    "\u{0}",
    "\u{feff}",
    "type=\"fixed\"",
    "<limit lower=\"0\" upper=\"NaN\"/>",
    "<robot>",
    "</robot>",
];

const NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e999",
    "0",
    "-0",
    "0.019",
    "0.0190000001",
    "-0.019",
    "",
    "x",
    "0x13",
    "1 2",
    "5e-324",
    "0.019.",
    "+0.019",
];

/// The shipped file with attribute values and names replaced.
fn edited_shipped() -> impl Strategy<Value = String> {
    let replacement = prop_oneof![
        (select(&["lower=\"0.0\"", "upper=\"0.019\""][..]), select(NUMBERS)).prop_map(|(attr, n)| (
            attr.to_owned(),
            format!("{}\"{n}\"", &attr[..attr.find('"').expect("quoted")])
        )),
        select(
            &[
                ("type=\"prismatic\"", "type=\"revolute\""),
                ("type=\"prismatic\"", "type=\"continuous\""),
                ("type=\"prismatic\"", "type=\"bogus\""),
                ("left_finger_joint", "left_finger_joint2"),
                ("right_finger_joint", "left_finger_joint"),
                (
                    "<parent link=\"gripper_base\"/>",
                    "<parent link=\"left_finger\"/>"
                ),
                ("<limit", "<nolimit"),
                ("</robot>", ""),
            ][..]
        )
        .prop_map(|(a, b)| (a.to_owned(), b.to_owned())),
    ];
    prop::collection::vec((replacement, any::<bool>()), 1..4).prop_map(|edits| {
        let mut text = SHIPPED.to_owned();
        for ((from, to), all) in edits {
            text = if all {
                text.replace(&from, &to)
            } else {
                text.replacen(&from, &to, 1)
            };
        }
        text
    })
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        1 => Just(SHIPPED.to_owned()),
        4 => edited_shipped(),
        4 => (edited_shipped(), text_edits(XML_DICTIONARY)).prop_map(|(t, e)| apply_text_edits(&t, &e)),
        1 => any::<String>(),
    ]
}

#[test]
fn urdf() {
    let path = Path::new("fuzz/gripper.urdf");
    fuzz("urdf", text(), |text| {
        let robot = match urdf_rs::read_from_string(&text) {
            Ok(r) => r,
            Err(e) => {
                return check(!e.to_string().trim().is_empty(), || {
                    "empty URDF parse error".into()
                });
            }
        };
        match gripper_from_robot(&robot, path) {
            Ok(g) => {
                let w = g.jaw_opening_m();
                check(w.is_finite() && w > 0.0, || format!("jaw opening {w}"))
            }
            Err(e) => check_reason(&e.to_string(), &["fuzz/gripper.urdf"]),
        }
    });
}
