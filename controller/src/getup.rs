//! How the tick runs a trained FRN: the settle after a get-up, the low-pass on its actions, the
//! reach of its residual and the joints' damping. An FRN is trained under these and must be run under the same, so
//! they travel as one value — [`GetUp`] — from the command line through the trainers, the
//! evaluations and the controllers they start, instead of one option at a time.

use serde::{Deserialize, Serialize};

use crate::oscillator::{self, OscillatorMode};
use crate::tick::{self, TickConfig};

/// How far the FRN's residual reaches, per unit action (the recovery oscillator mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum GetUpReach {
    /// The paper's recovery mode: the walk's residual ×1.25 (`oscillator::RECOVERY`).
    Paper,
    /// The paper's, with the knee and hip pitch reaching their joint ranges
    /// (`oscillator::RECOVERY_FULL_REACH`).
    Full,
}

impl GetUpReach {
    /// The oscillator mode the tick runs while the FRN has the robot.
    pub fn mode(self) -> OscillatorMode {
        match self {
            GetUpReach::Paper => oscillator::RECOVERY,
            GetUpReach::Full => oscillator::RECOVERY_FULL_REACH,
        }
    }

    /// The name on the command line (`--getup-reach`).
    pub fn name(self) -> &'static str {
        match self {
            GetUpReach::Paper => "paper",
            GetUpReach::Full => "full",
        }
    }
}

/// The reach the shipped FRN was trained with.
pub const GETUP_REACH: GetUpReach = GetUpReach::Paper;

/// The settings an FRN was trained with, so the ones it must be run with.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GetUp {
    /// After the rise rule is met the FRN keeps the robot this many ticks before the switch.
    pub settle_ticks: u32,
    /// The action low-pass α on the FRN's ticks, u ← α·u + (1 − α)·a.
    pub action_filter: f64,
    /// The reach of the FRN's residual.
    pub reach: GetUpReach,
    /// The joints' damping on the FRN's ticks, every joint, N·m·s/rad.
    pub damping: f64,
}

impl GetUp {
    /// What the shipped FRN was trained with (the controller's and trainers' default).
    pub const SHIPPED: GetUp = GetUp {
        settle_ticks: tick::SETTLE_TICKS,
        action_filter: tick::GETUP_ACTION_FILTER,
        reach: GETUP_REACH,
        damping: tick::GETUP_KD,
    };

    /// `config` with the FRN's ticks run this way.
    pub fn onto(self, config: TickConfig) -> TickConfig {
        TickConfig {
            settle_ticks: self.settle_ticks,
            getup_action_filter: self.action_filter,
            fallen_mode: self.reach.mode(),
            getup_kd: [self.damping; 5],
            ..config
        }
    }

    /// The same settings as a controller process's options (what [`GetUpArgs`] parses back).
    pub fn controller_args(&self) -> [String; 8] {
        [
            "--settle-ticks".into(),
            self.settle_ticks.to_string(),
            "--getup-filter".into(),
            self.action_filter.to_string(),
            "--getup-reach".into(),
            self.reach.name().into(),
            "--getup-kd".into(),
            self.damping.to_string(),
        ]
    }
}

impl Default for GetUp {
    fn default() -> Self {
        Self::SHIPPED
    }
}

/// The [`GetUp`] options every command that runs or trains an FRN takes.
#[derive(clap::Args, Debug, Clone, Copy, PartialEq)]
pub struct GetUpArgs {
    /// After a get-up the FRN keeps the robot this many ticks before the switch to the BSKN
    /// (0: at once; the default is what the shipped FRN was trained with).
    #[arg(long, default_value_t = tick::SETTLE_TICKS, value_parser = settle_ticks_parser())]
    pub settle_ticks: u32,
    /// The action low-pass α on the FRN's ticks, u ← α·u + (1 − α)·a, in [0, 1) (the default
    /// is what the shipped FRN was trained with; the walking network's stays the paper's 0.9).
    #[arg(long, default_value_t = tick::GETUP_ACTION_FILTER, value_parser = parse_action_filter)]
    pub getup_filter: f64,
    /// How far the FRN's residual reaches: `paper` (the walk's ×1.25) or `full` (knee and
    /// hip pitch to their joint ranges); the default is what the shipped FRN was trained with.
    #[arg(long, value_enum, default_value_t = GETUP_REACH)]
    pub getup_reach: GetUpReach,
    /// The joints' damping on the FRN's ticks, N·m·s/rad, in [0, 10] (the default is what the
    /// shipped FRN was trained with; the walk's stays 3).
    #[arg(long, default_value_t = tick::GETUP_KD, value_parser = parse_getup_kd)]
    pub getup_kd: f64,
}

impl GetUpArgs {
    pub fn get_up(&self) -> GetUp {
        GetUp {
            settle_ticks: self.settle_ticks,
            action_filter: self.getup_filter,
            reach: self.getup_reach,
            damping: self.getup_kd,
        }
    }
}

/// The parser of `--settle-ticks`: 0 to `tick::MAX_SETTLE_TICKS`, refused by clap with the
/// option's name otherwise.
pub fn settle_ticks_parser() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(..=i64::from(tick::MAX_SETTLE_TICKS))
}

/// The parser of `--getup-filter`: an α in [0, 1) (clap names the option when it refuses one).
pub fn parse_action_filter(text: &str) -> Result<f64, String> {
    let alpha: f64 = text
        .parse()
        .map_err(|e| format!("{text:?} is not a number ({e})"))?;
    if tick::valid_action_filter(alpha) {
        Ok(alpha)
    } else {
        Err(format!("{alpha} is outside [0, 1)"))
    }
}

/// The parser of `--getup-kd`: a damping in [0, `tick::MAX_GETUP_KD`] N·m·s/rad.
pub fn parse_getup_kd(text: &str) -> Result<f64, String> {
    let kd: f64 = text
        .parse()
        .map_err(|e| format!("{text:?} is not a number ({e})"))?;
    if (0.0..=tick::MAX_GETUP_KD).contains(&kd) {
        Ok(kd)
    } else {
        Err(format!(
            "{kd} is outside [0, {}] N·m·s/rad",
            tick::MAX_GETUP_KD
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        get_up: GetUpArgs,
    }

    #[test]
    fn the_defaults_are_what_the_shipped_frn_was_trained_with() {
        let cli = Cli::try_parse_from(["x"]).unwrap();
        assert_eq!(cli.get_up.get_up(), GetUp::SHIPPED);
        let config = GetUp::SHIPPED.onto(TickConfig::walking());
        assert_eq!(config.settle_ticks, TickConfig::default().settle_ticks);
        assert_eq!(
            config.getup_action_filter,
            TickConfig::default().getup_action_filter
        );
        assert_eq!(config.fallen_mode, TickConfig::default().fallen_mode);
        assert_eq!(config.getup_kd, TickConfig::default().getup_kd);
    }

    #[test]
    fn controller_args_parse_back_to_the_same_settings() {
        let get_up = GetUp {
            settle_ticks: 7,
            action_filter: 0.65,
            reach: GetUpReach::Full,
            damping: 1.25,
        };
        let argv = std::iter::once("x".to_string()).chain(get_up.controller_args());
        let cli = Cli::try_parse_from(argv).unwrap();
        assert_eq!(cli.get_up.get_up(), get_up);
    }

    #[test]
    fn onto_sets_the_frn_ticks_alone() {
        let get_up = GetUp {
            settle_ticks: 12,
            action_filter: 0.5,
            reach: GetUpReach::Full,
            damping: 1.5,
        };
        let base = TickConfig::walking();
        let config = get_up.onto(base.clone());
        assert_eq!(config.settle_ticks, 12);
        assert_eq!(config.getup_action_filter, 0.5);
        assert_eq!(config.fallen_mode, oscillator::RECOVERY_FULL_REACH);
        assert_eq!(config.getup_kd, [1.5; 5]);
        assert_eq!(config.kd, base.kd);
        // The walk's own settings stay.
        assert_eq!(config.action_filter, base.action_filter);
        assert_eq!(config.standing_mode, base.standing_mode);
        assert_eq!(config.blend_ticks, base.blend_ticks);
    }

    #[test]
    fn out_of_range_values_are_refused_by_name() {
        for (flag, value) in [
            ("--settle-ticks", "101"),
            ("--getup-filter", "1"),
            ("--getup-reach", "long"),
            ("--getup-kd", "-1"),
            ("--getup-kd", "11"),
        ] {
            let given = format!("{flag}={value}");
            let err = match Cli::try_parse_from(["x", given.as_str()]) {
                Err(e) => e.to_string(),
                Ok(_) => panic!("{given} accepted"),
            };
            assert!(err.contains(flag) && err.contains(value), "{err}");
        }
    }
}
