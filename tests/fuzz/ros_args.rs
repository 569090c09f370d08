//! Target `ros_args`: the command line (`--ros-args ...`), the `ROS_*`
//! environment and the `--params-file` contents, through [`args::parse`],
//! [`RosArgs::resolve`] and both nodes' `startup_params`, then name
//! resolution on the resulting setup.
//!
//! Every error must name the argument, variable, file or parameter at
//! fault; a setup that resolves must hold only valid names. Node-key
//! matching is also compared with a plain backtracking matcher.

use std::path::Path;

use darling_grasp::ros::args::{self, NodeSetup, RosArgsError, RosEnv, node_pattern_matches};
use darling_grasp::ros::feasibility::node as feasibility_node;
use darling_grasp::ros::gripper_sim::node as sim_node;
use darling_grasp::ros::names::{is_valid_node_name, validate_namespace};
use proptest::prelude::*;
use proptest::sample::select;

use crate::generators::{apply_text_edits, hostile_name, text_edits};
use crate::params_file::{YAML_DICTIONARY, valid_yaml};
use crate::{check, check_reason, cut, fuzz};

const FLAGS: &[&str] = &[
    "--ros-args",
    "--ros-args",
    "-r",
    "--remap",
    "-p",
    "--param",
    "--params-file",
    "--log-level",
    "--",
    "-h",
    "--help",
    "-e",
    "--enclave",
    "--log-config-file",
    "--log-file-name",
    "--enable-rosout-logs",
    "--disable-rosout-logs",
    "--enable-stdout-logs",
    "--disable-stdout-logs",
    "--disable-external-lib-logs",
];

const VALUES: &[&str] = &[
    "__ns:=/robot_1",
    "__ns:=/",
    "__ns:=relative",
    "__node:=learner",
    "__name:=x",
    "__node:=2bad",
    "feasibility_node:__ns:=/cell",
    "gripper_sim:__node:=g",
    "/grasp_outcomes:=/fleet/outcomes",
    "grasp_outcomes:=~/in",
    "other:/a:=/b",
    "/a:=/b//c",
    ":=",
    "a:=",
    ":a:=b",
    "alpha:=0.3",
    "p_max:=0.7",
    "rebuild_every:=0",
    "max_depth:=-1",
    "bin_size:=1073741825",
    "outcome_topics:=[/a, /b]",
    "outcome_topics:=[]",
    "combinations:=[z_up/z, w_up/q]",
    "combinations:=[z_up/z]",
    "feasibility_node:alpha:=0.2",
    "gripper_sim:p_flip:=2.0",
    "use_sim_time:=true",
    "alpha:=.nan",
    "alpha:=1e999",
    "alpha:={a: 1}",
    "alpha:=[1, a]",
    "seed:=18446744073709551616",
    "p.yaml",
    "missing.yaml",
    "debug",
    "rcl:=warn",
    "LOUD",
];

fn arg() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => select(FLAGS).prop_map(str::to_owned),
        4 => select(VALUES).prop_map(str::to_owned),
        1 => (select(VALUES), text_edits(&[":=", ":", "/", "~", "__", "[", "]", ",", " "]))
            .prop_map(|(v, e)| apply_text_edits(v, &e)),
        1 => hostile_name(&["x"]),
    ]
}

/// A mostly well-formed command line: `--ros-args` then flag/value pairs.
fn command_line() -> impl Strategy<Value = Vec<String>> {
    let pair = (
        select(&["-r", "-p", "-p", "--params-file", "--log-level"][..]),
        select(VALUES),
    )
        .prop_map(|(f, v)| vec![f.to_owned(), v.to_owned()]);
    prop_oneof![
        3 => prop::collection::vec(pair, 0..6).prop_map(|pairs| {
            std::iter::once("--ros-args".to_owned()).chain(pairs.into_iter().flatten()).collect()
        }),
        2 => prop::collection::vec(arg(), 0..10),
    ]
}

fn env_value(known: &'static [&'static str]) -> impl Strategy<Value = Option<String>> {
    prop_oneof![2 => Just(None), 4 => select(known).prop_map(|s| Some(s.to_owned())), 1 => hostile_name(known).prop_map(Some)]
}

fn env() -> impl Strategy<Value = RosEnv> {
    (
        env_value(&["", "0", "42", "232", "233", "-1", " 7 ", "x", "65536"]),
        env_value(&["", "LOCALHOST", "SUBNET", "SYSTEM_DEFAULT", "OFF", "localhost"]),
        env_value(&["1", "0", "true"]),
    )
        .prop_map(|(domain_id, discovery_range, localhost_only)| RosEnv {
            domain_id,
            discovery_range,
            localhost_only,
        })
}

fn file_text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => valid_yaml(),
        3 => (valid_yaml(), text_edits(YAML_DICTIONARY)).prop_map(|(y, e)| apply_text_edits(&y, &e)),
        1 => any::<String>(),
    ]
}

/// The text an error must contain for it to name what is at fault.
fn culprit(e: &RosArgsError) -> String {
    match e {
        RosArgsError::UnknownArgument(a)
        | RosArgsError::UnknownRosArgument(a)
        | RosArgsError::MissingValue(a)
        | RosArgsError::BadRemap(a)
        | RosArgsError::BadParam(a)
        | RosArgsError::BadLogLevel(a) => a.clone(),
        RosArgsError::BadParamValue { assignment, .. } => assignment.clone(),
        RosArgsError::Unsupported { flag, .. } => flag.clone(),
        RosArgsError::BadName { argument, .. } => argument.clone(),
        RosArgsError::BadDomainId(_) => "ROS_DOMAIN_ID".into(),
        RosArgsError::BadDiscoveryRange(_) => "ROS_AUTOMATIC_DISCOVERY_RANGE".into(),
        RosArgsError::ParamsFileRead { path, .. } => path.display().to_string(),
        RosArgsError::ParamsFile(e) => e.path.display().to_string(),
        _ => String::new(),
    }
}

fn check_setup(setup: &NodeSetup, topics: &[String]) -> Result<(), TestCaseError> {
    check(is_valid_node_name(&setup.node_name), || {
        format!("node name {:?}", cut(&setup.node_name))
    })?;
    check(validate_namespace(&setup.namespace).is_ok(), || {
        format!("namespace {:?}", cut(&setup.namespace))
    })?;
    check(setup.domain_id <= 232, || format!("domain {}", setup.domain_id))?;
    let refusals = [
        feasibility_node::startup_params(setup)
            .err()
            .map(|e| format!("{e:#}")),
        sim_node::startup_params(setup).err().map(|e| format!("{e:#}")),
    ];
    for reason in refusals.iter().flatten() {
        check_reason(reason, &["parameter"])?;
    }
    for t in topics {
        match setup.resolve(t) {
            Ok(full) => check(
                full.starts_with('/') && !full.ends_with('/') && !full.contains("//"),
                || format!("{:?} resolved to {:?}", cut(t), cut(&full)),
            )?,
            Err(e) => check_reason(&e.to_string(), &[t.as_str()])?,
        }
    }
    Ok(())
}

/// Node-key matching by plain backtracking: the definition, exponential in
/// the number of `**`, so only used on short keys.
fn matches_by_backtracking(pattern: &str, fqn: &str) -> bool {
    fn go(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => go(&p[1..], n) || (!n.is_empty() && go(p, &n[1..])),
            (Some(&"*"), Some(_)) => go(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => go(&p[1..], &n[1..]),
            _ => false,
        }
    }
    let p: Vec<&str> = pattern.trim_start_matches('/').split('/').collect();
    let n: Vec<&str> = fqn.trim_start_matches('/').split('/').collect();
    go(&p, &n)
}

fn tokens(max: usize) -> impl Strategy<Value = String> {
    prop::collection::vec(select(&["**", "*", "a", "b", "n", ""][..]), 0..max).prop_map(|t| t.join("/"))
}

#[test]
fn ros_args() {
    let strategy = (
        command_line(),
        env(),
        file_text(),
        prop::collection::vec(
            hostile_name(&["/grasp_outcomes", "outcomes", "~/maps", "~", "/a/b"]),
            0..3,
        ),
        (tokens(8), tokens(8)),
        (1usize..200, 1usize..200),
    );
    fuzz(
        "ros_args",
        strategy,
        |(argv, env, text, topics, (pattern, name), (stars, depth))| {
            // Node keys: the table matcher agrees with the definition on short
            // keys and stays fast on long ones (the watchdog bounds it).
            let fqn = format!("/{name}");
            check(
                node_pattern_matches(&pattern, &fqn) == matches_by_backtracking(&pattern, &fqn),
                || format!("{pattern:?} against {fqn:?}"),
            )?;
            let long_name = format!("/{}", vec!["a"; depth].join("/"));
            let _ = node_pattern_matches(&vec!["**"; stars].join("/"), &long_name);

            let parsed = match args::parse(&argv) {
                Ok(p) => p,
                Err(e) => {
                    let c = culprit(&e);
                    // (An empty argument is named as '', so `c` may be empty.)
                    check(argv.iter().any(|a| a.contains(c.as_str())), || {
                        format!(
                            "error {:?} blames {:?}, not an argument",
                            cut(&e.to_string()),
                            cut(&c)
                        )
                    })?;
                    return check_reason(&e.to_string(), &[c.as_str()]);
                }
            };
            let read = |path: &Path| -> std::io::Result<String> {
                if path == Path::new("p.yaml") {
                    Ok(text.clone())
                } else {
                    Err(std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
                }
            };
            for default_name in [feasibility_node::NODE_NAME, sim_node::NODE_NAME] {
                match parsed.resolve(default_name, &env, read) {
                    Ok(setup) => check_setup(&setup, &topics)?,
                    Err(e) => {
                        let c = culprit(&e);
                        check(!c.is_empty(), || {
                            format!("error {:?} blames nothing", cut(&e.to_string()))
                        })?;
                        check_reason(&e.to_string(), &[c.as_str()])?;
                    }
                }
            }
            Ok(())
        },
    );
}
