//! The Rust mirrors in `darling_grasp::ros::msgs` must match the interface
//! files in `msg/darling_grasp_msgs` field by field: CDR is positional, so a
//! drifted field decodes garbage instead of failing.
//!
//! The test parses the `.msg`/`.srv` files, serializes a sample of each Rust
//! type through a recording serde serializer, and compares names, order,
//! types and constants. It also computes each interface's REP 2011 type hash
//! from the files, as rosidl does, and compares it with the hash the Rust
//! type announces on its endpoints.

use std::path::PathBuf;

use darling_grasp::ros::msgs::{
    GraspCandidate, GraspFeasibilityRequest, GraspFeasibilityResponse, GraspOutcome,
};
use darling_grasp::ros::std_msgs::Time;
use ros2_client::TypeHash;
use serde::Serialize;
use sha2::{Digest, Sha256};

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

// REP 2011 type hashes. rosidl (rosidl_generator_type_description) hashes
// the JSON of a type's description (its fields and every type it refers to,
// sorted by name; no constants, no comments, no default values) with SHA-256
// and writes `RIHS01_<hex>` into the installed `share/<pkg>/<msg|srv>/*.json`.

/// The field type id of `type_description_interfaces/msg/FieldType` and the
/// full name of the nested type, if any.
fn field_type(ty: &str) -> (u32, String) {
    if let Some(elem) = ty.strip_suffix("[]") {
        let (id, nested) = field_type(elem);
        assert!(id < 48, "nested sequences are not ROS types: {ty}");
        return (id + 144, nested); // unbounded sequence
    }
    assert!(
        !ty.contains(['[', '<', '=']),
        "arrays, bounded sequences and bounded strings are not used here; add {ty}"
    );
    let id = match ty {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        nested => return (1, nested_name(nested)),
    };
    (id, String::new())
}

/// `pkg/msg/T` of a nested field type (`pkg/T`, or `T` of this package).
fn nested_name(ty: &str) -> String {
    match ty.split_once('/') {
        Some((pkg, name)) => format!("{pkg}/msg/{name}"),
        None => format!("{}/msg/{ty}", darling_grasp::ros::msgs::PACKAGE),
    }
}

/// The fields of a type a described type refers to.
fn referenced_fields(type_name: &str) -> Vec<IdlField> {
    let field = |name: &str, ty: &str| IdlField {
        name: name.into(),
        ty: ty.into(),
    };
    match type_name.split_once("/msg/") {
        Some(("builtin_interfaces", "Time")) => {
            vec![field("sec", "int32"), field("nanosec", "uint32")]
        }
        Some((pkg, name)) if pkg == darling_grasp::ros::msgs::PACKAGE => {
            read_idl(&format!("msg/{name}.msg")).remove(0).fields
        }
        _ => panic!("referenced type {type_name} is not known to this test; add it"),
    }
}

fn description_json(type_name: &str, fields: &[IdlField]) -> String {
    assert!(
        !fields.is_empty(),
        "{type_name}: empty messages get a dummy field; add it"
    );
    let fields: Vec<String> = fields
        .iter()
        .map(|f| {
            let (id, nested) = field_type(&f.ty);
            format!(
                "{{\"name\": \"{}\", \"type\": {{\"type_id\": {id}, \"capacity\": 0, \
                 \"string_capacity\": 0, \"nested_type_name\": \"{nested}\"}}}}",
                f.name
            )
        })
        .collect();
    format!(
        "{{\"type_name\": \"{type_name}\", \"fields\": [{}]}}",
        fields.join(", ")
    )
}

/// The RIHS01 hash of `type_name` with `fields`, as rosidl computes it.
fn rihs01(type_name: &str, fields: &[IdlField]) -> String {
    let mut referenced = std::collections::BTreeMap::new();
    let mut todo: Vec<String> = fields.iter().map(|f| field_type(&f.ty).1).collect();
    while let Some(name) = todo.pop() {
        if name.is_empty() || referenced.contains_key(&name) {
            continue;
        }
        let nested = referenced_fields(&name);
        todo.extend(nested.iter().map(|f| field_type(&f.ty).1));
        referenced.insert(name.clone(), description_json(&name, &nested));
    }
    let json = format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        description_json(type_name, fields),
        referenced.into_values().collect::<Vec<_>>().join(", ")
    );
    let digest = Sha256::digest(json.as_bytes());
    let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
    format!("RIHS01_{hex}")
}

fn announced(hash: Option<TypeHash>, what: &str) -> String {
    hash.unwrap_or_else(|| panic!("{what} announces no type hash"))
        .to_string()
}

#[test]
fn the_hash_is_rosidls() {
    // Guards the test itself: the hash of builtin_interfaces/msg/Time that
    // rosidl writes into every description referring to it.
    let time = referenced_fields("builtin_interfaces/msg/Time");
    assert_eq!(
        rihs01("builtin_interfaces/msg/Time", &time),
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
    );
}

#[test]
fn grasp_outcome_type_hash_matches_msg() {
    let idl = read_idl("msg/GraspOutcome.msg");
    assert_eq!(
        announced(GraspOutcome::type_name().type_hash(), "GraspOutcome"),
        rihs01("darling_grasp_msgs/msg/GraspOutcome", &idl[0].fields)
    );
}

#[test]
fn grasp_feasibility_type_hashes_match_srv() {
    let idl = read_idl("srv/GraspFeasibility.srv");
    let service = GraspFeasibilityResponse::service_type_name();
    assert_eq!(
        announced(service.request_type_hash(), "GraspFeasibility_Request"),
        rihs01("darling_grasp_msgs/srv/GraspFeasibility_Request", &idl[0].fields)
    );
    assert_eq!(
        announced(service.response_type_hash(), "GraspFeasibility_Response"),
        rihs01("darling_grasp_msgs/srv/GraspFeasibility_Response", &idl[1].fields)
    );
}

#[test]
fn type_hashes_parse_and_encode_as_rmw_does() {
    let text = "RIHS01_92b0bc89da15031008c28301031e8a15c39b1958935a3bf21bfc891a457238ca";
    let hash = TypeHash::parse(text).expect("a valid hash");
    assert_eq!(hash.to_string(), text);
    assert_eq!(hash, TypeHash::rihs01(text));
    // rmw_dds_common::encode_type_hash_for_user_data_qos
    assert_eq!(hash.user_data(), format!("typehash={text};").into_bytes());
    for bad in [
        String::new(),
        "RIHS01_".to_owned(),
        text[..text.len() - 1].to_owned(),
        format!("{text}0"),
        text.replace("RIHS01", "RIHS02"),
        text.replace('a', "A"),
        text.replace('9', "g"),
    ] {
        assert!(TypeHash::parse(&bad).is_err(), "{bad}");
    }
    assert!(ros2_client::type_hash::builtin("rcl_interfaces::msg::dds_::ParameterEvent_").is_some());
    assert_eq!(
        ros2_client::type_hash::builtin("std_msgs::msg::dds_::String_"),
        None
    );
}
