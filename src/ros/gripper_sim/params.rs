//! The simulated gripper node's ROS parameters.

use std::path::{Path, PathBuf};

use ros2_client::ParameterValue;

use crate::gripper::selection_maps;
use crate::ros::param_store::{ParamSpec, Range};

fn spec(
    name: &'static str,
    default: ParameterValue,
    range: Range,
    read_only: bool,
    description: &'static str,
) -> ParamSpec {
    ParamSpec {
        name,
        description,
        constraints: if read_only { "set at start-up only" } else { "" },
        read_only,
        range,
        default,
    }
}

/// The shipped URDF's path below a package's share directory or the source tree.
const URDF_FILE: &str = "urdf/parallel_jaw_gripper.urdf";

/// Where the shipped URDF is, looked up at run time (never a build-time
/// path, so an installed or copied binary finds it):
/// 1. `<prefix>/share/darling_grasp/` for the install prefix the executable
///    is in (`<prefix>/lib/darling_grasp/gripper_sim_node`, as colcon installs it);
/// 2. the same under each prefix of `AMENT_PREFIX_PATH`;
/// 3. a source checkout holding the executable (`<repo>/target/<profile>/`).
pub fn find_shipped_urdf(exe: &Path, ament_prefix_path: Option<&str>) -> Result<PathBuf, String> {
    let mut tried = Vec::new();
    let share = |prefix: &Path| prefix.join("share").join("darling_grasp").join(URDF_FILE);
    let exe_dir = exe.parent().unwrap_or(Path::new("."));
    if exe_dir.ends_with("lib/darling_grasp")
        && let Some(prefix) = exe_dir.parent().and_then(Path::parent)
    {
        tried.push(share(prefix));
    }
    for prefix in ament_prefix_path
        .unwrap_or("")
        .split(':')
        .filter(|p| !p.is_empty())
    {
        tried.push(share(Path::new(prefix)));
    }
    tried.extend(exe_dir.ancestors().take(4).map(|d| d.join(URDF_FILE)));
    tried.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
        format!(
            "the shipped URDF was not found (looked in {}); set urdf_path",
            list.join(", ")
        )
    })
}

/// Every declared parameter.
pub fn specs() -> Vec<ParamSpec> {
    use ParameterValue::{Double, Integer, String as Str, StringArray};
    let all: Vec<String> = selection_maps()
        .iter()
        .map(|m| format!("{}/{}", m.orientation.name(), m.approach.name()))
        .collect();
    vec![
        spec(
            "rate_hz",
            Double(50.0),
            Range::Double {
                from: 0.1,
                to: 10_000.0,
            },
            false,
            "Trials published per second",
        ),
        spec(
            "p_flip",
            Double(0.0),
            Range::Double { from: 0.0, to: 1.0 },
            false,
            "Probability that a reported outcome is flipped (label noise)",
        ),
        spec(
            "jam_after_trials",
            Integer(2000),
            Range::Integer {
                from: 0,
                to: i64::MAX,
            },
            false,
            "The finger jams after this many trials (0: never); the jam service overrides it",
        ),
        spec(
            "eval_every",
            Integer(100),
            Range::Integer {
                from: 1,
                to: i64::MAX,
            },
            false,
            "Measure the learner's error through the feasibility service every this many trials",
        ),
        spec(
            "eval_objects",
            Integer(300),
            Range::Integer { from: 1, to: 100_000 },
            true,
            "Number of fixed query objects the error is measured on",
        ),
        spec(
            "max_trials",
            Integer(0),
            Range::Integer {
                from: 0,
                to: i64::MAX,
            },
            true,
            "Stop after this many trials, print a summary and exit (0: run until stopped)",
        ),
        spec(
            "seed",
            Integer(1),
            Range::Integer {
                from: 0,
                to: i64::MAX,
            },
            true,
            "Seed of the object, combination and noise streams",
        ),
        spec(
            "source",
            Str("gripper_sim".into()),
            Range::None,
            true,
            "Source name put into each GraspOutcome",
        ),
        spec(
            "trial_id_base",
            Integer(-1),
            Range::Integer {
                from: -1,
                to: i64::MAX,
            },
            true,
            "Trial ids are base + 1, base + 2, ...; -1: microseconds since the Unix epoch at start, \
             so a restarted simulator never reuses an id the learner already has",
        ),
        spec(
            "resend_history",
            Integer(10_000),
            Range::Integer {
                from: 0,
                to: 10_000_000,
            },
            true,
            "Trials kept and re-published whenever the set of learners subscribed changes \
             (a restarted learner catches up; it drops what it already has)",
        ),
        spec(
            "combinations",
            StringArray(all),
            Range::None,
            true,
            "Orientation/approach pairs tried, as \"orientation/approach\", chosen uniformly",
        ),
        spec(
            "urdf_path",
            Str(String::new()),
            Range::None,
            true,
            "URDF of the gripper; the finger joints' limits give the jaw opening. Empty: the shipped \
             share/darling_grasp/urdf/parallel_jaw_gripper.urdf of the install prefix the node runs from",
        ),
        spec(
            "outcome_topic",
            Str("grasp_outcomes".into()),
            Range::None,
            true,
            "Topic the trials are published on (darling_grasp_msgs/msg/GraspOutcome)",
        ),
        spec(
            "feasibility_service",
            Str("grasp_feasibility".into()),
            Range::None,
            true,
            "Feasibility service used to measure the error",
        ),
        spec(
            "error_topic",
            Str("grasp_feasibility_error".into()),
            Range::None,
            true,
            "Topic the measured error is published on (std_msgs/msg/Float64, fraction in [0, 1])",
        ),
        spec(
            "plot_dir",
            Str(String::new()),
            Range::None,
            true,
            "If set, the error curve is written there at the end (CSV and PNG)",
        ),
        spec(
            "startup_timeout_s",
            Double(30.0),
            Range::Double {
                from: 0.0,
                to: 3600.0,
            },
            true,
            "How long to wait for the feasibility node before giving up, in seconds",
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_urdf_is_found_from_an_install_prefix_and_from_the_source_tree() {
        let prefix = tempfile::tempdir().expect("tempdir");
        let exe = prefix.path().join("lib/darling_grasp/gripper_sim_node");
        assert!(find_shipped_urdf(&exe, None).unwrap_err().contains("not found"));
        let urdf = prefix.path().join("share/darling_grasp").join(URDF_FILE);
        std::fs::create_dir_all(urdf.parent().unwrap()).unwrap();
        std::fs::write(&urdf, "<robot/>").unwrap();
        assert_eq!(find_shipped_urdf(&exe, None).unwrap(), urdf);
        let elsewhere = Path::new("/nonexistent/bin/gripper_sim_node");
        let ament = format!("/nonexistent:{}", prefix.path().display());
        assert_eq!(find_shipped_urdf(elsewhere, Some(&ament)).unwrap(), urdf);
        let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
        let built = repo.join("target/debug/gripper_sim_node");
        assert_eq!(find_shipped_urdf(&built, None).unwrap(), repo.join(URDF_FILE));
    }
}
