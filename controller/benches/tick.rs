//! One controller tick (observation + policy + FSM + targets) and one loan/send/receive of each
//! message over iceoryx2, in one process.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use tinker_controller::mlp::{Activation, Dense, Mlp, MlpPolicy};
use tinker_controller::observation::OBS_DIM;
use tinker_controller::{Controller, TickConfig, TickInput, ZeroPolicy};
use tinker_shared::NUM_JOINTS;
use tinker_shared::transport::{ControllerPorts, RobotPorts};
use tinker_shared::{JointCommand, RobotState};

fn standing(seq: u64) -> RobotState {
    let mut s = RobotState::zeroed();
    s.seq = seq;
    s.publish_time_ns = seq * 10_000_000;
    s.joint_q = tinker_shared::joints::nominal_pose();
    s.base_height = 0.31;
    s
}

/// Ticks `controller` on fresh standing states, one per iteration.
fn bench_standing(c: &mut Criterion, name: &str, mut controller: Controller) {
    let mut seq = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            seq += 1;
            let s = standing(seq);
            black_box(controller.tick(&TickInput {
                state: Some(&s),
                now_ns: s.publish_time_ns + 1_000,
                tick: seq,
                missed_ticks: 0,
            }))
        })
    });
}

fn tick(c: &mut Criterion) {
    let controller = Controller::new(
        TickConfig::default(),
        Box::new(ZeroPolicy),
        Box::new(ZeroPolicy),
    );
    bench_standing(c, "controller tick (zero policy, standing)", controller);
}

/// A policy the size of the shipped ones (58-128-128-10 tanh, normalisation in front), with
/// deterministic non-trivial weights: the cost does not depend on the values.
fn shipped_size_mlp() -> MlpPolicy {
    let dense = |inputs: usize, outputs: usize, k: usize| Dense {
        inputs,
        outputs,
        weight: (0..inputs * outputs)
            .map(|i| ((i * 31 + k) as f32 * 0.618).sin() * 0.1)
            .collect(),
        bias: (0..outputs)
            .map(|i| (i as f32 * 0.3).cos() * 0.01)
            .collect(),
    };
    let mlp = Mlp::new(
        vec![
            dense(OBS_DIM, 128, 1),
            dense(128, 128, 2),
            dense(128, NUM_JOINTS, 3),
        ],
        Activation::Tanh,
        vec![0.0; OBS_DIM],
        vec![1.0; OBS_DIM],
        5.0,
        None,
    )
    .expect("valid MLP");
    MlpPolicy::new("bench", mlp)
}

fn tick_mlp(c: &mut Criterion) {
    // Standing: the standing slot's MLP runs each tick (one forward pass).
    let controller = Controller::new(
        TickConfig::default(),
        Box::new(shipped_size_mlp()),
        Box::new(shipped_size_mlp()),
    );
    bench_standing(
        c,
        "controller tick (58-128-128-10 MLP, standing)",
        controller,
    );
}

fn transport(c: &mut Criterion) {
    let id = format!("crit{}", std::process::id());
    let mut robot = RobotPorts::open(&id, "crit-robot").expect("robot ports");
    let mut controller = ControllerPorts::open(&id, "crit-controller").expect("controller ports");
    let mut state = RobotState::zeroed();
    c.bench_function("RobotState loan+send+receive (520 B)", |b| {
        b.iter(|| {
            state.seq += 1;
            robot.send_state(&state).unwrap();
            black_box(controller.newest_state().unwrap())
        })
    });
    let mut cmd = JointCommand::zeroed();
    c.bench_function("JointCommand loan+send+receive (504 B)", |b| {
        b.iter(|| {
            cmd.seq += 1;
            controller.send_command(&cmd).unwrap();
            black_box(robot.newest_command().unwrap())
        })
    });
}

criterion_group!(benches, tick, tick_mlp, transport);
criterion_main!(benches);
