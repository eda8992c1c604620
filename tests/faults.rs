//! Every fault scenario on the real processes (`tinker faults <name> --seed 1 --json`): each must
//! pass — detected, safe, recovered where expected — with nothing non-finite or out of limits
//! reaching a motor. Scenarios run one at a time: several are about timing, and two at once on a
//! 2-core machine would measure each other.

use std::process::Command;
use std::sync::Mutex;

use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn scenario(name: &str, seed: u64) -> Value {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["faults", name, "--seed", &seed.to_string(), "--json"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the tinker binary runs");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "{name}: no JSON ({e}); stderr: {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    let s = &v["scenarios"][0];
    assert_eq!(s["name"], name);
    for key in [
        "passed",
        "detected_after_ticks",
        "safe_action",
        "recovered",
        "recovery_ticks",
        "nonfinite_commands",
        "limit_violations",
        "states_published",
        "states_received",
        "states_rejected",
        "states_dropped_injected",
    ] {
        assert!(s.get(key).is_some(), "{name}: {key} missing in {s}");
    }
    assert_eq!(s["nonfinite_commands"], 0, "{s}");
    assert_eq!(s["limit_violations"], 0, "{s}");
    assert_eq!(s["passed"], true, "{name} failed: {s}");
    assert_eq!(out.status.code(), Some(0));
    s.clone()
}

#[test]
fn kill_controller() {
    let s = scenario("kill-controller", 1);
    assert!(s["detected_after_ticks"].as_u64().unwrap() <= 3);
    assert!(s["recovery_ticks"].as_u64().unwrap() <= 10);
}

#[test]
fn kill_sim() {
    let s = scenario("kill-sim", 1);
    assert!(s["detected_after_ticks"].as_u64().unwrap() <= 3);
}

#[test]
fn stale_shm() {
    scenario("stale-shm", 1);
}

#[test]
fn drop_states() {
    let s = scenario("drop-states", 1);
    assert!(s["states_dropped_injected"].as_u64().unwrap() > 0);
}

#[test]
fn delay_states() {
    scenario("delay-states", 1);
}

#[test]
fn corrupt_states_are_rejected_and_the_seed_repeats() {
    let a = scenario("corrupt-states", 1);
    assert!(a["states_rejected"].as_u64().unwrap() > 0);
    let b = scenario("corrupt-states", 1);
    assert_eq!(
        a["notes"], b["notes"],
        "same seed, same faults, same rejections"
    );
    assert_eq!(a["states_rejected"], b["states_rejected"]);
}

#[test]
fn sensor_faults() {
    scenario("sensor-faults", 1);
}

// Half effort from the knock-down: the shipped FRN (the wall-pose fine-tune, 2026-12-18) is
// back up in 121 ticks and stands. Its predecessor rose and fell back (16+ posture switches).
// From other starts half effort is still partial (BENCHMARKS.md "Fall recovery").
#[test]
fn weak_motors() {
    let s = scenario("weak-motors", 1);
    assert_eq!(s["recovered"], true, "{s}");
}

#[test]
fn pushes() {
    let s = scenario("pushes", 1);
    assert_eq!(s["recovered"], true, "back up after every fall: {s}");
}

#[test]
fn rogue_publisher() {
    scenario("rogue-publisher", 1);
}

#[test]
fn controller_stall() {
    scenario("controller-stall", 1);
}

#[test]
fn unknown_scenario_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["faults", "no-such-fault"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown scenario"));
}
