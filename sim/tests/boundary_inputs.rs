//! What crosses the simulator's boundary, arbitrary and mutated: the bytes of `JointCommand` as
//! shared memory hands them over, the URDF and the TOML configuration. No input may panic or
//! hang; a command either is refused (and counted) or leaves the physics finite. A short pass
//! runs in CI; `TINKER_FUZZ_CASES=N` runs N.

mod common;

use std::path::Path;

use proptest::prelude::*;
use tinker_shared::messages::WireServoMode;
use tinker_shared::{JointCommand, LAYOUT_VERSION, joints};
use tinker_sim::process::{SimReport, apply_wire_command};
use tinker_sim::{RobotModel, SimConfig};

const COMMAND_BYTES: usize = std::mem::size_of::<JointCommand>();

fn cases(default: u32) -> u32 {
    std::env::var("TINKER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A command a controller would send: hold the nominal pose.
fn valid_command() -> JointCommand {
    let mut c = JointCommand::zeroed();
    c.layout_version = LAYOUT_VERSION;
    c.mode = WireServoMode::Active as u32;
    c.seq = 1;
    c.session = 1;
    c.q_target = joints::nominal_pose();
    c.kp = [100.0; joints::NUM_JOINTS];
    c.kd = [2.0; joints::NUM_JOINTS];
    c
}

/// Applies `cmd` as the simulator's intake does, steps, and checks the physics stayed finite.
fn apply_and_step(cmd: &JointCommand) {
    let mut world = common::world();
    let mut report = SimReport::default();
    if let Some((mode, servo)) = apply_wire_command(cmd, &mut report) {
        // The servo layer may still refuse it (counted by the world).
        let _ = world.set_commands(mode, &servo);
    } else {
        assert!(
            report.commands_rejected >= 1,
            "a refused command is counted"
        );
    }
    for _ in 0..20 {
        world.step();
    }
    let r = world.readings();
    let finite = r.joints.q.iter().chain(&r.joints.dq).chain(&r.joints.tau);
    assert!(finite.copied().all(f64::is_finite), "{cmd:?} -> {r:?}");
    assert!(r.imu.orientation.iter().all(|v| v.is_finite()));
}

fn text_edits() -> impl Strategy<Value = Vec<(f64, u8, u8)>> {
    proptest::collection::vec((0.0f64..1.0, any::<u8>(), any::<u8>()), 1..10)
}

/// Flips, overwrites, deletes or truncates bytes of `valid` (then reads it as lossy UTF-8).
fn mutate_text(valid: &str, edits: &[(f64, u8, u8)]) -> String {
    let mut bytes = valid.as_bytes().to_vec();
    for (at, value, how) in edits {
        if bytes.is_empty() {
            break;
        }
        let i = ((*at * bytes.len() as f64) as usize).min(bytes.len() - 1);
        match how % 5 {
            0 => bytes[i] ^= 1 << (value % 8),
            1 => bytes[i] = *value,
            2 => bytes.truncate(i),
            3 => {
                bytes.remove(i);
            }
            // A digit: numbers changed, the structure kept.
            _ => bytes[i] = b'0' + value % 10,
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(64)))]

    #[test]
    fn any_command_bytes_are_refused_or_leave_the_physics_finite(
        bytes in proptest::collection::vec(any::<u8>(), COMMAND_BYTES),
    ) {
        apply_and_step(&bytemuck::pod_read_unaligned(&bytes));
    }

    #[test]
    fn a_mutated_valid_command_is_refused_or_leaves_the_physics_finite(
        flips in proptest::collection::vec((0usize..COMMAND_BYTES, any::<u8>()), 1..8),
    ) {
        let good = valid_command();
        let mut bytes = bytemuck::bytes_of(&good).to_vec();
        for (i, v) in &flips {
            bytes[*i] ^= v;
        }
        apply_and_step(&bytemuck::pod_read_unaligned(&bytes));
    }

    #[test]
    fn a_mutated_urdf_loads_or_is_refused(edits in text_edits()) {
        let valid = std::fs::read_to_string(common::URDF).unwrap();
        let text = mutate_text(&valid, &edits);
        let _ = RobotModel::from_urdf_str(&text, common::URDF);
    }

    #[test]
    fn a_mutated_configuration_loads_valid_or_is_refused(
        which in prop_oneof![Just("sim.toml"), Just("sim_rough.toml")],
        edits in text_edits(),
    ) {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets").join(which);
        let valid = std::fs::read_to_string(&path).unwrap();
        let text = mutate_text(&valid, &edits);
        if let Ok(config) = SimConfig::from_toml_str(&text, &path) {
            prop_assert!(config.validate().is_ok());
        }
    }
}

#[test]
fn the_valid_command_is_applied() {
    let mut report = SimReport::default();
    assert!(apply_wire_command(&valid_command(), &mut report).is_some());
    assert_eq!(report.commands_rejected, 0);
}
