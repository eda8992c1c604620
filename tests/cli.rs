//! The `tinker` command line as a user runs it: JSON shapes, and clear errors with exit codes.

use std::process::{Command, Output};

fn tinker(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the tinker binary runs")
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(
        text.lines().count(),
        1,
        "one JSON object on one line: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

#[test]
fn model_json_has_the_documented_shape() {
    let v = json(&tinker(&["model", "--json"]));
    assert_eq!(v["links"], 11);
    assert!(v["robot"].is_string());
    let mass = v["total_mass_kg"].as_f64().unwrap();
    assert!((mass - 9.877).abs() < 0.01, "{mass}");
    let joints = v["joints"].as_array().unwrap();
    assert_eq!(joints.len(), 10);
    for j in joints {
        for key in ["name", "lower", "upper", "effort", "velocity"] {
            assert!(!j[key].is_null(), "joint lacks {key}: {j}");
        }
    }
    assert_eq!(joints[3]["name"], "J_L3");
    assert_eq!(joints[3]["lower"], -2.35);
}

#[test]
fn stand_json_reports_a_stable_stand() {
    let v = json(&tinker(&["stand", "--seconds", "3", "--json"]));
    assert_eq!(v["seconds"], 3.0);
    assert_eq!(v["fell"], false);
    assert!(v["max_tilt_deg"].as_f64().unwrap() < 5.0, "{v}");
    assert!(v["drift_m"].as_f64().unwrap() < 0.05, "{v}");
    for key in [
        "min_base_height_m",
        "max_base_height_m",
        "physics_steps_per_s",
        "real_time_factor",
    ] {
        assert!(v[key].as_f64().unwrap() > 0.0, "{key}: {v}");
    }
}

fn assert_clean_failure(out: &Output, must_mention: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for m in must_mention {
        assert!(
            stderr.contains(m),
            "stderr does not mention {m:?}: {stderr}"
        );
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn missing_urdf_is_a_clear_error() {
    let out = tinker(&["model", "--urdf", "/nonexistent/robot.urdf", "--json"]);
    assert_clean_failure(&out, &["/nonexistent/robot.urdf", "No such file"]);
}

#[test]
fn malformed_urdf_is_a_clear_error() {
    let path = std::env::temp_dir().join(format!("tinker-cli-bad-{}.urdf", std::process::id()));
    std::fs::write(&path, "<robot name=\"x\"><link name=\"a\"></robot>").unwrap();
    let out = tinker(&["stand", "--urdf", path.to_str().unwrap(), "--seconds", "1"]);
    assert_clean_failure(&out, &[path.to_str().unwrap(), "not valid URDF"]);
}

#[test]
fn bad_config_and_bad_arguments_are_clear_errors() {
    let path = std::env::temp_dir().join(format!("tinker-cli-cfg-{}.toml", std::process::id()));
    std::fs::write(&path, "[physics]\ndt = -0.01\n").unwrap();
    let out = tinker(&["stand", "--config", path.to_str().unwrap()]);
    assert_clean_failure(&out, &["physics.dt", "-0.01"]);
    let out = tinker(&["stand", "--seconds", "nan"]);
    assert_clean_failure(&out, &["--seconds"]);
    let out = tinker(&["stand", "--no-such-flag"]);
    assert_eq!(out.status.code(), Some(2), "clap's usage error");
}

#[test]
fn a_rise_rule_looser_than_the_fall_rule_is_refused() {
    // Up again at 30° would let the robot count as standing while the fall rule says fallen.
    let out = tinker(&["controller", "--robot", "cli-rise", "--rise-tilt-deg", "30"]);
    assert_clean_failure(&out, &["--rise-tilt-deg", "30"]);
    let out = tinker(&[
        "controller",
        "--robot",
        "cli-rise",
        "--rise-height-m",
        "0.1",
    ]);
    assert_clean_failure(&out, &["--rise-height-m", "0.1"]);
    // The match refuses it before starting any process, naming the one option at fault; the
    // trainers and evaluations, which take the tilt only, name theirs.
    let out = tinker(&["match", "--lockstep", "--rise-height-m", "0.1"]);
    assert_clean_failure(&out, &["--rise-height-m", "0.1"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("--rise-tilt-deg"), "{stderr}");
    let out = tinker(&["eval", "corners", "--rise-tilt-deg", "30"]);
    assert_clean_failure(&out, &["--rise-tilt-deg", "30"]);
}

#[test]
fn a_get_up_filter_outside_a_low_pass_is_refused() {
    // α = 1 would hold the action forever; a negative or non-numeric one is no low-pass.
    for (command, value) in [
        (&["controller", "--robot", "cli-filter"][..], "1"),
        (&["eval", "recovery"][..], "-0.1"),
        (&["eval", "matches"][..], "nan"),
        (&["train", "frn"][..], "fast"),
    ] {
        let given = format!("--getup-filter={value}");
        let mut argv = command.to_vec();
        argv.push(&given);
        let out = tinker(&argv);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "clap's usage error: {stderr}");
        assert!(
            stderr.contains("--getup-filter") && stderr.contains(value),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn an_unknown_get_up_reach_is_refused_with_the_known_ones() {
    for command in [
        &["controller", "--robot", "cli-reach"][..],
        &["match"][..],
        &["eval", "recovery"][..],
        &["eval", "corners"][..],
        &["eval", "matches"][..],
        &["train", "frn"][..],
        &["train", "bskn"][..],
    ] {
        let mut argv = command.to_vec();
        argv.extend(["--getup-reach", "long"]);
        let out = tinker(&argv);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "clap's usage error: {stderr}");
        for word in ["--getup-reach", "long", "paper", "full"] {
            assert!(stderr.contains(word), "{command:?}: {stderr}");
        }
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[test]
fn a_pose_spacing_that_cannot_work_is_refused() {
    for (option, value) in [("--poses-every-s", "0"), ("--poses-after-s", "-1")] {
        let given = format!("{option}={value}");
        let out = tinker(&["falls", "none.tlog", "--poses", "p.json", &given]);
        assert_clean_failure(&out, &[option, value]);
    }
}

#[test]
fn recorded_frn_starts_that_cannot_work_are_refused() {
    let dir = std::env::temp_dir().join(format!("tinker-cli-recorded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_path = dir.join("frn.onnx");
    let out_arg = out_path.to_str().unwrap();
    let base = [
        "train", "frn", "--steps", "100", "--envs", "4", "--out", out_arg,
    ];
    // Not a poses file.
    let mut argv = base.to_vec();
    argv.extend([
        "--recorded-starts",
        "assets/tinker.urdf",
        "--recorded-envs",
        "2",
    ]);
    assert_clean_failure(&tinker(&argv), &["assets/tinker.urdf"]);
    // More recorded environments than environments, or none.
    for n in ["0", "5"] {
        let mut argv = base.to_vec();
        argv.extend([
            "--recorded-starts",
            "assets/tinker.urdf",
            "--recorded-envs",
            n,
        ]);
        assert_clean_failure(&tinker(&argv), &["--recorded-envs"]);
    }
    assert!(!out_path.exists(), "nothing trained");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_getup_retry_wait_past_the_recovery_limit_is_refused() {
    // Retrying after 12 s could not save a fall the match counts unrecovered at 10 s.
    for cmd in [
        &["controller", "--robot", "cli-retry"][..],
        &["match", "--lockstep"][..],
        &["eval", "corners"][..],
        &["eval", "recovery"][..],
    ] {
        let mut argv = cmd.to_vec();
        argv.extend(["--getup-retry-s", "12"]);
        let out = tinker(&argv);
        assert_clean_failure(&out, &["--getup-retry-s", "12"]);
    }
}

#[test]
fn a_warm_start_that_cannot_work_is_refused() {
    // Starting from the file it would overwrite (a copy: were the check broken, the shipped
    // file must not be what is lost).
    let dir = std::env::temp_dir().join(format!("tinker-cli-warm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let copy = dir.join("bskn.onnx");
    std::fs::copy("assets/policies/bskn.onnx", &copy).unwrap();
    let copy = copy.to_str().unwrap();
    let out = tinker(&[
        "train",
        "bskn",
        "--init-policy",
        copy,
        "--out",
        copy,
        "--steps",
        "100",
    ]);
    assert_clean_failure(&out, &["--out", "would overwrite"]);
    // A new run and a resumed one at once.
    let out = tinker(&[
        "train",
        "frn",
        "--init-policy",
        "assets/policies/frn.onnx",
        "--resume",
        "--steps",
        "100",
    ]);
    assert_clean_failure(&out, &["--init-policy", "--resume"]);
    // Not an ONNX file.
    let out = tinker(&[
        "train",
        "frn",
        "--init-policy",
        "assets/tinker.urdf",
        "--steps",
        "100",
        "--out",
        dir.join("frn.onnx").to_str().unwrap(),
    ]);
    assert_clean_failure(&out, &["--init-policy", "assets/tinker.urdf"]);
    // A walking network's warm start from a ball-seeking one: the inputs differ.
    let out = tinker(&[
        "train",
        "walk",
        "--init-policy",
        "assets/policies/bskn.onnx",
        "--steps",
        "100",
        "--out",
        dir.join("walk.onnx").to_str().unwrap(),
    ]);
    assert_clean_failure(&out, &["--init-policy", "58 inputs", "44"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_reward_price_weight_or_learning_rate_out_of_range_is_refused() {
    for (task, option, value) in [
        ("bskn", "--own-goal-penalty", "-5"),
        ("bskn", "--fall-penalty", "NaN"),
        ("bskn", "--height-weight", "11"),
        ("bskn", "--lr", "0"),
        ("bskn", "--critic-lr", "0.5"),
        ("frn", "--success-hold-ticks", "0"),
        ("frn", "--success-hold-ticks", "5000"),
        ("frn", "--friction-range", "0,1"),
        ("frn", "--friction-range", "2,1"),
        ("frn", "--friction-range", "0.5,inf"),
        ("walk", "--kick-weight", "11"),
        ("walk", "--fall-penalty", "NaN"),
        ("walk", "--law-share", "2"),
        ("walk", "--getup-share", "-0.5"),
    ] {
        let given = format!("{option}={value}");
        let out = tinker(&["train", task, &given, "--steps", "100"]);
        assert_clean_failure(&out, &[option, value]);
    }
    // Not two numbers: the parser's usage error (exit code 2), naming the flag and the value.
    for value in ["a,b", "0.5"] {
        let given = format!("--friction-range={value}");
        let out = tinker(&["train", "frn", &given, "--steps", "100"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
        assert!(
            stderr.contains("--friction-range") && stderr.contains(value),
            "{stderr}"
        );
        assert!(
            !stderr.contains("panicked") && out.stdout.is_empty(),
            "{stderr}"
        );
    }
}

#[test]
fn a_truncated_policy_is_named_before_any_process_starts() {
    let bytes = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/policies/frn.onnx"
    ))
    .unwrap();
    let path = std::env::temp_dir().join(format!("tinker-cli-cut-{}.onnx", std::process::id()));
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let file = path.to_str().unwrap();
    let out = tinker(&["eval", "recovery", "--trials", "1", "--frn", file]);
    assert_clean_failure(&out, &[file, "not a valid ONNX model"]);
    let out = tinker(&["match", "--lockstep", "--seconds", "1", "--frn", file]);
    assert_clean_failure(&out, &[file, "not a valid ONNX model"]);
}
