//! Helpers shared by the simulator tests.
#![allow(dead_code)]

use tinker_sim::{RobotModel, SimConfig, SimWorld};

pub const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/tinker.urdf");

pub fn model() -> RobotModel {
    RobotModel::load(URDF).expect("the shipped URDF loads")
}

pub fn world() -> SimWorld {
    SimWorld::new(&model(), &SimConfig::default()).expect("the default world builds")
}

/// A unique scratch file path for this test process.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tinker-sim-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
