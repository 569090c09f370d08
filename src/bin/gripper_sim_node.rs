//! The simulated gripper node: publishes grasp trials of the gripper model and
//! measures the feasibility node's error through its service.
//!
//! Exit codes: 0 after SIGINT/SIGTERM or max_trials, 2 for a bad command line or
//! parameter, 1 for any other failure.

use std::process::ExitCode;

use darling_grasp::ros::{
    gripper_sim::{node, params},
    runtime,
};

fn main() -> ExitCode {
    runtime::node_main(node::NODE_NAME, params::specs, node::startup_params, node::run)
}
