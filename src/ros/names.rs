//! ROS 2 name rules: validation and expansion of topic, service and node names.
//!
//! The nodes resolve every name to an absolute one themselves, because
//! ros2-client maps a relative name in the root namespace to `rt//name`,
//! which never matches what rclpy or rclcpp publish.

/// A name that breaks the ROS 2 naming rules.
#[derive(Debug, Clone, thiserror::Error, PartialEq, Eq)]
#[non_exhaustive]
pub enum NameError {
    /// Node names are one token of letters, digits and `_`, not starting with a digit.
    #[error("invalid node name '{0}': use letters, digits and '_', not starting with a digit")]
    BadNodeName(String),
    /// Namespaces are absolute paths of valid tokens.
    #[error("invalid namespace '{0}': expected '/' or an absolute path like /robot_1")]
    BadNamespace(String),
    /// Topic and service names are paths of valid tokens.
    #[error(
        "invalid topic or service name '{0}': expected tokens of letters, digits and '_' \
         separated by single '/', no trailing '/'"
    )]
    BadName(String),
}

fn is_token(t: &str) -> bool {
    let mut chars = t.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `name` is a valid node base name.
pub fn is_valid_node_name(name: &str) -> bool {
    is_token(name)
}

/// Checks an absolute namespace and returns it without a trailing `/`.
pub fn validate_namespace(ns: &str) -> Result<String, NameError> {
    if ns == "/" {
        return Ok("/".to_owned());
    }
    let trimmed = ns.strip_suffix('/').unwrap_or(ns);
    match trimmed.strip_prefix('/') {
        Some(rest) if rest.split('/').all(is_token) => Ok(trimmed.to_owned()),
        _ => Err(NameError::BadNamespace(ns.to_owned())),
    }
}

/// Expands `name` against `namespace` (absolute) and the node's own name, as rcl
/// does: `/a` stays, `a` becomes `<ns>/a`, `~` and `~/a` refer to the node.
pub fn resolve_name(name: &str, namespace: &str, node_name: &str) -> Result<String, NameError> {
    let ns = if namespace == "/" { "" } else { namespace };
    let full = if name == "~" {
        format!("{ns}/{node_name}")
    } else if let Some(rest) = name.strip_prefix("~/") {
        format!("{ns}/{node_name}/{rest}")
    } else if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("{ns}/{name}")
    };
    match full.strip_prefix('/') {
        Some(rest) if rest.split('/').all(is_token) => Ok(full),
        _ => Err(NameError::BadName(name.to_owned())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolution() {
        assert_eq!(resolve_name("t", "/", "n").unwrap(), "/t");
        assert_eq!(resolve_name("t/u", "/ns", "n").unwrap(), "/ns/t/u");
        assert_eq!(resolve_name("~/p", "/ns", "n").unwrap(), "/ns/n/p");
        assert_eq!(resolve_name("/abs", "/ns", "n").unwrap(), "/abs");
        for bad in ["", "/", "a//b", "a/", "1a", "a-b", "a b"] {
            assert!(resolve_name(bad, "/", "n").is_err(), "{bad:?}");
        }
    }

    #[test]
    fn namespaces_and_node_names() {
        assert_eq!(validate_namespace("/a/b/").unwrap(), "/a/b");
        assert_eq!(validate_namespace("/").unwrap(), "/");
        assert!(validate_namespace("a").is_err());
        assert!(validate_namespace("/a//b").is_err());
        assert!(is_valid_node_name("feasibility_node"));
        assert!(!is_valid_node_name("2nd"));
        assert!(!is_valid_node_name(""));
    }
}
