//! Options every lab command shares: which robot description and simulator configuration to
//! load, where the shipped policies are, and the checks of the options a user types most.

use std::path::PathBuf;

use anyhow::ensure;
use tinker_sim::{RobotModel, SimConfig};

/// `relative` under the working directory if it exists there, else under the source tree (the
/// controller's own rule, one for every command).
pub use tinker_controller::app::shipped_asset as default_asset;

/// The robot description and simulator configuration files (None: the defaults).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SimFiles {
    /// Robot description. Default: assets/tinker.urdf ([`default_asset`]).
    pub urdf: Option<PathBuf>,
    /// Simulator configuration (TOML, see assets/sim.toml). Default: built-in defaults.
    pub config: Option<PathBuf>,
}

impl SimFiles {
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

    /// The simulator's flags that pass these files on.
    pub fn flags(&self) -> Vec<String> {
        let mut flags = Vec::new();
        if let Some(p) = &self.urdf {
            flags.extend(["--urdf".into(), p.display().to_string()]);
        }
        if let Some(p) = &self.config {
            flags.extend(["--config".into(), p.display().to_string()]);
        }
        flags
    }
}

/// The given policy file, else the shipped one ([`default_asset`]); it must exist and load as
/// a policy — for the commands that cannot run without the network, checked here, before any
/// process is started, so a bad file is named instead of a child dying without a report.
pub fn required_policy(
    given: &Option<PathBuf>,
    shipped: &str,
    network: &str,
) -> anyhow::Result<PathBuf> {
    let path = given.clone().unwrap_or_else(|| default_asset(shipped));
    ensure!(
        path.exists(),
        "no {} at {} (train one with `tinker train {network}`)",
        network.to_uppercase(),
        path.display()
    );
    tinker_controller::onnx::load_policy(&path)?;
    Ok(path)
}

/// The longest simulated run a command accepts: a week of play.
pub const MAX_SECONDS: f64 = 604_800.0;

/// `--seconds` of a supervised run: finite, positive, at most [`MAX_SECONDS`].
pub fn check_seconds(seconds: f64) -> anyhow::Result<()> {
    ensure!(
        seconds.is_finite() && seconds > 0.0 && seconds <= MAX_SECONDS,
        "--seconds must be in (0, {MAX_SECONDS}], got {seconds}"
    );
    Ok(())
}

/// The controller's rise rule from `--rise-tilt-deg` / `--rise-height-m`, refused with the
/// option's name.
pub fn rise_rule(
    tilt_deg: f64,
    height_m: f64,
) -> anyhow::Result<tinker_controller::posture::RiseRule> {
    tinker_controller::posture::RiseRule::new(tilt_deg, height_m)
        .map_err(|e| anyhow::anyhow!("{}: {e}", e.option_name()))
}

/// The controller's get-up retry from `--getup-retry-s` at the tick's control period, refused
/// with the option's name.
pub fn getup_retry(after_s: f64) -> anyhow::Result<Option<tinker_controller::retry::GetUpRetry>> {
    let period_s = tinker_controller::TickConfig::default().period_s();
    tinker_controller::retry::GetUpRetry::after_seconds(after_s, period_s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", e.option_name()))
}
