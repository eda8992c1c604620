//! What crosses the controller's boundary, arbitrary and mutated: the bytes of `RobotState` as
//! shared memory hands them over, and ONNX files. No input may panic, hang, or put a non-finite
//! or out-of-limit target at a motor. A short pass runs in CI; `TINKER_FUZZ_CASES=N` runs N.

mod common;

use std::path::Path;

use common::{feed_safely, fuzz_cases, shipped_controller, standing};
use proptest::prelude::*;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN, shipped_asset};
use tinker_controller::onnx::load_policy_bytes;
use tinker_controller::{Controller, TickConfig, ZeroPolicy};
use tinker_shared::RobotState;
use tinker_shared::messages::state_flags;

const STATE_BYTES: usize = std::mem::size_of::<RobotState>();

/// The state a subscriber would read out of a sample holding `bytes`.
fn state_from(bytes: &[u8]) -> RobotState {
    bytemuck::pod_read_unaligned(&bytes[..STATE_BYTES])
}

/// A plausible state on the field: standing, ball seen, goals known.
fn on_the_field(seq: u64) -> RobotState {
    let mut s = standing(seq);
    s.flags |= state_flags::BALL_VALID;
    s.ball_position = [1.2, -0.4];
    s.target_goal = [3.0, 0.0];
    s.own_goal = [-3.0, 0.0];
    s
}

/// Flips, overwrites or truncates bytes of `valid` at the given (position, value) pairs.
fn mutate(valid: &[u8], edits: &[(f64, u8, u8)]) -> Vec<u8> {
    let mut bytes = valid.to_vec();
    for (at, value, how) in edits {
        if bytes.is_empty() {
            break;
        }
        let i = ((*at * bytes.len() as f64) as usize).min(bytes.len() - 1);
        match how % 4 {
            0 => bytes[i] ^= 1 << (value % 8),
            1 => bytes[i] = *value,
            2 => bytes.truncate(i),
            _ => {
                bytes.remove(i);
            }
        }
    }
    bytes
}

fn edits() -> impl Strategy<Value = Vec<(f64, u8, u8)>> {
    proptest::collection::vec((0.0f64..1.0, any::<u8>(), any::<u8>()), 1..8)
}

fn shipped_bytes(relative: &str) -> Vec<u8> {
    std::fs::read(shipped_asset(relative)).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(fuzz_cases(64)))]

    #[test]
    fn any_state_bytes_give_safe_commands_from_the_shipped_policies(
        raw in proptest::collection::vec(
            proptest::collection::vec(any::<u8>(), STATE_BYTES), 1..20),
    ) {
        let mut c = shipped_controller();
        feed_safely(&mut c, &[on_the_field(1)]);
        let states: Vec<RobotState> = raw.iter().map(|b| state_from(b)).collect();
        feed_safely(&mut c, &states);
    }

    #[test]
    fn mutated_valid_state_bytes_give_safe_commands(
        per_state in proptest::collection::vec(
            proptest::collection::vec((0usize..STATE_BYTES, any::<u8>()), 1..6), 1..40),
    ) {
        let mut c = shipped_controller();
        let states: Vec<RobotState> = per_state
            .iter()
            .enumerate()
            .map(|(k, flips)| {
                let good = on_the_field(k as u64 + 1);
                let mut bytes = bytemuck::bytes_of(&good).to_vec();
                for (i, v) in flips {
                    bytes[*i] ^= v;
                }
                state_from(&bytes)
            })
            .collect();
        feed_safely(&mut c, &states);
    }

    #[test]
    fn arbitrary_onnx_bytes_load_or_are_refused(
        bytes in proptest::collection::vec(any::<u8>(), 0..4096),
    ) {
        let _ = load_policy_bytes(Path::new("fuzz.onnx"), &bytes);
    }

    #[test]
    fn a_mutated_shipped_network_is_refused_or_ticks_safely(
        which in prop_oneof![Just(DEFAULT_BSKN), Just(DEFAULT_FRN)],
        edits in edits(),
    ) {
        let bytes = mutate(&shipped_bytes(which), &edits);
        if let Ok((policy, _)) = load_policy_bytes(Path::new("mutated.onnx"), &bytes) {
            let mut c = Controller::new(TickConfig::walking(), policy, Box::new(ZeroPolicy));
            let states: Vec<RobotState> = (1..=30).map(on_the_field).collect();
            feed_safely(&mut c, &states);
        }
    }
}
