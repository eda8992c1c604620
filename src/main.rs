//! `tinker`: the one command line of the Tinker soccer system.
//!
//! Every command that measures something prints a human summary, or one JSON object with `--json`.
//! Errors go to stderr with exit code 1 (2 for a bad command line).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod commands;

#[derive(Parser)]
#[command(
    name = "tinker",
    version,
    about = "Tinker bipedal soccer: simulator, controller, tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the robot model's figures (links, mass, joints and limits) as loaded from the URDF.
    Model(commands::model::Args),
    /// Simulate the robot standing in the nominal crouch, servos only, and report how well it held.
    Stand(commands::stand::Args),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(commands::bench::Bench),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn")),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(args) => commands::model::run(args),
        Command::Stand(args) => commands::stand::run(args),
        Command::Bench(bench) => commands::bench::run(bench),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
