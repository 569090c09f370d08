//! The simulated gripper node: publishes grasp trials of the gripper model and
//! measures the feasibility node's error through its service.
//!
//! Exit codes: 0 after SIGINT/SIGTERM or max_trials, 2 for a bad command line or
//! parameter, 1 for any other failure.

use std::process::ExitCode;

use darling_grasp::ros::{
    args::{self, RosEnv},
    gripper_sim::{node, params},
    runtime,
};

fn main() -> ExitCode {
    let parsed = args::parse(std::env::args().skip(1)).and_then(|a| {
        let help = a.help;
        a.resolve(node::NODE_NAME, &RosEnv::from_process(), |p| {
            std::fs::read_to_string(p)
        })
        .map(|s| (help, s))
    });
    let setup = match parsed {
        Ok((true, _)) => {
            print!("{}", runtime::ros_args_help(node::NODE_NAME, &params::specs()));
            return ExitCode::SUCCESS;
        }
        Ok((false, setup)) => setup,
        Err(e) => {
            eprintln!("{}: {e}", node::NODE_NAME);
            return ExitCode::from(2);
        }
    };
    runtime::init_logging(&setup);
    let store = match node::startup_params(&setup) {
        Ok(store) => store,
        Err(e) => {
            eprintln!("{}: {e:#}", node::NODE_NAME);
            return ExitCode::from(2);
        }
    };
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("{}: cannot start the tokio runtime: {e}", node::NODE_NAME);
            return ExitCode::FAILURE;
        }
    };
    let local = tokio::task::LocalSet::new();
    match local.block_on(&rt, node::run(setup, store)) {
        Ok(_) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}: {e:#}", node::NODE_NAME);
            ExitCode::FAILURE
        }
    }
}
