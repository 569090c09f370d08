//! `darling`: offline learning, evaluation and simulation.
//!
//! Exit codes: 0 success; 1 bad input or an I/O failure (one message naming
//! the file, line and problem); 2 a usage error reported by the argument parser.

mod learning_args;
mod replay;
mod simulate;
mod state;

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
    /// Write a feasibility node's state as CSV: exemplars and weights per map, and the journal.
    Export(state::ExportArgs),
    /// Replay an exported journal (CSV) into a new state directory.
    Import(state::ImportArgs),
    /// Copy the intact part of a damaged state directory into a new one.
    Recover(state::RecoverArgs),
    /// Check a state directory: every journal entry intact, restore equal to a full replay.
    Verify(state::VerifyArgs),
    /// List the improved variant's rule constants (set them with `--rule NAME=VALUE`).
    Rules,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Replay(args) => replay::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Export(args) => state::export(args),
        Command::Import(args) => state::import(args),
        Command::Recover(args) => state::recover(args),
        Command::Verify(args) => state::verify(args),
        Command::Rules => print_rules(),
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

/// One line per rule constant: name, default, range, then what it sets.
/// Written through a locked stdout so that a closed pipe (`| head`) is an
/// error `main` treats as success, not a panic.
fn print_rules() -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for rule in darling_grasp::core::ImprovedRules::SPECS {
        writeln!(
            out,
            "{:<20} {:>6} {:<14} {}",
            rule.name, rule.default, rule.range, rule.description
        )?;
    }
    out.flush()?;
    Ok(())
}
