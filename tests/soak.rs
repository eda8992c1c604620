//! `tinker soak` as users run it: real processes sampled from /proc while they play. Lockstep,
//! so that no state may be lost whatever else the machine is doing.

use std::process::Command;

use serde_json::Value;

fn soak(args: &[&str]) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .arg("soak")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the tinker binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        out.status.success(),
        "tinker soak {args:?} failed: {stderr}\n{text}"
    );
    serde_json::from_str(&text).unwrap()
}

fn roles(sample: &Value) -> Vec<String> {
    sample["processes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["role"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn a_lockstep_soak_samples_both_processes_and_holds() {
    let v = soak(&[
        "--lockstep",
        "--minutes",
        "0.2",
        "--sample-every-s",
        "2",
        "--json",
    ]);
    let samples = v["samples"].as_array().unwrap();
    assert!(samples.len() >= 3, "{v}");
    let r = roles(&samples[samples.len() / 2]);
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(r[1], "sim");
    assert!(r[0].starts_with("controller soak"), "{r:?}");
    assert!(v["rss_kb"]["sim"]["end"].as_u64().unwrap() > 1000, "{v}");
    assert!(v["fds"]["controllers"][0]["end"].as_u64().unwrap() >= 3);
    assert!(v["shm_files"]["max"].as_u64().unwrap() >= 1, "{v}");
    assert!(v["ticks"].as_u64().unwrap() > 100, "{v}");
    assert_eq!(v["lost"], 0);
    assert!(
        v["missed_ticks"].is_null(),
        "lockstep counts no missed ticks"
    );
    assert_eq!(v["problems"].as_array().unwrap().len(), 0, "{v}");
    assert_eq!(v["leftover_services"].as_array().unwrap().len(), 0);
}

#[test]
fn a_match_soak_samples_the_simulator_and_both_controllers() {
    let v = soak(&[
        "--match",
        "--lockstep",
        "--minutes",
        "0.2",
        "--sample-every-s",
        "2",
        "--json",
    ]);
    let samples = v["samples"].as_array().unwrap();
    assert!(samples.len() >= 3, "{v}");
    assert_eq!(roles(&samples[samples.len() / 2]).len(), 3, "{v}");
    assert_eq!(v["rss_kb"]["controllers"].as_array().unwrap().len(), 2);
    assert!(v["sim_seconds"].as_f64().unwrap() > 1.0, "{v}");
    assert_eq!(v["lost"], 0);
    assert_eq!(v["problems"].as_array().unwrap().len(), 0, "{v}");
}

#[test]
fn a_soak_of_no_length_is_refused_by_name() {
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["soak", "--minutes", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--minutes"));
}
