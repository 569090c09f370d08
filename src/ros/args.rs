//! The ROS 2 command line, parsed the way rcl parses it.
//!
//! ros2-client reads no command line, yet users expect every ROS 2 node to
//! honour `--ros-args -r __ns:=/robot -r __node:=name -r from:=to -p name:=value
//! --params-file file.yaml` and the `ROS_*` environment variables. This module
//! is pure: [`parse`] turns arguments into [`RosArgs`], and
//! [`RosArgs::resolve`] combines them with the environment and the contents
//! of parameter files (read through a caller-supplied function) into a
//! [`NodeSetup`]. Every error says which argument was wrong and why.

use std::path::{Path, PathBuf};

use ros2_client::ParameterValue;

use super::names::{NameError, is_valid_node_name, resolve_name, validate_namespace};
use super::params_file::{ParamsFileError, parse_params_file, parse_value};

/// What went wrong on the command line or in the environment.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum RosArgsError {
    /// An argument outside `--ros-args` that the node does not take.
    #[error(
        "unknown argument '{0}': this node takes no arguments of its own; \
         ROS arguments go after --ros-args (see --help)"
    )]
    UnknownArgument(String),
    /// An argument inside `--ros-args` that ROS 2 does not define.
    #[error("unknown ROS argument '{0}' (expected -r, -p, --params-file, --log-level, ...)")]
    UnknownRosArgument(String),
    /// A flag that needs a value came last.
    #[error("ROS argument '{0}' needs a value")]
    MissingValue(String),
    /// A ROS 2 argument this node does not implement.
    #[error("ROS argument '{flag}' is not supported by this node: {why}")]
    Unsupported {
        /// The flag.
        flag: String,
        /// Why it is not supported.
        why: &'static str,
    },
    /// A `-r` rule without `:=`, or with empty sides.
    #[error("bad remapping rule '{0}': expected from:=to or node:from:=to")]
    BadRemap(String),
    /// A `-p` assignment without `:=`.
    #[error("bad parameter assignment '{0}': expected name:=value or node:name:=value")]
    BadParam(String),
    /// A `-p` value that is not a valid parameter value.
    #[error("bad value in parameter assignment '{assignment}': {why}")]
    BadParamValue {
        /// The whole assignment.
        assignment: String,
        /// What is wrong with the value.
        why: String,
    },
    /// An invalid name in `__ns`, `__node` or a remapping rule.
    #[error("in '{argument}': {source}")]
    BadName {
        /// The argument that held the name.
        argument: String,
        /// What is wrong with it.
        source: NameError,
    },
    /// A `--log-level` that is not debug, info, warn, error or fatal.
    #[error("bad log level '{0}': expected debug, info, warn, error or fatal")]
    BadLogLevel(String),
    /// `ROS_DOMAIN_ID` is not an integer in [0, 232].
    #[error("ROS_DOMAIN_ID='{0}' is not an integer in [0, 232]")]
    BadDomainId(String),
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` has a value this node cannot honour.
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE='{0}' is not supported \
         (expected SUBNET, LOCALHOST or SYSTEM_DEFAULT)"
    )]
    BadDiscoveryRange(String),
    /// A parameters file could not be read.
    #[error("cannot read parameters file {path}: {why}")]
    ParamsFileRead {
        /// The file.
        path: PathBuf,
        /// The I/O error, as text.
        why: String,
    },
    /// A parameters file could not be parsed.
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
}

/// Log severity, as `--log-level` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LogLevel {
    /// Everything.
    Debug,
    /// Normal operation.
    Info,
    /// Something unexpected that the node handled.
    Warn,
    /// Something failed.
    Error,
    /// The node cannot go on.
    Fatal,
}

impl LogLevel {
    fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Some(Self::Debug),
            "info" => Some(Self::Info),
            "warn" | "warning" => Some(Self::Warn),
            "error" => Some(Self::Error),
            "fatal" => Some(Self::Fatal),
            _ => None,
        }
    }
}

/// A `-r` rule, as given.
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    /// The node the rule is limited to, if any (`node:from:=to`).
    pub node: Option<String>,
    /// Name to replace.
    pub from: String,
    /// Replacement.
    pub to: String,
}

/// One source of parameter values, in command-line order.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamSource {
    /// `-p [node:]name:=value`.
    Assignment {
        /// Node pattern the assignment is limited to, if any.
        node: Option<String>,
        /// Parameter name.
        name: String,
        /// Its value.
        value: ParameterValue,
    },
    /// `--params-file FILE`.
    File(PathBuf),
}

/// The parsed command line, before the environment and files are consulted.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// `-h`/`--help` was given outside `--ros-args`.
    pub help: bool,
    /// Remapping rules, including `__ns`/`__node`, in order.
    pub remaps: Vec<Remap>,
    /// Parameter sources, in order; later ones win.
    pub params: Vec<ParamSource>,
    /// `--log-level`, if given.
    pub log_level: Option<LogLevel>,
    /// `--enable-rosout-logs` / `--disable-rosout-logs` (default on).
    pub rosout_logs: Option<bool>,
    /// `--enable-stdout-logs` / `--disable-stdout-logs` (default on).
    pub stdout_logs: Option<bool>,
}

/// Parses the arguments after the program name.
///
/// Outside `--ros-args ... [--]` only `-h`/`--help` is accepted; everything
/// else is an error naming the argument.
pub fn parse<I, S>(args: I) -> Result<RosArgs, RosArgsError>
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let args: Vec<String> = args.into_iter().map(|a| a.as_ref().to_owned()).collect();
    let mut out = RosArgs::default();
    let mut in_ros = false;
    let mut i = 0;
    while i < args.len() {
        let arg = args[i].as_str();
        i += 1;
        if arg == "--ros-args" {
            in_ros = true;
            continue;
        }
        if !in_ros {
            match arg {
                "-h" | "--help" => out.help = true,
                _ => return Err(RosArgsError::UnknownArgument(arg.to_owned())),
            }
            continue;
        }
        let mut value = |flag: &str| -> Result<String, RosArgsError> {
            let v = args
                .get(i)
                .cloned()
                .ok_or_else(|| RosArgsError::MissingValue(flag.to_owned()))?;
            i += 1;
            Ok(v)
        };
        match arg {
            "--" => in_ros = false,
            "-r" | "--remap" => out.remaps.push(parse_remap(&value(arg)?)?),
            "-p" | "--param" => out.params.push(parse_assignment(&value(arg)?)?),
            "--params-file" => out.params.push(ParamSource::File(PathBuf::from(value(arg)?))),
            "--log-level" => {
                let v = value(arg)?;
                // `logger:=level` sets one logger; only the level matters here.
                let level = v.rsplit_once(":=").map_or(v.as_str(), |(_, l)| l);
                out.log_level = Some(LogLevel::parse(level).ok_or(RosArgsError::BadLogLevel(v.clone()))?);
            }
            "--enable-rosout-logs" => out.rosout_logs = Some(true),
            "--disable-rosout-logs" => out.rosout_logs = Some(false),
            "--enable-stdout-logs" => out.stdout_logs = Some(true),
            "--disable-stdout-logs" => out.stdout_logs = Some(false),
            "--enable-external-lib-logs" | "--disable-external-lib-logs" => {}
            "-e" | "--enclave" => {
                return Err(RosArgsError::Unsupported {
                    flag: arg.to_owned(),
                    why: "DDS security enclaves are not implemented",
                });
            }
            "--log-config-file" | "--log-file-name" => {
                return Err(RosArgsError::Unsupported {
                    flag: arg.to_owned(),
                    why: "logging goes to stderr and /rosout only",
                });
            }
            _ => return Err(RosArgsError::UnknownRosArgument(arg.to_owned())),
        }
    }
    Ok(out)
}

fn parse_remap(rule: &str) -> Result<Remap, RosArgsError> {
    let (lhs, to) = rule
        .split_once(":=")
        .ok_or_else(|| RosArgsError::BadRemap(rule.to_owned()))?;
    let (node, from) = match lhs.split_once(':') {
        Some((node, from)) => (Some(node.to_owned()), from),
        None => (None, lhs),
    };
    if from.is_empty() || to.is_empty() || node.as_deref() == Some("") {
        return Err(RosArgsError::BadRemap(rule.to_owned()));
    }
    Ok(Remap {
        node,
        from: from.to_owned(),
        to: to.to_owned(),
    })
}

fn parse_assignment(assignment: &str) -> Result<ParamSource, RosArgsError> {
    let (lhs, text) = assignment
        .split_once(":=")
        .ok_or_else(|| RosArgsError::BadParam(assignment.to_owned()))?;
    let (node, name) = match lhs.rsplit_once(':') {
        Some((node, name)) => (Some(node.to_owned()), name),
        None => (None, lhs),
    };
    if name.is_empty() || node.as_deref() == Some("") {
        return Err(RosArgsError::BadParam(assignment.to_owned()));
    }
    let value = parse_value(text).map_err(|why| RosArgsError::BadParamValue {
        assignment: assignment.to_owned(),
        why,
    })?;
    Ok(ParamSource::Assignment {
        node,
        name: name.to_owned(),
        value,
    })
}

/// How far DDS discovery reaches (`ROS_AUTOMATIC_DISCOVERY_RANGE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Every interface (the ROS 2 default).
    Subnet,
    /// Only this host: DDS uses the loopback interface alone.
    Localhost,
}

/// The `ROS_*` environment variables that shape a node.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosEnv {
    /// `ROS_DOMAIN_ID`.
    pub domain_id: Option<String>,
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE`.
    pub discovery_range: Option<String>,
    /// `ROS_LOCALHOST_ONLY` (the older spelling of LOCALHOST).
    pub localhost_only: Option<String>,
}

impl RosEnv {
    /// Reads the variables of this process.
    pub fn from_process() -> Self {
        let var = |k: &str| std::env::var(k).ok();
        Self {
            domain_id: var("ROS_DOMAIN_ID"),
            discovery_range: var("ROS_AUTOMATIC_DISCOVERY_RANGE"),
            localhost_only: var("ROS_LOCALHOST_ONLY"),
        }
    }

    fn domain_id(&self) -> Result<u16, RosArgsError> {
        match self.domain_id.as_deref().map(str::trim) {
            None | Some("") => Ok(0),
            Some(s) => s
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or_else(|| RosArgsError::BadDomainId(s.to_owned())),
        }
    }

    fn discovery_range(&self) -> Result<DiscoveryRange, RosArgsError> {
        match self.discovery_range.as_deref().map(str::trim) {
            None | Some("") | Some("SYSTEM_DEFAULT") => {
                if self.localhost_only.as_deref() == Some("1") {
                    Ok(DiscoveryRange::Localhost)
                } else {
                    Ok(DiscoveryRange::Subnet)
                }
            }
            Some("SUBNET") => Ok(DiscoveryRange::Subnet),
            Some("LOCALHOST") => Ok(DiscoveryRange::Localhost),
            Some(other) => Err(RosArgsError::BadDiscoveryRange(other.to_owned())),
        }
    }
}

/// Everything a node needs from its command line and environment.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSetup {
    /// Node base name, after `__node`.
    pub node_name: String,
    /// Namespace, after `__ns`; absolute.
    pub namespace: String,
    /// Parameter overrides for this node, in order; later ones win.
    pub parameters: Vec<(String, ParameterValue)>,
    /// DDS domain.
    pub domain_id: u16,
    /// Discovery reach.
    pub discovery: DiscoveryRange,
    /// Minimum level of messages logged.
    pub log_level: LogLevel,
    /// Whether to publish log messages on /rosout.
    pub rosout_logs: bool,
    /// Whether to print log messages on stderr.
    pub stdout_logs: bool,
    /// Topic and service remapping rules for this node: (absolute from, absolute to).
    remaps: Vec<(String, String)>,
}

impl RosArgs {
    /// Combines the arguments with the environment and parameter files.
    ///
    /// `read` returns the text of a parameters file; it is a parameter so that
    /// this stays testable without files.
    pub fn resolve(
        &self,
        default_node_name: &str,
        env: &RosEnv,
        read: impl Fn(&Path) -> std::io::Result<String>,
    ) -> Result<NodeSetup, RosArgsError> {
        let applies = |node: &Option<String>| node.as_deref().is_none_or(|n| n == default_node_name);
        let bad_name = |r: &Remap, source| RosArgsError::BadName {
            argument: format!("{}:={}", r.from, r.to),
            source,
        };

        let mut node_name = default_node_name.to_owned();
        let mut namespace = "/".to_owned();
        // rcl: the first matching rule wins, so only the first __node/__ns counts.
        let (mut named, mut spaced) = (false, false);
        for r in self.remaps.iter().filter(|r| applies(&r.node)) {
            match r.from.as_str() {
                "__node" | "__name" if !named => {
                    if !is_valid_node_name(&r.to) {
                        return Err(bad_name(r, NameError::BadNodeName(r.to.clone())));
                    }
                    node_name = r.to.clone();
                    named = true;
                }
                "__ns" if !spaced => {
                    namespace = validate_namespace(&r.to).map_err(|e| bad_name(r, e))?;
                    spaced = true;
                }
                _ => {}
            }
        }
        let fqn = if namespace == "/" {
            format!("/{node_name}")
        } else {
            format!("{namespace}/{node_name}")
        };

        let mut remaps = Vec::new();
        for r in self.remaps.iter().filter(|r| applies(&r.node)) {
            if r.from.starts_with("__") {
                continue;
            }
            let from = resolve_name(&r.from, &namespace, &node_name).map_err(|e| bad_name(r, e))?;
            let to = resolve_name(&r.to, &namespace, &node_name).map_err(|e| bad_name(r, e))?;
            remaps.push((from, to));
        }

        let mut parameters = Vec::new();
        for source in &self.params {
            match source {
                ParamSource::Assignment { node, name, value } => {
                    if node.as_deref().is_none_or(|n| node_pattern_matches(n, &fqn)) {
                        parameters.push((name.clone(), value.clone()));
                    }
                }
                ParamSource::File(path) => {
                    let text = read(path).map_err(|e| RosArgsError::ParamsFileRead {
                        path: path.clone(),
                        why: e.to_string(),
                    })?;
                    for entry in parse_params_file(&text, path)? {
                        if node_pattern_matches(&entry.node, &fqn) {
                            parameters.push((entry.name, entry.value));
                        }
                    }
                }
            }
        }

        Ok(NodeSetup {
            node_name,
            namespace,
            parameters,
            domain_id: env.domain_id()?,
            discovery: env.discovery_range()?,
            log_level: self.log_level.unwrap_or(LogLevel::Info),
            rosout_logs: self.rosout_logs.unwrap_or(true),
            stdout_logs: self.stdout_logs.unwrap_or(true),
            remaps,
        })
    }
}

impl NodeSetup {
    /// The node's fully qualified name, e.g. `/robot1/feasibility_node`.
    pub fn fully_qualified_name(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.node_name)
        } else {
            format!("{}/{}", self.namespace, self.node_name)
        }
    }

    /// Resolves a topic or service name as rcl does: expand it against the
    /// namespace (`~` is the node's own name), then apply the first matching
    /// remapping rule. The result is absolute.
    pub fn resolve(&self, name: &str) -> Result<String, NameError> {
        let full = resolve_name(name, &self.namespace, &self.node_name)?;
        Ok(self
            .remaps
            .iter()
            .find(|(from, _)| *from == full)
            .map_or(full, |(_, to)| to.clone()))
    }

    /// The last override for `name`, if any.
    pub fn parameter(&self, name: &str) -> Option<&ParameterValue> {
        self.parameters
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }
}

/// Whether a parameters-file node key matches a fully qualified node name.
///
/// As in rcl: a key without a leading `/` is taken from the root; `*`
/// matches one name token and `**` any number of tokens (including none).
///
/// Matched token by token over a table rather than by backtracking, so a
/// key with many `**` costs `O(pattern tokens × name tokens)`, not an
/// exponential search.
pub fn node_pattern_matches(pattern: &str, fqn: &str) -> bool {
    let n: Vec<&str> = fqn.trim_start_matches('/').split('/').collect();
    // matched[j]: the pattern tokens so far match the first j name tokens.
    let mut matched = vec![false; n.len() + 1];
    matched[0] = true;
    for token in pattern.trim_start_matches('/').split('/') {
        let mut next = vec![false; n.len() + 1];
        for j in 0..=n.len() {
            next[j] = match token {
                "**" => matched[j] || (j > 0 && next[j - 1]),
                "*" => j > 0 && matched[j - 1],
                t => j > 0 && matched[j - 1] && n[j - 1] == t,
            };
        }
        matched = next;
    }
    matched[n.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn no_files(_: &Path) -> std::io::Result<String> {
        Err(std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }

    fn setup(args: &[&str]) -> NodeSetup {
        parse(args)
            .unwrap()
            .resolve("feasibility_node", &RosEnv::default(), no_files)
            .unwrap()
    }

    #[test]
    fn defaults_without_arguments() {
        let s = setup(&[]);
        assert_eq!(s.fully_qualified_name(), "/feasibility_node");
        assert_eq!(s.domain_id, 0);
        assert_eq!(s.discovery, DiscoveryRange::Subnet);
        assert_eq!(s.resolve("/grasp_outcomes").unwrap(), "/grasp_outcomes");
    }

    #[test]
    fn namespace_and_node_name_remaps() {
        let s = setup(&["--ros-args", "-r", "__ns:=/cell_3", "-r", "__node:=learner"]);
        assert_eq!(s.fully_qualified_name(), "/cell_3/learner");
        assert_eq!(s.resolve("outcomes").unwrap(), "/cell_3/outcomes");
        assert_eq!(s.resolve("~/maps").unwrap(), "/cell_3/learner/maps");
        assert_eq!(s.resolve("/abs").unwrap(), "/abs");
    }

    #[test]
    fn topic_remaps_apply_first_match_and_node_filter() {
        let s = setup(&[
            "--ros-args",
            "-r",
            "/grasp_outcomes:=/fleet/outcomes",
            "-r",
            "/grasp_outcomes:=/ignored",
            "-r",
            "other_node:/diagnostics:=/nope",
            "-r",
            "feasibility_node:/diagnostics:=/diag",
        ]);
        assert_eq!(s.resolve("/grasp_outcomes").unwrap(), "/fleet/outcomes");
        assert_eq!(s.resolve("/diagnostics").unwrap(), "/diag");
    }

    #[test]
    fn param_assignments_are_typed_and_later_wins() {
        let s = setup(&[
            "--ros-args",
            "-p",
            "alpha:=0.3",
            "-p",
            "rebuild_every:=50",
            "-p",
            "alpha:=0.25",
            "-p",
            "outcome_topics:=[/a, /b]",
            "-p",
            "enabled:=true",
            "-p",
            "label:=z_up",
            "-p",
            "other_node:alpha:=0.9",
        ]);
        assert_eq!(s.parameter("alpha"), Some(&ParameterValue::Double(0.25)));
        assert_eq!(s.parameter("rebuild_every"), Some(&ParameterValue::Integer(50)));
        assert_eq!(
            s.parameter("outcome_topics"),
            Some(&ParameterValue::StringArray(vec!["/a".into(), "/b".into()]))
        );
        assert_eq!(s.parameter("enabled"), Some(&ParameterValue::Boolean(true)));
        assert_eq!(s.parameter("label"), Some(&ParameterValue::String("z_up".into())));
    }

    #[test]
    fn params_file_with_wildcard_and_node_key() {
        let yaml = "/**:\n  ros__parameters:\n    alpha: 0.4\n    beta: 0.02\n\
                    feasibility_node:\n  ros__parameters:\n    alpha: 0.45\n\
                    gripper_sim:\n  ros__parameters:\n    alpha: 0.99\n";
        let args = parse(["--ros-args", "--params-file", "p.yaml", "-p", "beta:=0.03"]).unwrap();
        let s = args
            .resolve("feasibility_node", &RosEnv::default(), |_| Ok(yaml.to_owned()))
            .unwrap();
        assert_eq!(s.parameter("alpha"), Some(&ParameterValue::Double(0.45)));
        assert_eq!(s.parameter("beta"), Some(&ParameterValue::Double(0.03)));
    }

    #[test]
    fn environment_domain_and_discovery() {
        let env = RosEnv {
            domain_id: Some("42".into()),
            discovery_range: Some("LOCALHOST".into()),
            localhost_only: None,
        };
        let s = RosArgs::default().resolve("n", &env, no_files).unwrap();
        assert_eq!((s.domain_id, s.discovery), (42, DiscoveryRange::Localhost));
        for bad in ["233", "-1", "x"] {
            let env = RosEnv {
                domain_id: Some(bad.into()),
                ..RosEnv::default()
            };
            assert_eq!(
                RosArgs::default().resolve("n", &env, no_files),
                Err(RosArgsError::BadDomainId(bad.into()))
            );
        }
        let env = RosEnv {
            discovery_range: Some("OFF".into()),
            ..RosEnv::default()
        };
        assert!(matches!(
            RosArgs::default().resolve("n", &env, no_files),
            Err(RosArgsError::BadDiscoveryRange(_))
        ));
    }

    #[test]
    fn errors_name_the_argument() {
        let cases: &[(&[&str], RosArgsError)] = &[
            (&["--foo"], RosArgsError::UnknownArgument("--foo".into())),
            (
                &["--ros-args", "--frobnicate"],
                RosArgsError::UnknownRosArgument("--frobnicate".into()),
            ),
            (&["--ros-args", "-r"], RosArgsError::MissingValue("-r".into())),
            (&["--ros-args", "-r", "a=b"], RosArgsError::BadRemap("a=b".into())),
            (
                &["--ros-args", "-p", "alpha"],
                RosArgsError::BadParam("alpha".into()),
            ),
            (
                &["--ros-args", "--log-level", "loud"],
                RosArgsError::BadLogLevel("loud".into()),
            ),
            // After `--`, arguments are the node's own again.
            (
                &["--ros-args", "--", "extra"],
                RosArgsError::UnknownArgument("extra".into()),
            ),
        ];
        for (args, want) in cases {
            assert_eq!(parse(*args).as_ref(), Err(want), "{args:?}");
            assert!(!want.to_string().is_empty());
        }
    }

    #[test]
    fn bad_names_are_rejected_at_resolve() {
        for args in [
            ["--ros-args", "-r", "__ns:=relative"],
            ["--ros-args", "-r", "__node:=bad-name"],
            ["--ros-args", "-r", "/a:=/b//c"],
        ] {
            let err = parse(args)
                .unwrap()
                .resolve("n", &RosEnv::default(), no_files)
                .unwrap_err();
            assert!(matches!(err, RosArgsError::BadName { .. }), "{args:?}: {err}");
        }
    }

    #[test]
    fn missing_params_file_is_a_clear_error() {
        let err = parse(["--ros-args", "--params-file", "/no/such.yaml"])
            .unwrap()
            .resolve("n", &RosEnv::default(), no_files)
            .unwrap_err();
        assert!(err.to_string().contains("/no/such.yaml"), "{err}");
    }

    #[test]
    fn node_patterns() {
        assert!(node_pattern_matches("/**", "/a/b/c"));
        assert!(node_pattern_matches("**", "/n"));
        assert!(node_pattern_matches("n", "/n"));
        assert!(node_pattern_matches("/ns/n", "/ns/n"));
        assert!(!node_pattern_matches("n", "/ns/n"));
        assert!(node_pattern_matches("/*/n", "/ns/n"));
        assert!(!node_pattern_matches("/*/n", "/n"));
        assert!(node_pattern_matches("/**/n", "/n"));
        assert!(node_pattern_matches("/**/n", "/a/b/n"));
        assert!(!node_pattern_matches("/**/m", "/a/b/n"));
    }

    #[test]
    fn many_double_wildcards_match_in_polynomial_time() {
        // Regression: backtracking took minutes on 22 `**` against a
        // 23-token name; the table takes microseconds.
        let fqn = format!(
            "/{}/n",
            (0..22).map(|i| format!("a{i}")).collect::<Vec<_>>().join("/")
        );
        let miss = format!("{}/x", ["**"; 22].join("/"));
        let hit = format!("{}/n", ["**"; 22].join("/"));
        let start = std::time::Instant::now();
        assert!(!node_pattern_matches(&miss, &fqn));
        assert!(node_pattern_matches(&hit, &fqn));
        assert!(start.elapsed() < std::time::Duration::from_secs(1));
    }

    #[test]
    fn help_flag() {
        assert!(parse(["--help"]).unwrap().help);
        assert!(parse(["-h"]).unwrap().help);
    }
}
