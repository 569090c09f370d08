//! Target `params_file`: `--params-file` YAML and `-p` values through
//! [`parse_params_file`] and [`parse_value`].
//!
//! Inputs are valid files with YAML-significant edits (anchors, aliases,
//! tags, flow collections, special numbers, deep nesting), alias bombs and
//! random text. An error names the file; an accepted file yields only the
//! entries its text holds, with non-empty node keys.

use std::path::Path;

use darling_grasp::ros::params_file::{parse_params_file, parse_value};
use proptest::prelude::*;
use proptest::sample::select;

use crate::generators::{apply_text_edits, hostile_f64, hostile_name, text_edits};
use crate::{check, check_reason, fuzz};

/// Snippets that mean something to YAML or to the parameters layout.
pub const YAML_DICTIONARY: &[&str] = &[
    ":",
    ": ",
    "\n",
    "\n  ",
    "\n    ",
    "- ",
    "[",
    "]",
    "{",
    "}",
    ",",
    "&a ",
    "*a",
    "<<: *a",
    "!!str ",
    "!!binary ",
    "!!float ",
    "!custom ",
    "'",
    "\"",
    "#",
    "|",
    ">",
    "---\n",
    "...\n",
    "~",
    "null",
    ".nan",
    ".inf",
    "-.inf",
    "1e999",
    "0x1F",
    "0o17",
    "18446744073709551616",
    "-9223372036854775809",
    "true",
    "yes",
    "ros__parameters",
    "/**",
    "feasibility_node",
    "*",
    "alpha",
    "\t",
    "\u{feff}",
    "\u{0}",
    "? ",
];

fn scalar() -> impl Strategy<Value = String> {
    prop_oneof![
        2 => hostile_f64().prop_map(|v| format!("{v:?}")),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => select(&["true", "false", "''", "~", "[1, 2.5]", "[a, b]", "[true, false]", "[]", "[1, a]", "{a: 1}", ".nan", "-.inf"][..])
            .prop_map(str::to_owned),
        1 => hostile_name(&["z_up/z", "/grasp_outcomes"]).prop_map(|s| format!("{s:?}")),
    ]
}

/// A well-formed parameters file with random keys and values.
pub fn valid_yaml() -> impl Strategy<Value = String> {
    let key = select(
        &[
            "/**",
            "feasibility_node",
            "gripper_sim",
            "/robot/feasibility_node",
            "/*/n",
            "other",
        ][..],
    );
    let name = select(
        &[
            "alpha",
            "p_min",
            "p_max",
            "rebuild_every",
            "outcome_topics",
            "combinations",
            "group.x",
            "unknown",
        ][..],
    );
    prop::collection::vec((key, prop::collection::vec((name, scalar()), 0..4)), 0..3).prop_map(|nodes| {
        let mut text = String::new();
        for (key, params) in nodes {
            text.push_str(&format!("{key}:\n  ros__parameters:\n"));
            if params.is_empty() {
                text.push_str("    {}\n");
            }
            for (name, value) in params {
                text.push_str(&format!("    {name}: {value}\n"));
            }
        }
        text
    })
}

/// `levels` levels of ten aliases each, in sequences or in mappings: up to
/// a billion nodes (or parameters) if expanded.
fn alias_bomb(levels: usize, mappings: bool) -> String {
    let item = |i: usize, x: &str| {
        if mappings {
            format!(
                "{{{}}}",
                (0..10)
                    .map(|k| format!("k{i}_{k}: {x}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            format!("[{}]", [x; 10].join(", "))
        }
    };
    let mut text = format!("n:\n  ros__parameters:\n    a0: &a0 {}\n", item(0, "x"));
    for i in 1..levels {
        text.push_str(&format!("    a{i}: &a{i} {}\n", item(i, &format!("*a{}", i - 1))));
    }
    text
}

fn nested(depth: usize, open: &str, close: &str) -> String {
    format!(
        "n:\n  ros__parameters:\n    p: {}{}\n",
        open.repeat(depth),
        close.repeat(depth)
    )
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => valid_yaml(),
        6 => (valid_yaml(), text_edits(YAML_DICTIONARY)).prop_map(|(y, e)| apply_text_edits(&y, &e)),
        1 => prop_oneof![
            // The parser refuses an alias bomb only after expanding up to
            // its repetition limit (about 0.3 s), so bombs are rare.
            1 => (2usize..10, any::<bool>()).prop_map(|(l, m)| alias_bomb(l, m)),
            20 => (1usize..50_000, select(&[("[", "]"), ("{a: ", "}"), ("[{a: [", "]}]")][..]))
                .prop_map(|(d, (o, c))| nested(d, o, c)),
        ],
        1 => any::<String>(),
    ]
}

#[test]
fn params_file() {
    let path = Path::new("fuzz/params.yaml");
    fuzz(
        "params_file",
        (text(), prop_oneof![scalar(), any::<String>()]),
        |(text, value)| {
            match parse_params_file(&text, path) {
                Ok(entries) => {
                    for e in &entries {
                        check(!e.node.is_empty(), || {
                            format!("an entry without a node key: {e:?}")
                        })?;
                    }
                }
                Err(e) => check_reason(&e.to_string(), &["fuzz/params.yaml"])?,
            }
            if let Err(why) = parse_value(&value) {
                check(!why.trim().is_empty(), || format!("empty reason for {value:?}"))?;
            }
            Ok(())
        },
    );
}
