//! ROS 2 parameter files (`--params-file`) and `-p` values, parsed from YAML.
//!
//! The layout is the standard one: `node_key: ros__parameters: {name: value}`,
//! where `node_key` is a node name, a fully qualified name, or a pattern with
//! `*`/`**` (`/**` for every node). Keys may nest (`/ns: node: ros__parameters:`),
//! and nested parameter maps flatten to dotted names (`group.name`), as rcl does.

use std::path::{Path, PathBuf};

use ros2_client::ParameterValue;
use serde_yaml_ng::Value;

/// A parameters file that is not valid.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("parameters file {path}: {why}")]
pub struct ParamsFileError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub why: String,
}

/// One `name: value` for the nodes matching `node`.
#[derive(Debug, Clone, PartialEq)]
pub struct FileParam {
    /// Node key or pattern, as written (nested keys joined with `/`).
    pub node: String,
    /// Parameter name, dotted for nested maps.
    pub name: String,
    /// The value.
    pub value: ParameterValue,
}

/// Parses the text of a parameters file; `path` is only used in messages.
pub fn parse_params_file(text: &str, path: &Path) -> Result<Vec<FileParam>, ParamsFileError> {
    let err = |why: String| ParamsFileError {
        path: path.to_owned(),
        why,
    };
    let doc = parse_yaml(text).map_err(err)?;
    let mut out = Vec::new();
    match doc {
        Value::Mapping(_) => walk_nodes(&doc, "", &mut out).map_err(err)?,
        Value::Null => {}
        _ => return Err(err("expected a mapping of node names at the top level".into())),
    }
    Ok(out)
}

fn walk_nodes(v: &Value, node: &str, out: &mut Vec<FileParam>) -> Result<(), String> {
    let Value::Mapping(map) = v else {
        return Err(format!(
            "under '{node}': expected a mapping with 'ros__parameters'"
        ));
    };
    for (k, child) in map {
        let key = key_string(k)?;
        if key == "ros__parameters" {
            if node.is_empty() {
                return Err("'ros__parameters' must be under a node name".into());
            }
            flatten_params(child, node, "", out)?;
        } else {
            let joined = if node.is_empty() {
                key
            } else {
                format!("{}/{}", node.trim_end_matches('/'), key.trim_start_matches('/'))
            };
            walk_nodes(child, &joined, out)?;
        }
    }
    Ok(())
}

fn flatten_params(v: &Value, node: &str, prefix: &str, out: &mut Vec<FileParam>) -> Result<(), String> {
    let Value::Mapping(map) = v else {
        return Err(format!(
            "'{node}: ros__parameters' must be a mapping of names to values"
        ));
    };
    for (k, child) in map {
        let name = if prefix.is_empty() {
            key_string(k)?
        } else {
            format!("{prefix}.{}", key_string(k)?)
        };
        if let Value::Mapping(_) = child {
            flatten_params(child, node, &name, out)?;
        } else {
            let value = from_yaml(child).map_err(|why| format!("parameter '{name}' of '{node}': {why}"))?;
            out.push(FileParam {
                node: node.to_owned(),
                name,
                value,
            });
        }
    }
    Ok(())
}

fn key_string(k: &Value) -> Result<String, String> {
    match k {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.to_string()),
        Value::Bool(b) => Ok(b.to_string()),
        _ => Err(format!("keys must be names, found {k:?}")),
    }
}

/// Parses a `-p name:=value` value with YAML rules, as rcl does:
/// `true` is a bool, `3` an integer, `0.5` a double, `[a, b]` an array,
/// anything else a string.
pub fn parse_value(text: &str) -> Result<ParameterValue, String> {
    match parse_yaml(text)? {
        // An empty value is the empty string, not "no value".
        Value::Null if text.trim().is_empty() => Ok(ParameterValue::String(String::new())),
        v => from_yaml(&v),
    }
}

/// Deepest nesting of `[`/`{` accepted, the YAML parser's own recursion limit.
const MAX_FLOW_DEPTH: usize = 128;

/// Parses YAML text, refusing deep flow nesting before the parser sees it.
///
/// The parser stops at its recursion limit, but only after a scan whose
/// time grows with the square of the nesting depth: 40 KB of `[` took
/// minutes. Brackets are counted even inside quotes, so a string value
/// holding more than [`MAX_FLOW_DEPTH`] unmatched `[` is refused too.
fn parse_yaml(text: &str) -> Result<Value, String> {
    let mut depth = 0usize;
    for b in text.bytes() {
        match b {
            b'[' | b'{' => depth += 1,
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => continue,
        }
        if depth > MAX_FLOW_DEPTH {
            return Err(format!("'[' and '{{' nested deeper than {MAX_FLOW_DEPTH} levels"));
        }
    }
    serde_yaml_ng::from_str(text).map_err(|e| e.to_string())
}

fn from_yaml(v: &Value) -> Result<ParameterValue, String> {
    Ok(match v {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => ParameterValue::Integer(i),
            None => ParameterValue::Double(n.as_f64().ok_or("number out of range")?),
        },
        Value::String(s) => ParameterValue::String(s.clone()),
        Value::Sequence(items) => array_from_yaml(items)?,
        Value::Null => return Err("no value (null)".into()),
        Value::Mapping(_) => return Err("a mapping is not a parameter value".into()),
        Value::Tagged(t) => from_yaml(&t.value)?,
    })
}

fn array_from_yaml(items: &[Value]) -> Result<ParameterValue, String> {
    let values: Vec<ParameterValue> = items.iter().map(from_yaml).collect::<Result<_, _>>()?;
    let all = |f: fn(&ParameterValue) -> bool| values.iter().all(f);
    if values.is_empty() {
        return Err("an empty array has no element type; give at least one element".into());
    }
    if all(|v| matches!(v, ParameterValue::Boolean(_))) {
        return Ok(ParameterValue::BooleanArray(
            values
                .iter()
                .filter_map(|v| {
                    if let ParameterValue::Boolean(b) = v {
                        Some(*b)
                    } else {
                        None
                    }
                })
                .collect(),
        ));
    }
    if all(|v| matches!(v, ParameterValue::Integer(_))) {
        return Ok(ParameterValue::IntegerArray(
            values
                .iter()
                .filter_map(|v| {
                    if let ParameterValue::Integer(i) = v {
                        Some(*i)
                    } else {
                        None
                    }
                })
                .collect(),
        ));
    }
    if all(|v| matches!(v, ParameterValue::Integer(_) | ParameterValue::Double(_))) {
        return Ok(ParameterValue::DoubleArray(
            values
                .iter()
                .filter_map(|v| match v {
                    ParameterValue::Integer(i) => Some(*i as f64),
                    ParameterValue::Double(d) => Some(*d),
                    _ => None,
                })
                .collect(),
        ));
    }
    if all(|v| matches!(v, ParameterValue::String(_))) {
        return Ok(ParameterValue::StringArray(
            values
                .iter()
                .filter_map(|v| {
                    if let ParameterValue::String(s) = v {
                        Some(s.clone())
                    } else {
                        None
                    }
                })
                .collect(),
        ));
    }
    Err("array elements must all be bools, all numbers or all strings".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values() {
        assert_eq!(parse_value("true"), Ok(ParameterValue::Boolean(true)));
        assert_eq!(parse_value("7"), Ok(ParameterValue::Integer(7)));
        assert_eq!(parse_value("0.5"), Ok(ParameterValue::Double(0.5)));
        assert_eq!(parse_value("'7'"), Ok(ParameterValue::String("7".into())));
        assert_eq!(
            parse_value("/grasp_outcomes"),
            Ok(ParameterValue::String("/grasp_outcomes".into()))
        );
        assert_eq!(parse_value(""), Ok(ParameterValue::String(String::new())));
        assert_eq!(
            parse_value("[1, 2.5]"),
            Ok(ParameterValue::DoubleArray(vec![1.0, 2.5]))
        );
        assert!(parse_value("[1, a]").is_err());
        assert!(parse_value("[]").is_err());
        assert!(parse_value("{a: 1}").is_err());
        assert!(
            parse_value(&"[".repeat(40_000))
                .unwrap_err()
                .contains("nested deeper")
        );
        assert_eq!(
            parse_value(&format!("{}1{}", "[".repeat(128), "]".repeat(128))).unwrap_err(),
            "array elements must all be bools, all numbers or all strings"
        );
    }

    #[test]
    fn nested_layouts_flatten() {
        let text = "/robots:\n  feasibility_node:\n    ros__parameters:\n      alpha: 0.5\n      \
                    group:\n        depth: 3\n";
        let got = parse_params_file(text, Path::new("f.yaml")).unwrap();
        assert_eq!(
            got,
            vec![
                FileParam {
                    node: "/robots/feasibility_node".into(),
                    name: "alpha".into(),
                    value: ParameterValue::Double(0.5)
                },
                FileParam {
                    node: "/robots/feasibility_node".into(),
                    name: "group.depth".into(),
                    value: ParameterValue::Integer(3)
                },
            ]
        );
    }

    #[test]
    fn malformed_files_name_the_problem() {
        for (text, needle) in [
            ("- a\n- b\n", "top level"),
            ("n:\n  ros__parameters: 3\n", "mapping of names"),
            ("ros__parameters:\n  a: 1\n", "under a node name"),
            ("n:\n  ros__parameters:\n    a: [1, x]\n", "parameter 'a'"),
            ("n: [unclosed\n", "f.yaml"),
            // Regression: 40,000 levels took the parser minutes to refuse.
            (
                &format!("n:\n  ros__parameters:\n    p: {}\n", "[{a: ".repeat(20_000)),
                "nested deeper",
            ),
        ] {
            let err = parse_params_file(text, Path::new("f.yaml")).unwrap_err();
            assert!(err.to_string().contains(needle), "{text:?}: {err}");
        }
    }
}
