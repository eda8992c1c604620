//! `tinker-controller`: the controller alone, as it runs on the robot's board.

use std::process::ExitCode;

use clap::Parser;
use tinker_controller::app::{ControllerArgs, run_app};

#[derive(Parser)]
#[command(
    name = "tinker-controller",
    version,
    about = "Tinker's 100 Hz onboard controller"
)]
struct Cli {
    #[command(flatten)]
    args: ControllerArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run_app(&cli.args) {
        Ok(report) => {
            if cli.args.json {
                match serde_json::to_string(&report) {
                    Ok(s) => println!("{s}"),
                    Err(e) => {
                        eprintln!("error: cannot serialise the report: {e}");
                        return ExitCode::FAILURE;
                    }
                }
            } else {
                eprintln!("{report:?}");
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
