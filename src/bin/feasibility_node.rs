//! The feasibility node: learns grasp selection maps from grasp outcomes on
//! ROS 2 topics and answers `darling_grasp_msgs/srv/GraspFeasibility`.
//!
//! Exit codes: 0 after SIGINT/SIGTERM, 2 for a bad command line or
//! parameter, 1 for any other failure.

use std::process::ExitCode;

use darling_grasp::ros::{
    feasibility::{node, params},
    runtime,
};

fn main() -> ExitCode {
    runtime::node_main(node::NODE_NAME, params::specs, node::startup_params, node::run)
}
