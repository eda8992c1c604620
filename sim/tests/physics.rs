//! The simulator as robot hardware: it stands, respects joint limits, collapses when limp, falls
//! when pushed hard, and repeats itself bit for bit.

mod common;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tinker_controller::posture;
use tinker_shared::{JOINTS, NUM_JOINTS};
use tinker_sim::stand::{PostureTrack, run_stand};
use tinker_sim::{Placement, SensorReadings, ServoCommand, ServoMode, SimConfig, SimWorld};

#[test]
fn stands_ten_seconds_in_the_nominal_pose() {
    let mut world = common::world();
    let r = run_stand(&mut world, 10.0);
    assert!(!r.fell, "{r:?}");
    assert!(r.max_tilt_deg < 5.0, "{r:?}");
    assert!(r.drift_m < 0.05, "{r:?}");
    // Spawned at 0.317 m (the crouch with no sag); gravity sag under kp 100 costs a few mm.
    assert!(
        r.min_base_height_m > 0.29 && r.max_base_height_m < 0.33,
        "{r:?}"
    );
    // The joints are still at the crouch (sag only).
    let q = world.readings().joints.q;
    let nominal = tinker_shared::joints::nominal_pose();
    for i in 0..NUM_JOINTS {
        assert!(
            (q[i] - nominal[i]).abs() < 0.1,
            "{} at {} vs {}",
            JOINTS[i].name,
            q[i],
            nominal[i]
        );
    }
}

#[test]
fn spawns_with_soles_on_the_ground() {
    let world = common::world();
    let r = world.readings();
    // docs/sources.md §1: base-origin height 0.3171 m in the d0 = 0.5 crouch.
    let z = r.truth.base_position[2];
    assert!((z - 0.3171).abs() < 1e-3, "spawn height {z}");
    assert!(posture::tilt_deg(r.imu.orientation) < 1e-3);
}

/// Worst joint-limit overshoot of a random-target run, per joint, rad.
///
/// Targets up to 0.5 rad beyond either limit, stiff random gains, random velocity targets and
/// feed-forward torques, re-drawn every 0.2 s while the robot falls and flails.
fn random_target_overshoot(config: &SimConfig, seed: u64, steps: usize) -> [f64; NUM_JOINTS] {
    let mut world = SimWorld::new(&common::model(), config).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = [0.0f64; NUM_JOINTS];
    for step in 0..steps {
        if step % 20 == 0 {
            let mut cmds = [ServoCommand::default(); NUM_JOINTS];
            for (c, j) in cmds.iter_mut().zip(JOINTS.iter()) {
                *c = ServoCommand {
                    q_target: rng.random_range(j.lower - 0.5..j.upper + 0.5),
                    dq_target: rng.random_range(-5.0..5.0),
                    kp: rng.random_range(20.0..150.0),
                    kd: rng.random_range(0.5..4.0),
                    tau_ff: rng.random_range(-j.effort..j.effort),
                };
            }
            world.set_commands(ServoMode::Active, &cmds).unwrap();
        }
        world.step();
        let r = world.readings();
        for (i, j) in JOINTS.iter().enumerate() {
            let q = r.joints.q[i];
            worst[i] = worst[i].max((j.lower - q).max(q - j.upper).max(0.0));
            assert!(
                r.joints.tau[i].abs() <= j.effort,
                "{} torque {}",
                j.name,
                r.joints.tau[i]
            );
        }
    }
    worst
}

/// The end stops are rapier limit constraints acting on the substeps of a 10 ms step. A joint
/// whose *velocity* would carry it across a stop is stopped at the stop (the speculative stops of
/// `robot.rs`); what can still get past is the motion gained *within* one step from rest, which
/// full effort on the lightest possible DoF (inertia = armature) bounds by ½·(effort/armature)·dt²
/// (0.1 rad for the 20 N·m joints, 0.06 rad for the 12 N·m ones at the defaults). Without the
/// speculative stops the same run overshoots an ankle by 0.12 rad, past its 0.06 rad envelope.
/// The servo itself never targets beyond a limit (unit-tested in `servo.rs`).
fn within_step_envelope(config: &SimConfig, effort: f64) -> f64 {
    let dt = config.physics.dt;
    0.5 * effort / config.physics.armature * dt * dt
}

#[test]
fn joint_limits_hold_during_random_targets() {
    let mut fine = SimConfig::default();
    fine.physics.solver_iterations = 8;
    for (config, seeds) in [(SimConfig::default(), 0..4u64), (fine, 0..1u64)] {
        for seed in seeds {
            let worst = random_target_overshoot(&config, seed, 1000);
            eprintln!(
                "{} substeps, seed {seed}: worst overshoot per joint {worst:.4?} rad",
                config.physics.solver_iterations
            );
            for (j, w) in JOINTS.iter().zip(worst) {
                let envelope = within_step_envelope(&config, j.effort);
                assert!(
                    w <= envelope,
                    "seed {seed}: {} {w:.4} rad past its stop",
                    j.name
                );
            }
        }
    }
}

fn run(world: &mut SimWorld, seconds: f64) -> PostureTrack {
    let mut track = PostureTrack::new(world.readings());
    let steps = (seconds / world.config().physics.dt).round() as u64;
    for _ in 0..steps {
        world.step();
        track.record(world.readings());
    }
    track
}

#[test]
fn zero_torque_collapses_within_three_seconds() {
    let mut world = common::world();
    world.set_mode(ServoMode::ZeroTorque);
    let track = run(&mut world, 3.0);
    let t = track.fell_at_s.expect("a limp robot must collapse");
    assert!(t < 3.0, "fell at {t}");
    assert!(world.readings().joints.tau.iter().all(|&t| t == 0.0));
}

#[test]
fn damping_mode_sinks_slowly_but_does_not_hold() {
    let mut world = common::world();
    world.set_mode(ServoMode::Damping);
    let track = run(&mut world, 5.0);
    assert!(
        track.fell_at_s.is_some(),
        "kp = 0 cannot hold a crouch: {track:?}"
    );
}

#[test]
fn lateral_push_knocks_it_over_and_a_nudge_does_not() {
    // Measured threshold at kp 100: ~8 N·s lateral (docs/sources.md §6); 10 N·s is 1.25x.
    let mut world = common::world();
    run(&mut world, 1.0);
    world.push([0.0, 10.0, 0.0]);
    let track = run(&mut world, 3.0);
    assert!(
        track.fell_at_s.is_some(),
        "10 N·s sideways must topple it: {track:?}"
    );
    let lying = world.readings().truth.base_position[2];
    assert!(lying < 0.22, "it ends lying, base at {lying}");

    let mut world = common::world();
    run(&mut world, 1.0);
    world.push([0.0, 1.0, 0.0]);
    let track = run(&mut world, 3.0);
    assert!(
        track.fell_at_s.is_none(),
        "1 N·s must not topple it: {track:?}"
    );
    assert!(
        track.max_tilt_deg > 0.1,
        "the nudge must be felt: {track:?}"
    );
}

#[test]
fn sustained_upward_force_lifts_it() {
    // Force above the weight (96.9 N) for 0.5 s: the robot leaves the ground.
    let mut world = common::world();
    world.set_sustained_force([0.0, 0.0, 150.0]);
    run(&mut world, 0.5);
    let z = world.readings().truth.base_position[2];
    assert!(z > 0.4, "torso at {z}");
    world.set_sustained_force([0.0, 0.0, 0.0]);
}

#[test]
fn feed_forward_torque_turns_the_joint_its_way() {
    // In the air (0.3 m up), hip yaw free of gravity: a +/- feed-forward torque with zero gains
    // (the direct-torque path) and with a soft spring (the folded path) turns it that way.
    let model = common::model();
    for (kp, kd) in [(0.0, 0.0), (10.0, 0.5)] {
        for sign in [1.0, -1.0] {
            let placement = Placement {
                clearance: 0.3,
                ..Placement::default()
            };
            let mut world =
                SimWorld::with_placement(&model, &SimConfig::default(), &placement).unwrap();
            let mut cmds = [ServoCommand::default(); NUM_JOINTS];
            let nominal = tinker_shared::joints::nominal_pose();
            for i in 0..NUM_JOINTS {
                cmds[i] = ServoCommand::hold(nominal[i], 100.0, 3.0);
            }
            cmds[0] = ServoCommand {
                q_target: 0.0,
                dq_target: 0.0,
                kp,
                kd,
                tau_ff: sign * 2.0,
            };
            world.set_commands(ServoMode::Active, &cmds).unwrap();
            for _ in 0..10 {
                world.step();
            }
            let q = world.readings().joints.q[0];
            assert!(q * sign > 0.05, "kp {kp}: tau_ff {} gave q {q}", sign * 2.0);
            if kp == 0.0 {
                let tau = world.readings().joints.tau[0];
                assert_eq!(tau, sign * 2.0, "reported torque");
            }
        }
    }
}

#[test]
fn bad_command_is_refused_and_counted() {
    let mut world = common::world();
    let mut cmds = [ServoCommand::hold(0.0, 50.0, 1.0); NUM_JOINTS];
    cmds[4].q_target = f64::INFINITY;
    let err = world.set_commands(ServoMode::Active, &cmds).unwrap_err();
    assert!(err.to_string().contains("J_L4_ankle"), "{err}");
    assert_eq!(world.rejected_commands(), 1);
    // The previous (nominal hold) command stays in force: it still stands.
    let track = run(&mut world, 2.0);
    assert!(track.fell_at_s.is_none());
}

fn bits(r: &SensorReadings) -> Vec<u64> {
    let mut v = vec![r.time.to_bits()];
    v.extend(r.imu.orientation.iter().map(|x| x.to_bits()));
    v.extend(r.imu.gyro.iter().map(|x| x.to_bits()));
    v.extend(r.imu.accel.iter().map(|x| x.to_bits()));
    v.extend(r.joints.q.iter().map(|x| x.to_bits()));
    v.extend(r.joints.dq.iter().map(|x| x.to_bits()));
    v.extend(r.joints.tau.iter().map(|x| x.to_bits()));
    v.extend(r.truth.base_position.iter().map(|x| x.to_bits()));
    v.extend(r.truth.base_linear_velocity.iter().map(|x| x.to_bits()));
    v
}

fn scripted_run(seed: u64) -> Vec<Vec<u64>> {
    let mut config = SimConfig::default();
    config.sensors.seed = seed;
    config.sensors.gyro_noise = 0.01;
    config.sensors.joint_position_noise = 0.001;
    let mut world = SimWorld::new(&common::model(), &config).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut out = Vec::new();
    for step in 0..600 {
        if step == 150 {
            world.push([2.0, -3.0, 0.0]);
        }
        if step % 25 == 0 {
            let nominal = tinker_shared::joints::nominal_pose();
            let mut cmds = [ServoCommand::default(); NUM_JOINTS];
            for i in 0..NUM_JOINTS {
                cmds[i] = ServoCommand::hold(nominal[i] + rng.random_range(-0.2..0.2), 80.0, 2.0);
            }
            world.set_commands(ServoMode::Active, &cmds).unwrap();
        }
        world.step();
        out.push(bits(world.readings()));
    }
    out
}

#[test]
fn same_config_and_seed_give_a_bit_identical_trajectory() {
    let a = scripted_run(42);
    let b = scripted_run(42);
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "trajectories differ at step {k}");
    }
    let c = scripted_run(43);
    assert_ne!(a, c, "a different noise seed must change the readings");
}
