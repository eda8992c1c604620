//! The training environment's hand-over accounting: with the zero stand in the standing slot (or
//! a frozen walking network, `FrnTask::handover_bskn`), each transition is exactly one action of
//! the policy under training, and every episode ends in exactly one terminal or truncated
//! transition.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rand_chacha::ChaCha8Rng;
use tinker_controller::TickConfig;

use tinker_controller::observation::BASE_OBS_DIM;
use tinker_controller::onnx::load_mlp;
use tinker_shared::NUM_JOINTS;
use tinker_sim::{FieldSpec, Placement, Scene, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::{Env, Outcome, STALL_EPISODES, Sampler, Task, scene_builder};
use tinker_train::frn::FrnTask;
use tinker_train::frozen::FrozenPolicy;
use tinker_train::net::{ActorCritic, RunningNorm};

#[test]
fn transitions_are_policy_actions_and_episodes_end_once() {
    let world = scene_builder(&common::model(), &SimConfig::default(), Scene::default());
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
    check_accounting(common::field_builder(FieldSpec::default()), task);
}

fn check_accounting(world: impl FnMut() -> SimWorld + Send + 'static, task: FrnTask) {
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

/// A task whose episodes never reach the policy on the first world the environment builds (the
/// zero stand holds the robot throughout), and do on every later one: a stand-in for a world
/// the physics or the tick can no longer run.
struct StallsOnTheFirstWorld {
    builds: Arc<AtomicUsize>,
}

impl Task for StallsOnTheFirstWorld {
    fn reset(&mut self, world: &mut SimWorld, _rng: &mut ChaCha8Rng) {
        world.place(&Placement::default());
    }
    fn before_step(&mut self, _world: &mut SimWorld, _step: u32) {}
    fn reward(&mut self, _world: &SimWorld, _u: &[f64; NUM_JOINTS]) -> (f32, Outcome) {
        (1.0, Outcome::Continue)
    }
    fn tick_config(&self) -> TickConfig {
        TickConfig::default()
    }
    fn fallen_slot_only(&self) -> bool {
        self.builds.load(Ordering::SeqCst) < 2
    }
}

#[test]
fn a_world_whose_episodes_never_reach_the_policy_is_built_afresh_and_counted() {
    let builds = Arc::new(AtomicUsize::new(0));
    let mut build = scene_builder(&common::model(), &SimConfig::default(), Scene::default());
    let counted = Arc::clone(&builds);
    let world = move || {
        counted.fetch_add(1, Ordering::SeqCst);
        build()
    };
    let norm = RunningNorm::new(BASE_OBS_DIM);
    let net = ActorCritic::new(BASE_OBS_DIM, 16, 0.0, 1);
    let sampler = Arc::new(Mutex::new(Sampler::new(
        net.runtime_mlp(&norm).unwrap(),
        norm,
        [0.0; NUM_JOINTS],
        7,
    )));
    let task = StallsOnTheFirstWorld {
        builds: Arc::clone(&builds),
    };
    let episode_len = 30;
    let mut env = Env::new(world, task, sampler.clone(), episode_len, 3);
    assert_eq!(env.rebuilt_worlds, 0);
    let t = env.step();
    assert!(t.reward.is_finite());
    assert_eq!(builds.load(Ordering::SeqCst), 2, "one world given up");
    assert_eq!(env.rebuilt_worlds, 1);
    assert!(
        sampler.lock().unwrap().calls >= 1,
        "the policy acts on the fresh world"
    );
    // The stalled episodes ended (by their time limit) before the rebuild; none reached PPO.
    assert!(env.outcomes.len() >= STALL_EPISODES as usize - 1);
    assert!(env.outcomes.iter().all(|&(ticks, _)| ticks == episode_len));
}
