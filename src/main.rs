//! `tinker`: the one command line of the Tinker soccer system.
//!
//! Every command that measures something prints a human summary, or one JSON object with `--json`.
//! Errors go to stderr with exit code 1 (2 for a bad command line, 3 when a child process died
//! unexpectedly or left no report: `tinker_lab::supervisor::ChildFailed`).

#![warn(clippy::too_many_lines)]

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tinker_lab::supervisor::{CHILD_FAILED_EXIT_CODE, ChildFailed};

mod commands;

#[derive(Parser)]
#[command(
    name = "tinker",
    version,
    about = "Tinker bipedal soccer: simulator, controller, tools"
)]
struct Cli {
    /// Without a subcommand: `tinker match` with its defaults (a real-time match, up to 5 min).
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Print the robot model's figures (links, mass, joints and limits) as loaded from the URDF.
    Model(commands::model::Args),
    /// Simulate the robot standing in the nominal crouch, servos only, and report how well it held.
    Stand(commands::stand::Args),
    /// Run the simulator and the controller as two processes joined by iceoryx2, supervised.
    Run(commands::run::Args),
    /// A fully autonomous 1v1 match: the simulator and two controller processes, supervised.
    Match(commands::soccer_match::Args),
    /// The simulator process alone: plays the robot hardware on iceoryx2.
    Sim(commands::sim::Args),
    /// The controller process alone (the same entry point as the `tinker-controller` binary).
    Controller(tinker_controller::app::ControllerArgs),
    /// Fault injection on the real processes: every fault detected, the robot kept safe.
    Faults(commands::faults::Args),
    /// Measure the policies: fall recovery through the real two-process runtime, the corner
    /// scenario over the runtime's tick in process.
    #[command(subcommand)]
    Eval(commands::eval::Eval),
    /// Train a policy with PPO over the in-process simulator.
    #[command(subcommand)]
    Train(Box<commands::train::Train>),
    /// A long run or match (wall-clock minutes), sampling memory, open files and iceoryx2
    /// files every few seconds: nothing may grow, nothing be lost, nothing be left behind.
    Soak(commands::soak::Args),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(commands::bench::Bench),
    /// Replay a `.tlog` recording through the controller's tick and compare every command.
    Replay(commands::replay::Args),
    /// Every fall in a `.tlog` recording, and what was around the robot in the second before it.
    Falls(commands::falls::Args),
}

/// A report piped into `head` should end quietly when the reader leaves, as any Unix tool does,
/// not panic in `println!`. Only for commands with no IPC peers or child processes (the corner
/// scenario runs its tick in process): a simulator or controller must see a broken pipe or
/// socket as an error to report, never die of the signal.
fn quiet_exit_on_closed_pipe() {
    // SAFETY: restoring a signal's default disposition before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
    if matches!(
        cli.command,
        Some(
            Command::Model(_)
                | Command::Stand(_)
                | Command::Train(_)
                | Command::Replay(_)
                | Command::Falls(_)
                | Command::Eval(commands::eval::Eval::Corners(_))
        )
    ) {
        quiet_exit_on_closed_pipe();
    }
    let result = match cli.command {
        None => commands::soccer_match::default_match(),
        Some(Command::Match(args)) => commands::soccer_match::run(args),
        Some(Command::Run(args)) => commands::run::run(args),
        Some(Command::Sim(args)) => commands::sim::run(args),
        Some(Command::Controller(args)) => commands::controller::run(args),
        Some(Command::Model(args)) => commands::model::run(args),
        Some(Command::Eval(cmd)) => commands::eval::run(cmd),
        Some(Command::Stand(args)) => commands::stand::run(args),
        Some(Command::Faults(args)) => commands::faults::run(args),
        Some(Command::Train(cmd)) => commands::train::run(*cmd),
        Some(Command::Soak(args)) => commands::soak::run(args),
        Some(Command::Bench(bench)) => commands::bench::run(bench),
        Some(Command::Replay(args)) => commands::replay::run(args),
        Some(Command::Falls(args)) => commands::falls::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_line(&e));
            if e.chain().any(|c| c.is::<ChildFailed>()) {
                ExitCode::from(CHILD_FAILED_EXIT_CODE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// The error and its causes on one line, each cause once: a library error whose message
/// already names its source is not followed by that source again.
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
}
