//! The Rust mirrors in `darling_grasp::ros::msgs` must match the interface
//! files in `msg/darling_grasp_msgs` field by field: CDR is positional, so a
//! drifted field decodes garbage instead of failing.
//!
//! The test parses the `.msg`/`.srv` files, serializes a sample of each Rust
//! type through a recording serde serializer, and compares names, order,
//! types and constants.

use std::path::PathBuf;

use darling_grasp::ros::msgs::{
    GraspCandidate, GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome,
};
use darling_grasp::ros::std_msgs::Time;
use serde::Serialize;

mod ros_schema;
use ros_schema::{Shape, shape_of};

/// A field as the interface file declares it.
#[derive(Debug, Clone, PartialEq)]
struct IdlField {
    name: String,
    ty: String,
}

/// Fields and constants of one message (or one half of a service).
#[derive(Debug, Default)]
struct IdlMessage {
    fields: Vec<IdlField>,
    constants: Vec<(String, String, String)>,
}

fn interface_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("msg/darling_grasp_msgs")
}

fn parse_idl(text: &str) -> Vec<IdlMessage> {
    let mut parts = vec![IdlMessage::default()];
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if line == "---" {
            parts.push(IdlMessage::default());
            continue;
        }
        let (ty, rest) = line.split_once(char::is_whitespace).expect("type and name");
        let rest = rest.trim();
        let current = parts.last_mut().unwrap();
        if let Some((name, value)) = rest.split_once('=') {
            current
                .constants
                .push((ty.to_owned(), name.trim().to_owned(), value.trim().to_owned()));
        } else {
            assert!(
                !rest.contains(char::is_whitespace),
                "default values are not used in these interfaces: {raw}"
            );
            current.fields.push(IdlField {
                name: rest.to_owned(),
                ty: ty.to_owned(),
            });
        }
    }
    parts
}

fn read_idl(rel: &str) -> Vec<IdlMessage> {
    let path = interface_dir().join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_idl(&text)
}

/// The shape an IDL type must serialize to; nested package types are looked up.
fn idl_shape(ty: &str) -> Shape {
    if let Some(elem) = ty.strip_suffix("[]") {
        return Shape::Seq(Box::new(idl_shape(elem)));
    }
    match ty {
        "bool" => Shape::Bool,
        "uint8" | "byte" | "char" => Shape::U8,
        "uint32" => Shape::U32,
        "int32" => Shape::I32,
        "uint64" => Shape::U64,
        "float64" => Shape::F64,
        "string" => Shape::Str,
        "builtin_interfaces/Time" => {
            Shape::Struct(vec![("sec".into(), Shape::I32), ("nanosec".into(), Shape::U32)])
        }
        "GraspCandidate" => fields_shape(&read_idl("msg/GraspCandidate.msg")[0]),
        other => panic!("interface type {other} is not known to this test; add it"),
    }
}

fn fields_shape(m: &IdlMessage) -> Shape {
    Shape::Struct(
        m.fields
            .iter()
            .map(|f| (f.name.clone(), idl_shape(&f.ty)))
            .collect(),
    )
}

fn assert_same(file: &str, idl: &IdlMessage, sample: &impl Serialize) {
    let want = fields_shape(idl);
    let got = shape_of(sample);
    let (Shape::Struct(want_fields), Shape::Struct(got_fields)) = (&want, &got) else {
        panic!("{file}: not a struct");
    };
    for (i, pair) in want_fields.iter().zip(got_fields.iter()).enumerate() {
        assert_eq!(pair.0, pair.1, "{file}: field #{i} differs (file vs Rust)");
    }
    assert_eq!(
        want_fields.len(),
        got_fields.len(),
        "{file}: field count differs: file {want_fields:?}, Rust {got_fields:?}"
    );
}

fn sample_candidate() -> GraspCandidate {
    GraspCandidate {
        orientation: "z_up".into(),
        approach: "z".into(),
        feasible: true,
        p_lower: 0.7,
        p_upper: 0.9,
        support: 12,
        evidence: GraspCandidate::EVIDENCE_SOURCE,
    }
}

#[test]
fn grasp_outcome_matches_msg() {
    let idl = read_idl("msg/GraspOutcome.msg");
    assert_eq!(idl.len(), 1);
    let sample = GraspOutcome {
        stamp: Time { sec: 1, nanosec: 2 },
        object_extents: vec![0.01, 0.02, 0.03],
        ..GraspOutcome::default()
    };
    assert_same("GraspOutcome.msg", &idl[0], &sample);
}

#[test]
fn grasp_candidate_matches_msg() {
    let idl = read_idl("msg/GraspCandidate.msg");
    assert_same("GraspCandidate.msg", &idl[0], &sample_candidate());
    let file: Vec<(String, String, String)> = idl[0].constants.clone();
    let rust: Vec<(String, String, String)> = [
        ("EVIDENCE_FLEET", GraspCandidate::EVIDENCE_FLEET),
        ("EVIDENCE_SOURCE", GraspCandidate::EVIDENCE_SOURCE),
    ]
    .iter()
    .map(|(n, v)| ("uint8".to_owned(), (*n).to_owned(), v.to_string()))
    .collect();
    assert_eq!(file, rust);
}

#[test]
fn grasp_feasibility_matches_srv() {
    let idl = read_idl("srv/GraspFeasibility.srv");
    assert_eq!(idl.len(), 2, "a .srv has a request and a response");
    let request = GraspFeasibilityRequest {
        object_extents: vec![0.01, 0.02, 0.03],
        ..Default::default()
    };
    assert_same("GraspFeasibility.srv request", &idl[0], &request);
    let response = GraspFeasibilityResponse {
        candidates: vec![sample_candidate()],
        ..Default::default()
    };
    assert_same("GraspFeasibility.srv response", &idl[1], &response);
}

#[test]
fn grasp_feasibility_status_constants_match_srv() {
    let idl = read_idl("srv/GraspFeasibility.srv");
    let rust: &[(&str, u8)] = &[
        ("STATUS_OK", GraspFeasibilityResponse::STATUS_OK),
        ("STATUS_BAD_EXTENTS", GraspFeasibilityResponse::STATUS_BAD_EXTENTS),
        (
            "STATUS_UNKNOWN_ORIENTATION",
            GraspFeasibilityResponse::STATUS_UNKNOWN_ORIENTATION,
        ),
        (
            "STATUS_UNKNOWN_APPROACH",
            GraspFeasibilityResponse::STATUS_UNKNOWN_APPROACH,
        ),
        ("STATUS_UNAVAILABLE", GraspFeasibilityResponse::STATUS_UNAVAILABLE),
        (
            "STATUS_UNKNOWN_MODE",
            GraspFeasibilityResponse::STATUS_UNKNOWN_MODE,
        ),
        ("STATUS_BAD_SOURCE", GraspFeasibilityResponse::STATUS_BAD_SOURCE),
        (
            "STATUS_UNKNOWN_SOURCE",
            GraspFeasibilityResponse::STATUS_UNKNOWN_SOURCE,
        ),
    ];
    let file: Vec<(String, u8)> = idl[1]
        .constants
        .iter()
        .map(|(ty, name, value)| {
            assert_eq!(ty, "uint8", "{name}");
            (name.clone(), value.parse().expect("uint8 constant"))
        })
        .collect();
    let rust: Vec<(String, u8)> = rust.iter().map(|(n, v)| ((*n).to_owned(), *v)).collect();
    assert_eq!(file, rust);
    let modes: Vec<(String, String, String)> = [
        ("MODE_EXPLOIT", GraspFeasibilityRequest::MODE_EXPLOIT),
        ("MODE_LEARN", GraspFeasibilityRequest::MODE_LEARN),
    ]
    .iter()
    .map(|(n, v)| ("uint8".to_owned(), (*n).to_owned(), v.to_string()))
    .collect();
    assert_eq!(idl[0].constants, modes);
}

#[test]
fn the_parser_sees_every_field() {
    // Guards the test itself: a comment-stripping bug would make it vacuous.
    let idl = read_idl("msg/GraspOutcome.msg");
    let names: Vec<&str> = idl[0].fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "stamp",
            "source",
            "trial_id",
            "orientation",
            "approach",
            "object_extents",
            "success"
        ]
    );
}
