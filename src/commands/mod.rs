//! One module per subcommand, plus the options they share.

pub mod bench;
pub mod controller;
pub mod corners;
pub mod eval;
pub mod falls;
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
pub mod train;

use std::path::PathBuf;

use anyhow::Context;
use tinker_sim::{RobotModel, SimConfig};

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
