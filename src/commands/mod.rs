//! One module per subcommand, plus the options they share.

pub mod bench;
pub mod bench_train;
pub mod controller;
pub mod eval;
pub mod falls;
pub mod faults;
pub mod model;
pub mod replay;
pub mod run;
pub mod sim;
pub mod soak;
pub mod soccer_match;
pub mod stand;
pub mod train;

use std::path::PathBuf;

use anyhow::Context;
use tinker_lab::SimFiles;
use tinker_sim::{RobotModel, SimConfig};

/// The controller's rise rule and how it runs the FRN (`tinker_controller::getup`), for the
/// commands that build their own tick (training, the corner scenario) or pass it to a
/// controller (the recovery evaluation).
#[derive(clap::Args, Debug, Clone)]
pub struct RiseArgs {
    /// Fallen counts as up again only at or below this tilt, degrees (default 22, the
    /// controller's; 25 is the paper's rule alone, which the shipped policies were trained
    /// under).
    #[arg(long, default_value_t = tinker_controller::posture::RISE_TILT_DEG)]
    pub rise_tilt_deg: f64,
    /// The get-up's settle, action filter, reach and damping: what the FRN was trained with.
    #[command(flatten)]
    pub get_up: tinker_controller::getup::GetUpArgs,
}

impl RiseArgs {
    pub fn rule(&self) -> anyhow::Result<tinker_controller::posture::RiseRule> {
        tinker_lab::options::rise_rule(
            self.rise_tilt_deg,
            tinker_controller::posture::FALL_HEIGHT_M,
        )
    }
}

/// The controller's get-up retry (`tinker_controller::retry`), for the commands that build
/// their own tick (the corner scenario) or pass it to a controller (the recovery evaluation).
/// Not the trainers': the policies are trained without it.
#[derive(clap::Args, Debug, Clone)]
pub struct RetryArgs {
    /// A get-up not done after this long fallen is retried: the FRN's action held at zero for
    /// 0.6 s, then the FRN again, s (default 5, the controller's; 0: off, the paper's FRN
    /// alone).
    #[arg(long, default_value_t = tinker_controller::retry::RETRY_AFTER_S)]
    pub getup_retry_s: f64,
}

/// Options naming the robot description and simulator configuration.
#[derive(clap::Args, Debug, Clone)]
pub struct SimOptions {
    /// Robot description. Default: assets/tinker.urdf of the working directory, else of the
    /// source tree this binary was built from.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Simulator configuration (TOML, see assets/sim.toml). Default: built-in defaults.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

impl SimOptions {
    pub fn files(&self) -> SimFiles {
        SimFiles {
            urdf: self.urdf.clone(),
            config: self.config.clone(),
        }
    }

    pub fn load_model(&self) -> anyhow::Result<RobotModel> {
        self.files().load_model()
    }

    pub fn load_config(&self) -> anyhow::Result<SimConfig> {
        self.files().load_config()
    }
}

/// Prints `report` as one line of JSON, or as its summary.
pub fn print_report<T: serde::Serialize + std::fmt::Display>(
    report: &T,
    json: bool,
) -> anyhow::Result<()> {
    if json {
        print_json(report)
    } else {
        println!("{report}");
        Ok(())
    }
}

/// Prints `value` as one line of JSON.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!(
        "{}",
        serde_json::to_string(value).context("serialising the report")?
    );
    Ok(())
}
