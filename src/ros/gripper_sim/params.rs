//! The simulated gripper node's ROS parameters.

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

/// The URDF shipped with the package.
pub fn default_urdf() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/urdf/parallel_jaw_gripper.urdf").to_owned()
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
            Str(default_urdf()),
            Range::None,
            true,
            "URDF of the gripper; the finger joints' limits give the jaw opening",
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
