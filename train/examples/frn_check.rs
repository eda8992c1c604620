//! Deterministic check of an FRN policy (ONNX) in the training environment: mean actions, no
//! assist, N episodes of at most 10 s, reported per start (knock-down, lying rotated about body x
//! or y): success (the zero stand held it 1 s after the hand-over) and the episode's ticks, or
//! the last tilt and torso height.
//!
//! `cargo run --release -p tinker-train --example frn_check -- runs/frn/frn.onnx 48 [EFFORT]`
//! (EFFORT: the share of rated motor effort, 1 by default; 0.5 is the weak-motors fault).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use tinker_controller::onnx::load_mlp;
use tinker_controller::posture::tilt_deg;
use tinker_shared::NUM_JOINTS;
use tinker_sim::{RobotModel, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::{Env, Sampler};
use tinker_train::frn::FrnTask;
use tinker_train::net::RunningNorm;

type Outcome = (bool, Option<u32>, f64, f64);

fn main() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: frn_check POLICY.onnx [EPISODES] [EFFORT]")?;
    let episodes: usize = args.next().and_then(|v| v.parse().ok()).unwrap_or(48);
    let effort: f64 = args.next().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    let mlp = load_mlp(std::path::Path::new(&path))
        .map_err(|e| e.to_string())?
        .ok_or("not a plain MLP")?;
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tinker.urdf");
    let model = RobotModel::load(&urdf).map_err(|e| e.to_string())?;
    let config = SimConfig::default();
    let mut envs: Vec<Env<FrnTask>> = (0..episodes)
        .map(|i| {
            let mut s = Sampler::new(
                mlp.clone(),
                RunningNorm::default(),
                [0.0; NUM_JOINTS],
                i as u64,
            );
            s.deterministic = true;
            let mut world = SimWorld::new(&model, &config).expect("world");
            world.set_effort_scale(effort);
            Env::new(
                world,
                FrnTask::new(Assist::new(0.0)),
                Arc::new(Mutex::new(s)),
                1000,
                10_000 + i as u64,
            )
        })
        .collect();
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get());
    let chunk = envs.len().div_ceil(threads);
    let outcomes: Vec<(String, Outcome)> = std::thread::scope(|scope| {
        let handles: Vec<_> = envs
            .chunks_mut(chunk)
            .map(|part| scope.spawn(move || part.iter_mut().map(run).collect::<Vec<_>>()))
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("thread"))
            .collect()
    });
    let mut by_start: BTreeMap<String, Vec<Outcome>> = BTreeMap::new();
    for (start, o) in outcomes {
        by_start.entry(start).or_default().push(o);
    }
    let mut total_up = 0;
    for (start, v) in &by_start {
        let up = v.iter().filter(|x| x.0).count();
        total_up += up;
        println!("{start:<16} {up}/{} succeeded", v.len());
        for (ok, first, tilt, z) in v {
            if *ok {
                println!("    up, episode {} ticks", first.unwrap_or(0));
            } else {
                println!("    not up: last tilt {tilt:5.1}°, torso {z:.3} m");
            }
        }
    }
    println!("all: {total_up}/{episodes}");
    Ok(())
}

fn run(e: &mut Env<FrnTask>) -> (String, Outcome) {
    let start = format!("{:?}", e.task.start);
    let mut last = (0.0, 0.0);
    while e.outcomes.is_empty() {
        e.step();
        if e.outcomes.is_empty() {
            let r = e.world.readings();
            last = (tilt_deg(r.imu.orientation), r.truth.base_position[2]);
        }
    }
    let (ticks, success) = e.outcomes[0];
    (start, (success, success.then_some(ticks), last.0, last.1))
}
