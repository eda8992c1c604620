//! `tinker-train`: PPO training of Tinker's policies over the in-process simulator, running the
//! controller's own tick, and ONNX export of the result.

pub mod adam;
pub mod bench;
pub mod bskn;
pub mod checkpoint;
pub mod curriculum;
pub mod dense;
pub mod env;
pub mod export;
pub mod frn;
pub mod frozen;
pub mod handover;
pub mod net;
pub mod opponent;
pub mod posture_terms;
pub mod ppo;
pub mod profile;
pub mod randomize;
pub mod recorded;
pub mod recovery_start;
pub mod run;
pub mod starts;
pub mod symmetry;
pub mod update;
pub mod walk;
pub mod warm_start;
