//! Deterministic check of an FRN policy (ONNX) in the training environment: mean actions, no
//! assist, N episodes of at most 10 s, reported per start (knock-down, lying rotated about body x
//! or y): success (the zero stand held it 1 s after the hand-over) and the episode's ticks, or
//! the last tilt and torso height.
//!
//! `cargo run --release -p tinker-train --example frn_check -- runs/frn/frn.onnx 48 [EFFORT]
//! [--wall | --recorded STARTS.json [--where-it-lay]]` (EFFORT: the share of rated motor effort,
//! 1 by default; 0.5 is the weak-motors fault; `--wall`: every start moved against a wall of the
//! soccer field; `--recorded`: every start a pose from a match's spell down, `tinker falls
//! --poses`, moved clear of a wall it reached into, or with `--where-it-lay` dropped onto it;
//! `--handover-bskn BSKN.onnx`: once up, the robot is handed to that walking network on the
//! walk oscillator, as in a match, and a success is it holding the robot 1 s).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use tinker_controller::onnx::load_mlp;
use tinker_controller::posture::tilt_deg;
use tinker_shared::NUM_JOINTS;
use tinker_sim::{FieldSpec, RobotModel, Scene, SimConfig, SimWorld};
use tinker_train::curriculum::Assist;
use tinker_train::env::{Env, Sampler, scene_builder};
use tinker_train::frn::{FrnTask, Site};
use tinker_train::frozen::FrozenPolicy;
use tinker_train::net::RunningNorm;
use tinker_train::recorded::{self, RecordedStart, load_recorded_starts};

type Outcome = (bool, Option<u32>, f64, f64);

fn main() -> Result<(), String> {
    let mut all: Vec<String> = std::env::args().skip(1).collect();
    let field = FieldSpec::default();
    let mut site = Site::Open;
    if take_flag(&mut all, "--wall") {
        site = Site::AgainstAWall(field);
    }
    let where_it_lay = take_flag(&mut all, "--where-it-lay");
    // The walking network that takes the robot once up, as in a match (default: the zero stand).
    let handover_bskn = match take_value(&mut all, "--handover-bskn")? {
        Some(file) => Some(FrozenPolicy::new(file.clone(), plain_mlp(&file)?)),
        None => None,
    };
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tinker.urdf");
    let model = RobotModel::load(&urdf).map_err(|e| e.to_string())?;
    let config = SimConfig::default();
    if let Some(file) = take_value(&mut all, "--recorded")? {
        let starts =
            load_recorded_starts(std::path::Path::new(&file), &field).map_err(|e| e.to_string())?;
        let starts = lying_fallen(starts, &model, &config, &field, where_it_lay)?;
        site = match where_it_lay {
            false => Site::Recorded(field, starts.into()),
            true => Site::RecordedWhereItLay(field, starts.into()),
        };
    } else if where_it_lay {
        return Err("--where-it-lay needs --recorded".into());
    }
    // The policy's own exploration noise instead of its mean action (the shipped FRN ended
    // training at std 0.72).
    let noise_std: Option<f32> = match take_value(&mut all, "--noise")? {
        Some(v) => Some(
            v.parse()
                .map_err(|_| format!("--noise {v}: not a number"))?,
        ),
        None => None,
    };
    let mut args = all.into_iter();
    let path = args.next().ok_or(
        "usage: frn_check POLICY.onnx [EPISODES] [EFFORT] [--wall | --recorded STARTS.json \
         [--where-it-lay]] [--handover-bskn BSKN.onnx] [--noise STD]",
    )?;
    let episodes: usize = args.next().and_then(|v| v.parse().ok()).unwrap_or(48);
    let effort: f64 = args.next().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    let mlp = plain_mlp(&path)?;
    let mut envs: Vec<Env<FrnTask>> = (0..episodes)
        .map(|i| {
            let log_std = noise_std.map_or(0.0, f32::ln);
            let mut s = Sampler::new(
                mlp.clone(),
                RunningNorm::new(mlp.inputs()),
                [log_std; NUM_JOINTS],
                i as u64,
            );
            s.deterministic = noise_std.is_none();
            let scene = Scene {
                field: site.field().or(handover_bskn.is_some().then_some(field)),
                ..Scene::default()
            };
            let world = scene_builder(&model, &config, scene);
            let mut task = FrnTask::new(Assist::new(0.0));
            task.handover_bskn = handover_bskn.clone();
            // Recorded starts: each episode its own, in the file's order (cycling).
            task.site = match &site {
                Site::Recorded(field, starts) => {
                    Site::Recorded(*field, [starts[i % starts.len()].clone()].into())
                }
                Site::RecordedWhereItLay(field, starts) => {
                    Site::RecordedWhereItLay(*field, [starts[i % starts.len()].clone()].into())
                }
                other => other.clone(),
            };
            let mut env = Env::new(
                world,
                task,
                Arc::new(Mutex::new(s)),
                1000,
                10_000 + i as u64,
            );
            // After the reset `Env::new` ran: it sets the effort its weak-motor draw gives (full).
            env.world.set_effort_scale(effort);
            env
        })
        .collect();
    // Counted now, after the episodes' own resets (an ended episode resets again).
    let on_a_wall: Vec<bool> = envs.iter().map(|e| e.task.starts_on_a_wall > 0).collect();
    // Of those, the ones still reaching past the wall line once settled (the others slid off).
    let half = [field.length / 2.0, field.width / 2.0];
    let still_across = envs
        .iter()
        .zip(&on_a_wall)
        .filter(|(e, w)| {
            let [lo, hi] = e.world.robot_footprint(0);
            **w && (0..2).any(|a| hi[a] > half[a] || lo[a] < -half[a])
        })
        .count();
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
    let walled = on_a_wall.iter().filter(|w| **w).count();
    let walled_up = outcomes
        .iter()
        .zip(&on_a_wall)
        .filter(|((_, o), w)| **w && o.0)
        .count();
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
    if where_it_lay {
        println!(
            "{walled} of the {episodes} starts reached past a wall line, dropped onto it \
             ({still_across} still across it once settled): {walled_up} got up"
        );
    }
    Ok(())
}

/// The recorded starts that lie fallen once put down (as the episode would put them): the others,
/// propped up by the wall they leaned on, would never hand the FRN the robot. Says how many
/// were left out.
fn lying_fallen(
    starts: Vec<RecordedStart>,
    model: &RobotModel,
    config: &SimConfig,
    field: &FieldSpec,
    where_it_lay: bool,
) -> Result<Vec<RecordedStart>, String> {
    let scene = Scene {
        field: Some(*field),
        ..Scene::default()
    };
    let mut world = SimWorld::build(model, config, &scene).map_err(|e| e.to_string())?;
    let n = starts.len();
    let kept: Vec<RecordedStart> = starts
        .into_iter()
        .filter(|s| {
            let placement = s.placement();
            if where_it_lay {
                recorded::where_it_lay(&mut world, field, &placement);
            } else {
                recorded::clear_of_the_walls(&mut world, field, &placement);
            }
            recorded::lies_fallen(&world)
        })
        .collect();
    if kept.len() < n {
        println!(
            "{} of the {n} recorded starts stand once put down (propped on a wall): left out",
            n - kept.len()
        );
    }
    Ok(kept)
}

/// The policy file as a plain MLP (this project's own export), or why not.
fn plain_mlp(file: &str) -> Result<tinker_controller::mlp::Mlp, String> {
    load_mlp(std::path::Path::new(file))
        .map_err(|e| e.to_string())?
        .ok_or_else(|| format!("{file}: not a plain MLP"))
}

/// Removes `flag` from `args`; whether it was there.
fn take_flag(args: &mut Vec<String>, flag: &str) -> bool {
    let at = args.iter().position(|a| a == flag);
    at.map(|i| args.remove(i)).is_some()
}

/// Removes `option` and the value after it from `args`; the value, if the option was there.
fn take_value(args: &mut Vec<String>, option: &str) -> Result<Option<String>, String> {
    let Some(i) = args.iter().position(|a| a == option) else {
        return Ok(None);
    };
    args.remove(i);
    if i >= args.len() {
        return Err(format!("{option} needs a value"));
    }
    Ok(Some(args.remove(i)))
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
