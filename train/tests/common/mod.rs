//! What the tests share: the robot model, a field with the robot on it, and a small FRN
//! trainer (two environments, short rollouts, a narrow network).

#![allow(dead_code)] // each test file uses its own part

use tinker_sim::{FieldSpec, Placement, RobotModel, Scene, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::{Env, scene_builder};
use tinker_train::frn::FrnTask;
use tinker_train::ppo::{PpoConfig, Trainer};

/// The project's robot description.
pub fn model() -> RobotModel {
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tinker.urdf");
    RobotModel::load(&urdf).unwrap()
}

/// The soccer field with one robot (robot 0) and the ball, default configuration.
pub fn field_world(field: FieldSpec) -> SimWorld {
    field_builder(field)()
}

/// What builds [`field_world`], for an environment.
pub fn field_builder(field: FieldSpec) -> impl FnMut() -> SimWorld + Send + 'static {
    let scene = Scene {
        robots: vec![Placement::default()],
        field: Some(field),
    };
    scene_builder(&model(), &SimConfig::default(), scene)
}

/// The small settings: 2 environments × 16 steps, 32 hidden units, one rollout thread.
pub fn small_ppo(seed: u64) -> PpoConfig {
    PpoConfig {
        envs: 2,
        horizon: 16,
        hidden: 32,
        seed,
        threads: 1,
        ..PpoConfig::default()
    }
}

pub fn frn_trainer(ppo: PpoConfig) -> Trainer<FrnTask> {
    let model = model();
    let config = SimConfig::default();
    Trainer::new(ppo, |i, sampler| {
        Env::new(
            scene_builder(&model, &config, Scene::default()),
            FrnTask::new(Assist::new(50.0)),
            sampler,
            100,
            i as u64,
        )
    })
    .unwrap()
}

pub fn small_frn_trainer(seed: u64, max_std: Option<f32>, threads: usize) -> Trainer<FrnTask> {
    frn_trainer(PpoConfig {
        max_std,
        threads,
        ..small_ppo(seed)
    })
}

/// A file `name` in this test process's scratch directory.
pub fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tinker-train-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
