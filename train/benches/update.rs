//! One PPO gradient step of the actor and of the critic (128-wide, as trained) on a minibatch
//! of the default size, 3 200 rows: the work the update repeats `epochs × minibatches` times
//! per rollout. Matrix products dominate it; this is where a kernel change shows first.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tinker_controller::observation::BASE_OBS_DIM;
use tinker_shared::NUM_JOINTS;
use tinker_train::net::ActorCritic;
use tinker_train::update::{ActorLearner, ActorSettings, Batch, CriticLearner};

const ROWS: usize = 3_200;

/// A minibatch of fixed pseudo-random rows (observations in ±1, advantages in ±0.5).
fn minibatch() -> Batch {
    let mut seed = 1u32;
    let mut next = move || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
    };
    Batch {
        inputs: BASE_OBS_DIM,
        obs: (0..ROWS * BASE_OBS_DIM).map(|_| next() * 2.0).collect(),
        actions: (0..ROWS * NUM_JOINTS).map(|_| next()).collect(),
        old_logp: (0..ROWS).map(|_| next() - 9.0).collect(),
        advantages: (0..ROWS).map(|_| next()).collect(),
        returns: (0..ROWS).map(|_| next()).collect(),
    }
}

fn update(c: &mut Criterion) {
    let mb = minibatch();
    let mut net = ActorCritic::new(BASE_OBS_DIM, 128, 0.0, 1);
    let settings = ActorSettings {
        clip: 0.2,
        entropy_coef: 0.005,
        max_grad_norm: 1.0,
    };
    let mut actor = ActorLearner::new(&net.actor, 3e-4);
    let mut critic = CriticLearner::new(&net.critic, 3e-4);
    c.bench_function("actor_step_3200", |b| {
        b.iter(|| actor.step(&mut net.actor, &mut net.log_std, black_box(&mb), settings))
    });
    c.bench_function("critic_step_3200", |b| {
        b.iter(|| critic.step(&mut net.critic, black_box(&mb), 0.5, 1.0))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = update
}
criterion_main!(benches);
