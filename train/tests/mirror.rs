//! The left–right mirror (`tinker_controller::mirror`, `tinker_shared::joints::mirror_legs`)
//! against the physics: the robot placed in a pose's mirror image covers the mirrored ground,
//! its sensors give the mirrored observation, and it moves as the mirror image moves under the
//! mirrored servo targets — so a transition's image is one the simulator could have produced.

mod common;

use tinker_controller::mirror;
use tinker_controller::observation::{self, OBS_DIM};
use tinker_shared::joints::{JOINTS, mirror_legs, nominal_pose};
use tinker_shared::{JointKind, NUM_JOINTS};
use tinker_sim::process::bridge::state_from_readings;
use tinker_sim::{Placement, Scene, ServoCommand, ServoMode, SimConfig, SimWorld};

/// The image of a placement in the world's x–z plane.
fn mirrored(p: &Placement) -> Placement {
    Placement {
        joints: mirror_legs(&p.joints),
        xy: [p.xy[0], -p.xy[1]],
        yaw: -p.yaw,
        roll: -p.roll,
        pitch: p.pitch,
        clearance: p.clearance,
    }
}

fn world(p: &Placement) -> SimWorld {
    let scene = Scene {
        robots: vec![*p],
        field: None,
    };
    SimWorld::build(&common::model(), &SimConfig::default(), &scene).unwrap()
}

/// What the FRN would see (zero previous action, the given phase angle).
fn seen(w: &SimWorld, phase: f64) -> [f32; OBS_DIM] {
    let s = state_from_readings(w.readings(), 1, 0);
    let mut out = [0.0; OBS_DIM];
    let u = [0.0; NUM_JOINTS];
    let enc = [phase.sin(), phase.cos()];
    observation::build(&s, &nominal_pose(), &u, enc, None, true, &mut out);
    out
}

/// Poses, and the servo sweeps about them (±0.15 rad for the hip rolls, ±0.3 for the rest),
/// away from the hip rolls' limits, where the image's range differs by 0.08 rad.
fn poses() -> Vec<Placement> {
    let mut q = nominal_pose();
    q[0] = 0.3; // left hip yaw out
    q[1] = 0.05; // left hip roll
    q[2] -= 0.4; // left hip pitch
    q[6] = -0.05; // right hip roll
    q[8] += 0.3; // right knee
    q[9] = -0.2; // right ankle
    for (j, v) in JOINTS.iter().zip(&q) {
        assert!(*v > j.lower && *v < j.upper, "{}", j.name);
    }
    let at = |roll: f64, pitch: f64, yaw: f64| Placement {
        joints: q,
        xy: [0.3, 0.7],
        yaw,
        roll,
        pitch,
        clearance: 0.02,
    };
    vec![
        at(0.0, 0.0, 0.4),
        at(1.4, 0.2, -0.3),  // on a side
        at(0.1, -1.5, 1.0),  // on the back
        at(-0.3, 1.5, -2.0), // on the front
    ]
}

#[test]
fn the_mirrored_pose_covers_the_mirrored_ground_and_reads_the_mirrored_observation() {
    for p in poses() {
        let (a, b) = (world(&p), world(&mirrored(&p)));
        let [[x0, y0], [x1, y1]] = a.robot_footprint(0);
        let [[u0, v0], [u1, v1]] = b.robot_footprint(0);
        for (got, want) in [(u0, x0), (u1, x1), (v0, -y1), (v1, -y0)] {
            // The URDF's torso collision box sits 1.55 mm off the mid-plane: its image is
            // 3.1 mm away. A wrong joint sign moves a foot by centimetres.
            assert!(
                (got - want).abs() < 4e-3,
                "footprint of {p:?}: {got} vs {want}"
            );
        }
        let image = mirror::observation(&seen(&a, 0.5));
        let of_image = seen(&b, 0.5 + std::f64::consts::PI);
        for i in 0..OBS_DIM {
            assert!(
                (image[i] - of_image[i]).abs() < 1e-4,
                "{p:?}: value {i}: {} vs {}",
                image[i],
                of_image[i]
            );
        }
    }
}

#[test]
fn the_mirror_image_moves_as_the_image_of_the_motion() {
    // Half a second in the air under servo targets that sweep the legs, and their images: the
    // two robots' observations stay each other's images. In the air, because on landing
    // rapier's sequential contact solver is not mirror-symmetric (the contacts' order differs
    // between a pose and its image): the same drop onto the ground lands 1–2 rad/s apart in
    // the torso's spin, either way round.
    for p in poses() {
        let p = Placement {
            clearance: 1.5,
            ..p
        };
        let (mut a, mut b) = (world(&p), world(&mirrored(&p)));
        let dt = SimConfig::default().physics.dt;
        let mut worst = 0.0f32;
        for k in 0..(0.5 / dt) as usize {
            let t = k as f64 * dt;
            let q: [f64; NUM_JOINTS] = std::array::from_fn(|i| {
                let amplitude = if JOINTS[i].kind == JointKind::HipRoll {
                    0.15
                } else {
                    0.3
                };
                p.joints[i] + amplitude * (6.0 * t + i as f64).sin()
            });
            let command = |q: &[f64; NUM_JOINTS]| {
                std::array::from_fn(|i| ServoCommand {
                    q_target: q[i],
                    dq_target: 0.0,
                    kp: 20.0,
                    kd: 0.5,
                    tau_ff: 0.0,
                })
            };
            a.set_commands(ServoMode::Active, &command(&q)).unwrap();
            b.set_commands(ServoMode::Active, &command(&mirror_legs(&q)))
                .unwrap();
            a.step();
            b.step();
            let image = mirror::observation(&seen(&a, 0.0));
            let of_image = seen(&b, std::f64::consts::PI);
            for i in 0..41 {
                worst = worst.max((image[i] - of_image[i]).abs());
            }
        }
        // The URDF's small asymmetries (the torso's centre of mass 0.9 mm off the mid-plane)
        // remain: 0.011 rad/s at most here. A wrong sign would be off by the motion itself.
        assert!(worst < 0.05, "{p:?}: worst difference {worst}");
    }
}

#[test]
fn a_mirrored_run_normalises_as_a_symmetric_robot_would() {
    // Its normaliser sees every observation and its image, so the mean of each value the
    // mirror negates is zero (within rounding), and of the legs' blocks each joint's the
    // negative of its partner's.
    let mut trainer = common::frn_trainer(tinker_train::ppo::PpoConfig {
        mirror: true,
        ..common::small_ppo(5)
    });
    for _ in 0..2 {
        trainer.iterate().unwrap();
    }
    let m = &trainer.norm.mean;
    for i in [1usize, 3, 5, 7, 39, 40] {
        assert!(m[i].abs() < 1e-6, "mean of value {i}: {}", m[i]);
    }
    for block in [9usize, 19, 29] {
        for j in 0..NUM_JOINTS {
            let partner = block + tinker_shared::joints::mirror_joint(j);
            assert!(
                (m[block + j] + m[partner]).abs() < 1e-6,
                "value {}",
                block + j
            );
        }
    }
    assert_eq!(
        trainer.env_steps,
        2 * 2 * 16,
        "the images are not env steps"
    );
}
