//! One module per subcommand, plus the options they share.

pub mod bench;
pub mod bench_train;
pub mod controller;
pub mod corners;
pub mod eval;
pub mod falls;
pub mod fault_harness;
pub mod fault_scenarios;
pub mod faults;
pub mod latency;
pub mod model;
pub mod pingpong;
pub mod record;
pub mod replay;
pub mod run;
pub mod sim;
pub mod soccer;
pub mod stand;
pub mod switches;
pub mod train;

use std::path::PathBuf;

use anyhow::Context;
use tinker_sim::{RobotModel, SimConfig};

/// The controller's rise rule, for the commands that build their own tick (training, the corner
/// scenario) or pass it to a controller (the recovery evaluation).
#[derive(clap::Args, Debug, Clone)]
pub struct RiseArgs {
    /// Fallen counts as up again only at or below this tilt, degrees (default 22, the
    /// controller's; 25 is the paper's rule alone, which the shipped policies were trained
    /// under).
    #[arg(long, default_value_t = tinker_controller::posture::RISE_TILT_DEG)]
    pub rise_tilt_deg: f64,
}

impl RiseArgs {
    pub fn rule(&self) -> anyhow::Result<tinker_controller::posture::RiseRule> {
        use tinker_controller::posture::{FALL_HEIGHT_M, RiseRule};
        RiseRule::new(self.rise_tilt_deg, FALL_HEIGHT_M)
            .map_err(|e| anyhow::anyhow!("{}: {e}", e.option_name()))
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

impl RetryArgs {
    /// The retry at the tick's control period, refused with the option's name.
    pub fn retry(&self) -> anyhow::Result<Option<tinker_controller::retry::GetUpRetry>> {
        let period_s = tinker_controller::TickConfig::default().period_s();
        tinker_controller::retry::GetUpRetry::after_seconds(self.getup_retry_s, period_s)
            .map_err(|e| anyhow::anyhow!("{}: {e}", e.option_name()))
    }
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
    pub fn load_model(&self) -> anyhow::Result<RobotModel> {
        let path = match &self.urdf {
            Some(p) => p.clone(),
            None => default_asset(tinker_sim::DEFAULT_URDF),
        };
        Ok(RobotModel::load(&path)?)
    }

    pub fn load_config(&self) -> anyhow::Result<SimConfig> {
        match &self.config {
            Some(p) => Ok(SimConfig::load(p)?),
            None => Ok(SimConfig::default()),
        }
    }
}

/// `relative` under the working directory if it exists there, else under the source tree (the
/// controller's own rule, one for every command).
pub use tinker_controller::app::shipped_asset as default_asset;

/// The given policy file, else the shipped one ([`default_asset`]); it must exist — for the
/// commands that cannot run without the network.
pub fn required_policy(
    given: &Option<PathBuf>,
    shipped: &str,
    network: &str,
) -> anyhow::Result<PathBuf> {
    let path = given.clone().unwrap_or_else(|| default_asset(shipped));
    anyhow::ensure!(
        path.exists(),
        "no {} at {} (train one with `tinker train {network}`)",
        network.to_uppercase(),
        path.display()
    );
    Ok(path)
}

/// Prints `value` as one line of JSON.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!(
        "{}",
        serde_json::to_string(value).context("serialising the report")?
    );
    Ok(())
}
