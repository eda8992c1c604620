//! The training environment's hand-over accounting: with the zero stand in the standing slot (or
//! a frozen walking network, `FrnTask::handover_bskn`), each transition is exactly one action of
//! the policy under training, and every episode ends in exactly one terminal or truncated
//! transition.

mod common;

use std::sync::{Arc, Mutex};

use tinker_controller::observation::BASE_OBS_DIM;
use tinker_controller::onnx::load_mlp;
use tinker_shared::NUM_JOINTS;
use tinker_sim::{FieldSpec, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::{Env, Sampler};
use tinker_train::frn::FrnTask;
use tinker_train::frozen::FrozenPolicy;
use tinker_train::net::{ActorCritic, RunningNorm};

#[test]
fn transitions_are_policy_actions_and_episodes_end_once() {
    let world = SimWorld::new(&common::model(), &SimConfig::default()).unwrap();
    check_accounting(world, FrnTask::new(Assist::new(90.0)));
}

#[test]
fn with_the_walking_network_taking_over_the_accounting_holds_too() {
    // The shipped BSKN in the standing slot, on the field (it sees the ball and the goals); it
    // acts without drawing from the sampler, so the sampler's calls are still the FRN's.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/policies/bskn.onnx");
    let mlp = load_mlp(&path).unwrap().expect("a plain MLP");
    let mut task = FrnTask::new(Assist::new(90.0));
    task.handover_bskn = Some(FrozenPolicy::new("bskn", mlp));
    check_accounting(common::field_world(FieldSpec::default()), task);
}

fn check_accounting(world: SimWorld, task: FrnTask) {
    let net = ActorCritic::new(BASE_OBS_DIM, 32, 0.0, 1);
    let norm = RunningNorm::new(BASE_OBS_DIM);
    let sampler = Arc::new(Mutex::new(Sampler::new(
        net.runtime_mlp(&norm).unwrap(),
        norm,
        [0.0; NUM_JOINTS],
        7,
    )));
    // A strong assist, so that some episodes get up and end by success.
    let mut env = Env::new(world, task, sampler.clone(), 400, 3);
    let mut transitions = 0u64;
    let mut ends = 0usize;
    for _ in 0..3000 {
        let t = env.step();
        transitions += 1;
        assert!(t.reward.is_finite());
        assert!(!(t.terminal && t.truncated));
        ends += (t.terminal || t.truncated) as usize;
    }
    let calls = sampler.lock().unwrap().calls;
    // The last action drawn may still be collecting its reward.
    assert!(
        calls == transitions || calls == transitions + 1,
        "{calls} actions drawn, {transitions} transitions"
    );
    assert_eq!(
        ends,
        env.outcomes.len(),
        "one ending transition per episode"
    );
    assert!(ends >= 2, "{ends} episodes ended");
    // Episodes that ended by success are shorter than the limit; the rest ran to it.
    for (ticks, success) in &env.outcomes {
        if !success {
            assert_eq!(*ticks, 400);
        }
    }
}
