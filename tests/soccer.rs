//! The soccer commands end to end: the match through the real processes (documented JSON,
//! determinism in lockstep, clean shutdown), the corner evaluation, and the BSKN trainer's smoke
//! run. The figures (goals, shot rate) are for BENCHMARKS.md; here: shapes, invariants, and that
//! the shipped policies load and play.

mod common;

use common::{run_tinker, run_tinker_in, scratch, tinker};

#[test]
fn a_lockstep_match_prints_the_documented_json_and_repeats_exactly() {
    let args = [
        "match",
        "--seconds",
        "20",
        "--lockstep",
        "--seed",
        "1",
        "--json",
        "--robot",
        "soccer-test",
    ];
    let v = tinker(&args);
    assert_eq!(v["sim_seconds"].as_f64(), Some(20.0), "{v}");
    let score = v["score"].as_array().expect("score");
    assert_eq!(score.len(), 2);
    let goals = v["goals"].as_array().expect("goals");
    let total: u64 = score.iter().map(|s| s.as_u64().unwrap()).sum();
    assert_eq!(goals.len() as u64, total, "one entry per goal: {v}");
    for g in goals {
        assert!(g["t"].is_f64() && g["by"].as_u64().unwrap() <= 1, "{g}");
    }
    for key in ["falls", "recoveries", "unrecovered_falls", "falls_pending"] {
        assert!(v[key].is_u64(), "{key}: {v}");
    }
    // Every fall is recovered, judged, or still within its 10 s at the end.
    assert_eq!(
        v["falls"].as_u64().unwrap(),
        v["recoveries"].as_u64().unwrap()
            + v["unrecovered_falls"].as_u64().unwrap()
            + v["falls_pending"].as_u64().unwrap(),
        "{v}"
    );
    assert!(v["real_time_factor"].as_f64().unwrap() > 0.0);
    assert_eq!(
        v["unanswered_states"], 0,
        "lockstep answers every state: {v}"
    );
    assert_eq!(v["sim_exit"], "ok");
    assert_eq!(v["controller_exits"], serde_json::json!(["ok", "ok"]));
    assert_eq!(v["leftover_services"], serde_json::json!([]));
    assert_both_run_the_shipped_networks(&v);
    // Nothing unsafe reached a motor.
    for r in v["robots"].as_array().unwrap() {
        assert_eq!(r["link"]["nonfinite_commands"], 0, "{r}");
        assert_eq!(r["link"]["limit_violations"], 0, "{r}");
        assert_eq!(r["link"]["commands_applied"], 2000, "{r}");
    }
    // Lockstep is deterministic across processes: the same match again.
    let again = tinker(&args);
    for key in ["score", "goals", "falls", "recoveries", "unrecovered_falls"] {
        assert_eq!(
            v[key], again[key],
            "{key} differs between two lockstep runs"
        );
    }
    assert_eq!(v["robots"][0]["falls"], again["robots"][0]["falls"]);
}

/// Both controllers of a match ran the shipped networks, on the allocation-free path.
fn assert_both_run_the_shipped_networks(report: &serde_json::Value) {
    for p in report["policies"].as_array().unwrap() {
        let p = p.to_string();
        assert!(
            p.contains("bskn.onnx (FastMlp)") && p.contains("frn.onnx (FastMlp)"),
            "{p}"
        );
    }
}

/// Run from outside the repository, the match still gives both controllers the shipped FRN (it
/// used to leave the FRN to the controllers' working-directory default, which found nothing
/// there: a match with no fall recovery).
#[test]
fn a_match_run_from_elsewhere_still_has_both_networks() {
    let dir = scratch("match-elsewhere");
    let out = run_tinker_in(
        &dir,
        &[
            "match",
            "--seconds",
            "1",
            "--lockstep",
            "--quiet",
            "--json",
            "--robot",
            "soccer-elsewhere",
        ],
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_both_run_the_shipped_networks(&v);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_real_time_match_under_load_reports_each_controllers_lateness() {
    let v = tinker(&[
        "match",
        "--seconds",
        "3",
        "--load",
        "--quiet",
        "--json",
        "--robot",
        "soccer-load",
    ]);
    let robots = v["robots"].as_array().expect("robots");
    assert_eq!(robots.len(), 2);
    for r in robots {
        let c = &r["controller"];
        let late = &c["wake_lateness_us"];
        assert!(late["count"].as_u64().unwrap() >= 250, "{v}");
        let (p99, p999) = (
            late["p99"].as_f64().unwrap(),
            late["p999"].as_f64().unwrap(),
        );
        assert!(
            p99 <= p999 && p999 <= late["max"].as_f64().unwrap(),
            "{late}"
        );
        assert!(c["missed_ticks"].as_u64().is_some());
    }
    assert_eq!(v["leftover_services"].as_array().unwrap().len(), 0);
}

#[test]
fn eval_corners_prints_the_documented_json_and_draws_the_paths() {
    let dir = scratch("corners-plot");
    let png = dir.join("corners.png");
    let v = tinker(&[
        "eval",
        "corners",
        "--trials-per-corner",
        "1",
        "--seed",
        "1",
        "--plot",
        png.to_str().unwrap(),
        "--json",
    ]);
    let bytes = std::fs::read(&png).expect("the paths PNG is written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "a real PNG");
    let size = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    assert_eq!((size(16), size(20)), (1400, 900), "the house figure size");
    let corners = v["corners"].as_array().expect("corners");
    assert_eq!(corners.len(), 4);
    for c in corners {
        assert!(c["corner"].is_string());
        assert_eq!(c["trials"], 1);
        let (shots, goals) = (c["shots"].as_u64().unwrap(), c["goals"].as_u64().unwrap());
        assert!(shots <= 1 && goals <= 1, "{c}");
        assert!(c.get("mean_shot_time_s").is_some());
        // Every trial is a shot or a miss of one kind.
        let m = &c["misses"];
        let misses: u64 = ["own_goal", "late_goal", "no_shot"]
            .iter()
            .map(|k| m[k].as_u64().unwrap_or_else(|| panic!("misses.{k}: {c}")))
            .sum();
        assert_eq!(shots + misses, 1, "{c}");
    }
    let rate = v["shot_rate"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&rate));
    assert!((0.0..=1.0).contains(&v["goal_rate"].as_f64().unwrap()));
    let own: u64 = corners
        .iter()
        .map(|c| c["own_goals"].as_u64().unwrap())
        .sum();
    assert_eq!(v["own_goal_rate"].as_f64(), Some(own as f64 / 4.0), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_matches_adds_up_its_matches_in_the_documented_json() {
    let v = tinker(&[
        "eval",
        "matches",
        "--matches",
        "3",
        "--seconds",
        "15",
        "--seed",
        "7",
        "--json",
    ]);
    for key in [
        "matches",
        "minutes",
        "goals",
        "goals_per_min",
        "falls",
        "falls_per_robot_min",
        "unrecovered_falls",
        "matches_with_unrecovered",
        "own_goals",
        "mean_recovery_s",
        "per_match",
    ] {
        assert!(v.get(key).is_some(), "{key}: {v}");
    }
    let per = v["per_match"].as_array().unwrap();
    assert_eq!(v["matches"], 3);
    let seeds: Vec<u64> = per.iter().map(|m| m["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, [7, 8, 9], "consecutive seeds, in order");
    let sum = |k: &str| per.iter().map(|m| m[k].as_u64().unwrap()).sum::<u64>();
    assert_eq!(v["falls"].as_u64(), Some(sum("falls")));
    assert_eq!(v["goals"].as_u64(), Some(sum("goals")));
    assert_eq!(v["own_goals"].as_u64(), Some(sum("own_goals")));
    let minutes = v["minutes"].as_f64().unwrap();
    assert!((minutes - 0.75).abs() < 1e-9 || minutes < 0.75, "{minutes}");
    let per_robot_min = v["falls_per_robot_min"].as_f64().unwrap();
    assert!((per_robot_min - sum("falls") as f64 / 2.0 / minutes).abs() < 1e-9);
    // The same seed plays the same match alone: lockstep matches do not depend on their
    // neighbour.
    let alone = tinker(&[
        "match",
        "--seconds",
        "15",
        "--lockstep",
        "--seed",
        "8",
        "--json",
    ]);
    assert_eq!(alone["falls"], per[1]["falls"]);
    assert_eq!(alone["score"], per[1]["score"]);
}

#[test]
fn train_bskn_smoke_writes_a_loadable_policy_and_its_curve() {
    let dir = scratch("bskn-smoke");
    let out = dir.join("bskn.onnx");
    run_tinker(&[
        "train",
        "bskn",
        "--steps",
        "2000",
        "--envs",
        "4",
        "--own-goal-penalty",
        "40",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, runtime) =
        tinker_controller::onnx::load_policy(&out).expect("the exported policy loads");
    assert_eq!(runtime, tinker_controller::onnx::Runtime::FastMlp);
    let csv = std::fs::read_to_string(dir.join("bskn_curve.csv")).unwrap();
    assert!(csv.starts_with("iteration,env_steps"), "{csv}");
    assert!(csv.lines().count() >= 2, "{csv}");
    assert!(csv.lines().next().unwrap().contains("goal_rate"));
    let png = std::fs::read(dir.join("bskn_curve.png")).expect("the curve PNG is written");
    assert_eq!(&png[1..4], b"PNG");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn train_walk_smoke_writes_a_commanded_walk_that_plays_a_match() {
    let dir = scratch("walk-smoke");
    let out = dir.join("walk.onnx");
    run_tinker(&[
        "train",
        "walk",
        "--steps",
        "2000",
        "--envs",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (policy, runtime) =
        tinker_controller::onnx::load_policy(&out).expect("the exported policy loads");
    assert_eq!(runtime, tinker_controller::onnx::Runtime::FastMlp);
    assert_eq!(
        policy.layout(),
        tinker_controller::observation::ObservationLayout::Commanded
    );
    let csv = std::fs::read_to_string(dir.join("walk_curve.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("speed_error_m_s") && header.contains("fall_rate"),
        "{csv}"
    );
    assert!(csv.lines().count() >= 2, "{csv}");
    let png = std::fs::read(dir.join("walk_curve.png")).expect("the curve PNG is written");
    assert_eq!(&png[1..4], b"PNG");
    // It plays in the BSKN's slot of a real match, both robots, through the real processes.
    let report = run_tinker(&[
        "match",
        "--seconds",
        "3",
        "--lockstep",
        "--seed",
        "3",
        "--bskn",
        out.to_str().unwrap(),
        "--json",
        "--robot",
        "walk-smoke",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    assert_eq!(report["sim_exit"], "ok", "{report}");
    for robot in report["robots"].as_array().unwrap() {
        assert_eq!(robot["controller"]["ticks"], 300, "{robot}");
        assert_eq!(robot["link"]["nonfinite_commands"], 0, "{robot}");
        assert_eq!(robot["link"]["limit_violations"], 0, "{robot}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fine_tune_of_the_shipped_bskn_says_so_and_resumes_as_one() {
    let dir = scratch("bskn-fine-tune");
    let out = dir.join("ft.onnx");
    // On the plan: the shipped 58-input network is shown the plan's target in place of the
    // ball, and keeps reading 58 values when resumed.
    run_tinker(&[
        "train",
        "bskn",
        "--plan",
        "--init-policy",
        "assets/policies/bskn.onnx",
        "--init-log-std",
        "-1.386",
        "--lr",
        "9e-5",
        "--critic-lr",
        "3e-4",
        "--critic-warmup",
        "1",
        "--steps",
        "1600",
        "--envs",
        "2",
        "--wall-start-share",
        "0.5",
        "--attacked-corner-share",
        "1",
        "--height-weight",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let doc = tinker_controller::onnx::model_doc(&out).unwrap();
    assert!(
        doc.contains("fine-tune of assets/policies/bskn.onnx (Tinker BSKN, PPO, 44736000"),
        "{doc}"
    );
    // Resumed (without --init-policy): still a fine-tune, with the checkpoint's rate.
    run_tinker(&[
        "train",
        "bskn",
        "--plan",
        "--resume",
        "--steps",
        "3200",
        "--envs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let doc = tinker_controller::onnx::model_doc(&out).unwrap();
    assert!(
        doc.contains("env steps of a fine-tune of assets/policies/bskn.onnx"),
        "{doc}"
    );
    let (policy, _) = tinker_controller::onnx::load_policy(&out).unwrap();
    assert_eq!(
        policy.layout(),
        tinker_controller::observation::ObservationLayout::Base,
        "the resumed fine-tune reads what it started with"
    );
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("ft_ckpt/state.json")).unwrap())
            .unwrap();
    let run = &state["curriculum"];
    assert_eq!(run["lr"].as_f64(), Some(9e-5), "{state}");
    assert_eq!(run["critic_lr"].as_f64(), Some(3e-4), "{state}");
    assert_eq!(run["critic_warmup"].as_u64(), Some(1), "{state}");
    let _ = std::fs::remove_dir_all(&dir);
}
