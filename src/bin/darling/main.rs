//! `darling`: offline learning, evaluation and simulation.
//!
//! Exit codes: 0 success; 1 bad input or an I/O failure (one message naming
//! the file, line and problem); 2 a usage error reported by the argument parser.

mod learning_args;
mod replay;
mod simulate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Density-adaptive learning and forgetting of grasp feasibility.
#[derive(Debug, Parser)]
#[command(name = "darling", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Learn a logged trial stream and print predictions on query points.
    Replay(replay::ReplayArgs),
    /// Run the paper's jammed-finger experiment (§3.1) and write its figures.
    Simulate(simulate::SimulateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Replay(args) => replay::run(args),
        Command::Simulate(args) => simulate::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("darling: {err:#}");
            ExitCode::FAILURE
        }
    }
}

/// `darling replay ... | head` closing the pipe early is not an error.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
