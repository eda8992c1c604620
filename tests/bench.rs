//! Smoke runs of the benchmark commands: the documented JSON shape, the plot and the table.
//! (The figures themselves are for BENCHMARKS.md, not for assertions: the machines are shared.)

mod common;

use common::{run_tinker, scratch, tinker};
use serde_json::Value;

fn assert_h(h: &Value, what: &str) {
    for key in ["p50", "p90", "p99", "p999", "max", "count"] {
        assert!(h[key].is_number(), "{what} lacks {key}: {h}");
    }
    assert!(h["count"].as_u64().unwrap() > 0, "{what} is empty: {h}");
    assert!(
        h["p50"].as_f64().unwrap() <= h["max"].as_f64().unwrap(),
        "{what}: {h}"
    );
}

#[test]
fn latency_bench_reports_every_hop_and_baseline() {
    let dir = scratch("bench-test");
    let png = dir.join("cdf.png");
    let md = dir.join("table.md");
    let v = tinker(&[
        "bench",
        "latency",
        "--seconds",
        "1",
        "--round-trips",
        "200",
        "--json",
        "--plot",
        png.to_str().unwrap(),
        "--markdown",
        md.to_str().unwrap(),
    ]);
    assert!(v["ticks"].as_u64().unwrap() >= 90, "{v}");
    assert!(v["missed_ticks"].is_u64());
    for hop in [
        "state_age_us",
        "compute_us",
        "command_us",
        "sensor_to_actuation_us",
        "wake_late_us",
    ] {
        assert_h(&v["hops"][hop], hop);
    }
    for b in [
        "iceoryx2_poll",
        "iceoryx2_event",
        "udp_poll",
        "udp_block",
        "uds_poll",
        "uds_block",
    ] {
        assert_h(&v["baselines"][b], b);
    }
    assert!(v["machine"]["cores"].as_u64().unwrap() >= 1);
    assert!(v["machine"]["kernel"].is_string());
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a real PNG");
    let table = std::fs::read_to_string(&md).unwrap();
    assert!(
        table.contains("| hop state_age_us |") && table.contains("| round trip udp_block |"),
        "{table}"
    );
    // The baselines leave no socket files behind.
    let leftovers: Vec<_> = std::fs::read_dir(std::env::temp_dir())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name.starts_with("tinker-bench-") && name.ends_with(".sock")
        })
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn physics_bench_prints_its_figures() {
    let v = tinker(&[
        "bench",
        "physics",
        "--seconds",
        "1",
        "--repeat",
        "1",
        "--json",
    ]);
    assert_eq!(v["steps_per_repeat"], 100);
    for key in [
        "step_us_p50",
        "step_us_p99",
        "steps_per_s_median",
        "real_time_factor_median",
    ] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}: {v}");
    }
}

#[test]
fn train_frn_smoke_writes_a_loadable_policy() {
    let dir = scratch("train-smoke");
    let out = dir.join("frn.onnx");
    let out_arg = out.to_str().unwrap();
    run_tinker(&[
        "train", "frn", "--steps", "2000", "--envs", "4", "--out", out_arg,
    ]);
    let (_, runtime) =
        tinker_controller::onnx::load_policy(&out).expect("the exported policy loads");
    assert_eq!(runtime, tinker_controller::onnx::Runtime::FastMlp);
    let csv = std::fs::read_to_string(dir.join("frn_curve.csv")).unwrap();
    assert!(csv.lines().count() >= 2, "{csv}");
    let png = std::fs::read(dir.join("frn_curve.png")).expect("the curve PNG is written");
    assert_eq!(&png[1..4], b"PNG");
    // A run stopped after an iteration it had not saved yet leaves a row the checkpoint does
    // not hold: write one, as such a run would have.
    let last = csv.lines().last().unwrap();
    let (iteration, rest) = last.split_once(',').unwrap();
    let unsaved = format!("{},{rest}\n", iteration.parse::<u64>().unwrap() + 1);
    std::fs::write(dir.join("frn_curve.csv"), format!("{csv}{unsaved}")).unwrap();
    // Resumable: the checkpoint carries the run on, and the curve grows — without the unsaved
    // row, whose iteration runs again (dropped, and said so).
    let resumed = run_tinker(&[
        "train", "frn", "--steps", "4000", "--envs", "4", "--out", out_arg, "--resume",
    ]);
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(stderr.contains("resumed"), "{stderr}");
    assert!(stderr.contains("dropped 1 rows"), "{stderr}");
    let grown = std::fs::read_to_string(dir.join("frn_curve.csv")).unwrap();
    assert!(grown.lines().count() > csv.lines().count(), "{grown}");
    let iterations: Vec<u64> = grown
        .lines()
        .skip(1)
        .map(|row| row.split(',').next().unwrap().parse().unwrap())
        .collect();
    let expected: Vec<u64> = (1..=iterations.len() as u64).collect();
    assert_eq!(iterations, expected, "one row per iteration: {grown}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_recovery_prints_the_documented_json_and_the_shipped_frn_gets_up() {
    let dir = scratch("eval-smoke");
    let png = dir.join("recovery.png");
    let v = tinker(&[
        "eval",
        "recovery",
        "--trials",
        "4",
        "--seed",
        "1",
        "--json",
        "--plot",
        png.to_str().unwrap(),
    ]);
    for key in [
        "trials",
        "recovered",
        "success_rate",
        "mean_s",
        "p50_s",
        "p90_s",
        "max_s",
        "times_s",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["trials"], 4);
    assert!(
        v["policies"].to_string().contains("frn.onnx"),
        "the shipped FRN is loaded: {v}"
    );
    assert!(
        v["policies"].to_string().contains("bskn.onnx"),
        "the robot stands on the shipped BSKN: {v}"
    );
    // Lockstep and seeded: the same four knock-downs every run (the first four of the
    // 100-trial evaluation in BENCHMARKS.md, where the shipped FRN recovered all of them with
    // the BSKN standing).
    // Falls long after the push are among the redrawn pushes, counted, never trials.
    assert!(
        v["falls_long_after_push"].as_u64().unwrap()
            <= v["pushes_not_knocking_down"].as_u64().unwrap(),
        "{v}"
    );
    // Three is the bar, so one marginal trial on another CPU does not decide it.
    assert!(v["recovered"].as_u64().unwrap() >= 3, "{v}");
    assert_eq!(
        v["times_s"].as_array().unwrap().len() as u64,
        v["recovered"].as_u64().unwrap()
    );
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn train_bench_reports_speed_and_shares_per_task() {
    let v = tinker(&[
        "bench",
        "train",
        "--task",
        "both",
        "--wall-seconds",
        "0.5",
        "--envs",
        "3",
        "--json",
    ]);
    for task in ["frn", "bskn"] {
        let t = &v[task];
        assert!(t["iterations"].as_u64().unwrap() >= 1, "{task}: {t}");
        assert!(t["env_steps_per_s"].as_f64().unwrap() > 0.0, "{task}: {t}");
        let (env, robot) = (
            t["env_steps"].as_u64().unwrap(),
            t["robot_steps"].as_u64().unwrap(),
        );
        // Every env step is a physics step of at least one robot; hold ticks add more.
        assert!(
            robot >= env,
            "{task}: {robot} robot-steps < {env} env steps"
        );
        let shares = t["shares"].as_object().unwrap();
        for phase in [
            "physics",
            "controller_tick",
            "action_sampling",
            "bookkeeping",
            "barrier_wait",
            "gae",
            "actor_update",
            "critic_update",
            "export_checkpoint",
            "idle",
        ] {
            assert!(shares[phase].as_f64().unwrap() >= 0.0, "{task}: {phase}");
        }
        let sum: f64 = shares.values().map(|s| s.as_f64().unwrap()).sum();
        assert!((sum - 1.0).abs() < 1e-9, "{task}: shares add up to {sum}");
        assert!(shares["physics"].as_f64().unwrap() > 0.0, "{task}");
    }
    assert!(v["machine"]["cores"].as_u64().unwrap() >= 1);
}
