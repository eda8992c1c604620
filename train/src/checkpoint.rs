//! Resumable checkpoints: a directory with the weights (`weights.safetensors`, candle's VarMap),
//! and `state.json` with the log-std, the observation normaliser, the counters and the task's
//! curriculum state (opaque JSON the caller owns, e.g. the current assist force).
//!
//! Not saved: Adam's moment estimates (candle 0.11's `AdamW` keeps them private) and the random
//! streams. A resumed run restarts the moments — a few iterations of differently sized steps,
//! not a different policy — and is not bit-identical to an uninterrupted one.

use std::path::Path;

use candle_core::Tensor;
use serde::{Deserialize, Serialize};
use tinker_controller::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

use crate::env::Task;
use crate::ppo::Trainer;

/// Bumped when the directory's contents change meaning.
pub const CHECKPOINT_VERSION: u32 = 1;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CheckpointError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a checkpoint state: {source}")]
    Parse {
        path: String,
        source: serde_json::Error,
    },
    #[error("{path}: checkpoint version {found}, this build reads {CHECKPOINT_VERSION}")]
    Version { path: String, found: u32 },
    #[error("checkpoint {what} has {found} values, the network needs {expected}")]
    Shape {
        what: &'static str,
        found: usize,
        expected: usize,
    },
    #[error("weights: {0}")]
    Weights(String),
}

#[derive(Debug, Serialize, Deserialize)]
struct State {
    version: u32,
    hidden: usize,
    env_steps: u64,
    iteration: usize,
    wall_s: f64,
    log_std: Vec<f32>,
    norm_mean: Vec<f64>,
    norm_var: Vec<f64>,
    norm_count: f64,
    curriculum: serde_json::Value,
}

impl<T: Task> Trainer<T> {
    /// Writes the checkpoint into `dir` (created if missing); `state.json` last and by rename,
    /// so a crash mid-write leaves the previous checkpoint readable.
    pub fn save_checkpoint(
        &self,
        dir: &Path,
        curriculum: serde_json::Value,
    ) -> Result<(), CheckpointError> {
        let io = |path: &Path| {
            let path = path.display().to_string();
            move |source| CheckpointError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let weights = dir.join("weights.safetensors");
        let tmp_weights = dir.join("weights.safetensors.tmp");
        self.net
            .varmap
            .save(&tmp_weights)
            .map_err(|e| CheckpointError::Weights(e.to_string()))?;
        std::fs::rename(&tmp_weights, &weights).map_err(io(&weights))?;
        let state = State {
            version: CHECKPOINT_VERSION,
            hidden: self.net.hidden,
            env_steps: self.env_steps,
            iteration: self.iteration,
            wall_s: self.wall_s(),
            log_std: self
                .net
                .log_std_values()
                .map_err(|e| CheckpointError::Weights(e.to_string()))?,
            norm_mean: self.norm.mean.clone(),
            norm_var: self.norm.var.clone(),
            norm_count: self.norm.count,
            curriculum,
        };
        let path = dir.join("state.json");
        let tmp = dir.join("state.json.tmp");
        let text = serde_json::to_string_pretty(&state).expect("checkpoint state serialises");
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))?;
        Ok(())
    }

    /// Loads a checkpoint written by [`Trainer::save_checkpoint`] into this trainer (built with
    /// the same hidden size); returns the caller's curriculum state.
    pub fn load_checkpoint(&mut self, dir: &Path) -> Result<serde_json::Value, CheckpointError> {
        let path = dir.join("state.json");
        let text = std::fs::read_to_string(&path).map_err(|source| CheckpointError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let state: State =
            serde_json::from_str(&text).map_err(|source| CheckpointError::Parse {
                path: path.display().to_string(),
                source,
            })?;
        if state.version != CHECKPOINT_VERSION {
            return Err(CheckpointError::Version {
                path: path.display().to_string(),
                found: state.version,
            });
        }
        let check = |what, found: usize, expected: usize| {
            if found == expected {
                Ok(())
            } else {
                Err(CheckpointError::Shape {
                    what,
                    found,
                    expected,
                })
            }
        };
        check("hidden size", state.hidden, self.net.hidden)?;
        check("log-std", state.log_std.len(), NUM_JOINTS)?;
        check("normaliser mean", state.norm_mean.len(), OBS_DIM)?;
        check("normaliser variance", state.norm_var.len(), OBS_DIM)?;
        let weights = |e: candle_core::Error| CheckpointError::Weights(e.to_string());
        self.net
            .varmap
            .load(dir.join("weights.safetensors"))
            .map_err(weights)?;
        let log_std = Tensor::from_slice(&state.log_std, NUM_JOINTS, &candle_core::Device::Cpu)
            .map_err(weights)?;
        self.net.log_std.set(&log_std).map_err(weights)?;
        self.norm.mean = state.norm_mean;
        self.norm.var = state.norm_var;
        self.norm.count = state.norm_count;
        self.env_steps = state.env_steps;
        self.iteration = state.iteration;
        self.wall_offset_s = state.wall_s;
        Ok(state.curriculum)
    }
}
