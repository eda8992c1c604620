//! The BSKN's get-up starts: the robot starts lying, the frozen FRN in the fallen slot gets it
//! up, and only from the posture FSM's hand-over on is anything rewarded — the policy under
//! training is handed the robot the way a match hands it over.

mod common;

use std::sync::{Arc, Mutex};

use tinker_controller::onnx::load_mlp;
use tinker_controller::posture::tilt_deg;
use tinker_sim::FieldSpec;
use tinker_train::bskn::BsknTask;
use tinker_train::env::{Env, Sampler};
use tinker_train::frozen::FrozenPolicy;
use tinker_train::net::RunningNorm;

fn asset(relative: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(relative)
}

#[test]
fn getup_starts_reward_nothing_until_the_frn_hands_over() {
    let field = FieldSpec::default();
    let world = common::field_builder(field);
    let frn = load_mlp(&asset("assets/policies/frn.onnx"))
        .unwrap()
        .unwrap();
    let bskn = load_mlp(&asset("assets/policies/bskn.onnx"))
        .unwrap()
        .unwrap();
    let mut sampler = Sampler::new(bskn.clone(), RunningNorm::new(bskn.inputs()), [-1.0; 10], 5);
    sampler.deterministic = true;
    let sampler = Arc::new(Mutex::new(sampler));
    let mut task = BsknTask::new(field);
    task.getup = Some((FrozenPolicy::new("frn".to_string(), frn), 1.0));
    let mut env = Env::new(world, task, sampler.clone(), 2000, 11);
    let start_tilt = tilt_deg(env.world.readings().imu.orientation);
    assert!(
        start_tilt > 45.0,
        "a get-up start lies: tilt {start_tilt:.0}°"
    );

    // The controller's first state is lying, so its FSM starts fallen (as after any outage):
    // the FRN has the robot from the first tick, and the policy under training draws its first
    // action at the hand-over. The first transition is returned once the second action is
    // drawn, one tick after the hand-over.
    let t = env.step();
    let r = env.world.readings();
    let (tilt, z, time) = (
        tilt_deg(r.imu.orientation),
        r.truth.base_position[2],
        env.world.time(),
    );
    assert!(
        env.outcomes.is_empty(),
        "the get-up did not end the episode"
    );
    assert!(
        tilt < 25.0 && z > 0.22,
        "handed over up: tilt {tilt:.0}°, torso {z:.2} m"
    );
    assert!(
        time > 0.3,
        "the FRN took {time:.2} s to get it up, not nothing"
    );
    assert_eq!(sampler.lock().unwrap().calls, 2);
    assert!(t.reward.is_finite() && t.reward >= 0.0);
    assert!(!t.terminal && !t.truncated);
    // From then on it is an ordinary episode: it ends once, and says it was a get-up start.
    while env.outcomes.is_empty() {
        env.step();
    }
    assert!(env.task.ended.len() == 1 && env.task.ended[0].getup);
}
