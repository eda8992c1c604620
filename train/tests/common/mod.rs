//! A small FRN trainer for the tests: two environments, short rollouts, a narrow network.

use tinker_sim::{RobotModel, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::Env;
use tinker_train::frn::FrnTask;
use tinker_train::ppo::{PpoConfig, Trainer};

pub fn small_frn_trainer(seed: u64, max_std: Option<f32>, threads: usize) -> Trainer<FrnTask> {
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tinker.urdf");
    let model = RobotModel::load(&urdf).unwrap();
    let config = SimConfig::default();
    let ppo = PpoConfig {
        envs: 2,
        horizon: 16,
        hidden: 32,
        seed,
        threads,
        max_std,
        ..PpoConfig::default()
    };
    Trainer::new(ppo, |i, sampler| {
        let world = SimWorld::new(&model, &config).unwrap();
        Env::new(
            world,
            FrnTask::new(Assist::new(50.0)),
            sampler,
            100,
            i as u64,
        )
    })
    .unwrap()
}
