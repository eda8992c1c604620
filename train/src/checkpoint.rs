//! Resumable checkpoints: a directory with the weights (`weights.safetensors`: every layer
//! under its name, `actor.l0.weight` … `critic.l2.bias`, as the first, candle-based trainer
//! wrote them, so its checkpoints still resume) and `state.json` with the log-std, the
//! observation normaliser, the counters and the task's curriculum state (opaque JSON the caller
//! owns, e.g. the current assist force).
//!
//! Not saved: Adam's moment estimates and the random streams. A resumed run restarts the
//! moments — a few iterations of differently sized steps, not a different policy — and is not
//! bit-identical to an uninterrupted one.

use std::path::Path;

use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use serde::{Deserialize, Serialize};
use tinker_shared::NUM_JOINTS;

use crate::env::Task;
use crate::net::ActorCritic;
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

/// The observation values the checkpoint in `dir` was written for (its normaliser's length),
/// if it can be read: what a resumed run's networks must be built to read.
pub fn saved_inputs(dir: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(dir.join("state.json")).ok()?;
    let state: State = serde_json::from_str(&text).ok()?;
    Some(state.norm_mean.len())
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
        let named = self.net.named();
        let views = named
            .iter()
            .map(|(name, shape, data)| {
                TensorView::new(Dtype::F32, shape.clone(), bytemuck::cast_slice(data))
                    .map(|view| (name.clone(), view))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| CheckpointError::Weights(e.to_string()))?;
        safetensors::serialize_to_file(views, None, &tmp_weights)
            .map_err(|e| CheckpointError::Weights(e.to_string()))?;
        std::fs::rename(&tmp_weights, &weights).map_err(io(&weights))?;
        let state = State {
            version: CHECKPOINT_VERSION,
            hidden: self.net.hidden,
            env_steps: self.env_steps,
            iteration: self.iteration,
            wall_s: self.wall_s(),
            log_std: self.net.log_std.to_vec(),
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
        let inputs = self.net.inputs();
        check(
            "observation (normaliser mean)",
            state.norm_mean.len(),
            inputs,
        )?;
        check(
            "observation (normaliser variance)",
            state.norm_var.len(),
            inputs,
        )?;
        self.net = load_weights(&dir.join("weights.safetensors"), &self.net)?;
        self.net.log_std.copy_from_slice(&state.log_std);
        self.norm.mean = state.norm_mean;
        self.norm.var = state.norm_var;
        self.norm.count = state.norm_count;
        self.env_steps = state.env_steps;
        self.iteration = state.iteration;
        self.wall_offset_s = state.wall_s;
        Ok(state.curriculum)
    }
}

/// The network in `path`: every parameter of `like` read under its name, shape checked; the
/// log-std is `like`'s (it lives in `state.json`).
fn load_weights(path: &Path, like: &ActorCritic) -> Result<ActorCritic, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let file = SafeTensors::deserialize(&bytes)
        .map_err(|e| CheckpointError::Weights(format!("{}: {e}", path.display())))?;
    let mut net = like.clone();
    for (name, shape, target) in net.named_mut() {
        let tensor = file
            .tensor(&name)
            .map_err(|e| CheckpointError::Weights(format!("{name}: {e}")))?;
        if tensor.dtype() != Dtype::F32 || tensor.shape() != shape.as_slice() {
            return Err(CheckpointError::Weights(format!(
                "{name} is {:?} {:?}, the network needs F32 {shape:?}",
                tensor.dtype(),
                tensor.shape()
            )));
        }
        for (v, b) in target.iter_mut().zip(tensor.data().chunks_exact(4)) {
            *v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        }
    }
    Ok(net)
}
