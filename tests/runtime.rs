//! The two-process runtime as users run it: real `tinker sim` and `tinker controller` processes
//! joined by iceoryx2, supervised by `tinker run`. Each test uses its own robot id, so the tests
//! can run in parallel without sharing services.

use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn robot_id(test: &str) -> String {
    format!("t{}-{test}", std::process::id())
}

fn tinker(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the tinker binary runs")
}

fn run_json(args: &[&str]) -> Value {
    let out = tinker(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "tinker {args:?} failed: {stderr}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "one JSON line: {text}");
    serde_json::from_str(&text).unwrap()
}

fn n(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn lockstep_answers_every_state_exactly_once() {
    let id = robot_id("lockstep");
    let v = run_json(&[
        "run",
        "--lockstep",
        "--seconds",
        "20",
        "--json",
        "--quiet",
        "--robot",
        &id,
    ]);
    assert_eq!(n(&v, "ticks"), 2000, "{v}");
    assert_eq!(n(&v, "states_published"), 2000);
    assert_eq!(n(&v, "commands_applied"), 2000);
    assert_eq!(n(&v, "lost"), 0);
    assert_eq!(n(&v, "nonfinite_commands"), 0);
    assert_eq!(n(&v, "limit_violations"), 0);
    let sim = &v["sim"];
    assert_eq!(
        n(sim, "commands_stale"),
        0,
        "no state answered twice: {sim}"
    );
    assert_eq!(n(sim, "unanswered_states"), 0);
    assert_eq!(n(sim, "commands_rejected"), 0);
    assert_eq!(n(&v["controller"], "rejected_states"), 0);
    assert_eq!(v["fell"], false, "the zero-residual stand holds 20 s");
    assert_eq!(v["leftover_services"].as_array().unwrap().len(), 0, "{v}");
    for key in ["p50", "p99", "p999", "max"] {
        assert!(
            v["round_trip_us"][key].as_f64().unwrap() > 0.0,
            "{key}: {v}"
        );
    }
}

#[test]
fn lockstep_runs_are_identical() {
    // Same command, twice: the simulated outcome (not the wall-clock timings) is the same.
    let id = robot_id("determinism");
    let a = run_json(&[
        "run",
        "--lockstep",
        "--seconds",
        "3",
        "--json",
        "--quiet",
        "--robot",
        &id,
        "--push",
        "1.0:0,3,0",
    ]);
    let b = run_json(&[
        "run",
        "--lockstep",
        "--seconds",
        "3",
        "--json",
        "--quiet",
        "--robot",
        &id,
        "--push",
        "1.0:0,3,0",
    ]);
    for key in ["ticks", "commands_applied", "posture_switches"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    assert_eq!(a["fell"], b["fell"]);
}

#[test]
fn push_knocks_it_over_and_the_controller_switches_posture() {
    let id = robot_id("push");
    let v = run_json(&[
        "run",
        "--lockstep",
        "--seconds",
        "4",
        "--json",
        "--quiet",
        "--robot",
        &id,
        "--push",
        "1.0:0,10,0",
    ]);
    assert_eq!(v["fell"], true, "{v}");
    assert!(n(&v, "posture_switches") >= 1, "{v}");
    assert_eq!(n(&v, "lost"), 0);
    assert_eq!(n(&v, "limit_violations"), 0);
}

#[test]
fn realtime_run_keeps_pace() {
    let id = robot_id("realtime");
    let v = run_json(&[
        "run",
        "--realtime",
        "--seconds",
        "3",
        "--json",
        "--quiet",
        "--robot",
        &id,
    ]);
    let wall = v["wall_s"].as_f64().unwrap();
    assert!(
        wall >= 2.9,
        "real time: 3 s of simulation took {wall} s of wall time"
    );
    assert_eq!(n(&v, "states_published"), 300);
    // Commands answer states: all but the last in-flight ones are applied.
    assert!(n(&v, "commands_applied") >= 290, "{v}");
    assert_eq!(n(&v, "nonfinite_commands"), 0);
    assert_eq!(v["leftover_services"].as_array().unwrap().len(), 0, "{v}");
}

#[test]
fn killed_controller_sends_the_sim_to_damping_and_is_reported() {
    let id = robot_id("kill");
    let v = run_json(&[
        "run",
        "--realtime",
        "--seconds",
        "3",
        "--json",
        "--quiet",
        "--robot",
        &id,
        "--kill-controller-after",
        "1.0",
    ]);
    assert_eq!(v["controller_exit"], "killed by signal 9", "{v}");
    assert_eq!(n(&v, "watchdog_trips"), 1, "{v}");
    assert_eq!(v["final_servo_mode"], "Damping", "{v}");
    // About 2 s of the 3 s ran without a controller: the servos were degraded from within
    // 3 control periods of the last command on.
    let degraded = n(&v["sim"], "degraded_steps");
    assert!(
        (170..=205).contains(&degraded),
        "degraded steps {degraded}: {v}"
    );
    assert_eq!(
        v["leftover_services"].as_array().unwrap().len(),
        0,
        "dead node cleaned: {v}"
    );
}

#[test]
fn a_second_controller_is_refused() {
    let id = robot_id("second");
    let mut first = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["controller", "--robot", &id, "--seconds", "30"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first one's command service exists, and only then start the second: a
    // second started earlier (the first still loading its policies on a loaded machine) would
    // win the race, and the *first* would be the one refused.
    let command = tinker_shared::services::command_service(&id);
    let deadline = Instant::now() + Duration::from_secs(10);
    while !tinker_shared::transport::services_of(&id).contains(&command) {
        assert!(
            first.try_wait().unwrap().is_none(),
            "the first controller exited before its command service appeared"
        );
        assert!(
            Instant::now() < deadline,
            "the first controller's command service did not appear within 10 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = tinker(&["controller", "--robot", &id, "--seconds", "1"]);
    assert!(
        first.try_wait().unwrap().is_none(),
        "the first controller stopped while the second tried to start"
    );
    let _ = first.kill();
    let _ = first.wait();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("only one publisher"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The pids of `parent`'s children whose command line contains `word`.
fn children_running(parent: u32, word: &str) -> Vec<u32> {
    let list = std::fs::read_to_string(format!("/proc/{parent}/task/{parent}/children"))
        .unwrap_or_default();
    list.split_whitespace()
        .filter_map(|p| p.parse::<u32>().ok())
        .filter(|p| {
            std::fs::read(format!("/proc/{p}/cmdline"))
                .map(|c| String::from_utf8_lossy(&c).split('\0').any(|a| a == word))
                .unwrap_or(false)
        })
        .collect()
}

#[test]
fn a_controller_killed_by_hand_fails_the_run_naming_it_and_the_signal() {
    let id = robot_id("handkill");
    let mut monitor =
        tinker_shared::transport::MonitorPorts::open(&id, &format!("{id}-monitor")).unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["run", "--realtime", "--seconds", "4", "--quiet", "--json"])
        .args(["--robot", &id])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Kill it once it is in control: 50 of its commands seen (an event, not a sleep).
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut commands = 0;
    let pid = loop {
        monitor.drain_commands(|_| commands += 1).unwrap();
        let pids = children_running(run.id(), "controller");
        if commands >= 50 && !pids.is_empty() {
            break pids[0];
        }
        assert!(
            Instant::now() < deadline,
            "no controller in control within 20 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    drop(monitor);
    // SAFETY: kill(2) on a pid just read as our child's child.
    unsafe {
        libc::kill(pid as libc::pid_t, libc::SIGKILL);
    }
    let out = run.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "stderr: {stderr}");
    assert!(
        stderr.contains("the controller was killed by signal 9 (SIGKILL)"),
        "{stderr}"
    );
    // The report is still printed, and says so too.
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["controller_exit"], "killed by signal 9", "{v}");
    assert_eq!(v["failure"]["which"], "controller", "{v}");
    assert_eq!(v["final_servo_mode"], "Damping", "{v}");
}
