//! Recording and replay through the real processes: a lockstep run recorded twice gives the
//! same content byte for byte, each replays with no difference, a match records both robots
//! (and `tinker falls` sorts its falls; a recovery evaluation's spells give poses at the
//! centre),
//! and a damaged file is refused with the byte it broke at.

mod common;

use std::path::Path;
use std::process::Command;

use common::{scratch, tinker};
use tinker_controller::tlog::{KIND_TICK, TlogReader};

/// The content bytes of every tick frame, in order.
fn contents(path: &Path) -> Vec<Vec<u8>> {
    let mut r = TlogReader::open(path).unwrap();
    let mut out = Vec::new();
    while let Some(f) = r.next_frame().unwrap() {
        if f.kind == KIND_TICK {
            out.push(f.tick_content().unwrap().to_vec());
        }
    }
    out
}

#[test]
fn a_lockstep_run_records_the_same_twice_and_replays_exactly() {
    let dir = scratch("record");
    let mut reports = Vec::new();
    for name in ["a.tlog", "b.tlog"] {
        let path = dir.join(name);
        let run = tinker(&[
            "run",
            "--seconds",
            "5",
            "--lockstep",
            "--quiet",
            "--json",
            "--robot",
            &format!("rec{}-{name}", std::process::id()).replace('.', "-"),
            "--record",
            path.to_str().unwrap(),
        ]);
        assert_eq!(run["controller"]["recorded_ticks"], 500, "{run}");
        assert_eq!(run["controller"]["dropped_records"], 0, "{run}");
        let replay = tinker(&["replay", path.to_str().unwrap(), "--json"]);
        assert_eq!(replay["ticks"], 500, "{replay}");
        assert_eq!(replay["commands_compared"], 500, "{replay}");
        assert_eq!(replay["mismatches"], 0, "{replay}");
        reports.push(replay);
    }
    let (a, b) = (contents(&dir.join("a.tlog")), contents(&dir.join("b.tlog")));
    assert_eq!(a.len(), 500);
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x == y, "tick {i} differs between the two recordings");
    }
    assert_eq!(reports[0]["content_crc32"], reports[1]["content_crc32"]);
}

#[test]
fn a_match_records_both_robots() {
    let dir = scratch("record-match");
    let path = dir.join("m.tlog");
    let m = tinker(&[
        "match",
        "--seconds",
        "3",
        "--lockstep",
        "--quiet",
        "--json",
        "--robot",
        &format!("recm{}", std::process::id()),
        "--record",
        path.to_str().unwrap(),
    ]);
    assert_eq!(m["sim_seconds"], 3.0, "{m}");
    let replay = tinker(&["replay", path.to_str().unwrap(), "--json"]);
    assert_eq!(replay["streams"], 2, "{replay}");
    assert_eq!(replay["ticks"], 600, "{replay}");
    assert_eq!(replay["mismatches"], 0, "{replay}");
    assert!(
        !dir.join("m.tlog.parts").exists(),
        "the parts are merged away"
    );
}

/// `tinker falls` finds in a recorded match every fall the match counted (and the re-falls it
/// merges into them), and sorts them consistently.
#[test]
fn the_falls_of_a_recorded_match_are_found_and_sorted() {
    let dir = scratch("record-falls");
    let path = dir.join("m.tlog");
    let m = tinker(&[
        "match",
        "--seconds",
        "120",
        "--lockstep",
        "--seed",
        "1",
        "--quiet",
        "--json",
        "--robot",
        &format!("recf{}", std::process::id()),
        "--record",
        path.to_str().unwrap(),
    ]);
    let r = tinker(&["falls", path.to_str().unwrap(), "--json"]);
    let summary = &r["summary"];
    let n = summary["falls"].as_u64().unwrap();
    let list = r["list"].as_array().unwrap();
    assert_eq!(list.len() as u64, n, "{r}");
    assert!(
        n >= m["falls"].as_u64().unwrap() && n > 0,
        "every fall the match counted is a posture change: {n} vs {m}"
    );
    let count = |s: &serde_json::Value, k: &str| s[k].as_u64().unwrap();
    // Per robot, the match's count and the sorting add up.
    let mut total = 0;
    for (i, entry) in r["robots"].as_array().unwrap().iter().enumerate() {
        let s = &entry[1];
        total += count(s, "falls");
        let fresh = count(s, "falls") - count(s, "after_getup");
        for k in ["near_opponent", "near_wall", "near_ball", "in_the_open"] {
            assert!(count(s, k) <= fresh, "{k}: {s}");
        }
        assert!(count(s, "falls") >= m["robots"][i]["falls"]["falls"].as_u64().unwrap());
    }
    assert_eq!(total, n);
    // The time up: some of both robots' play, never more than all of it, and the times near
    // each thing within it.
    let up = &summary["time_up"];
    let total_s = up["total_s"].as_f64().unwrap();
    let played = 2.0 * m["sim_seconds"].as_f64().unwrap();
    assert!(total_s > 0.5 * played && total_s <= played + 1e-6, "{up}");
    for k in [
        "near_opponent_s",
        "near_wall_s",
        "near_ball_s",
        "ball_at_wall_s",
    ] {
        let v = up[k].as_f64().unwrap();
        assert!((0.0..=total_s).contains(&v), "{k}: {up}");
    }
    let half_width = 2.0;
    for (i, f) in list.iter().enumerate() {
        assert!(f["standing_s"].as_f64().unwrap() >= 0.0, "{f}");
        // Each fall ends at the hand-over before the robot's next fall; only a robot's last
        // one may still be going on where the recording ends.
        let next = list[i + 1..].iter().find(|g| g["robot"] == f["robot"]);
        match (f["down_s"].as_f64(), next) {
            (Some(down), next) => {
                assert!(down > 0.0, "{f}");
                if let Some(g) = next {
                    let (t, tg) = (f["t"].as_f64().unwrap(), g["t"].as_f64().unwrap());
                    assert!(t + down <= tg + 1e-9, "{f} then {g}");
                }
            }
            (None, next) => assert!(next.is_none(), "{f} has no end but a later fall"),
        }
        let wall = f["wall_m"]
            .as_f64()
            .expect("a match has the goals on the wire");
        // Negative only inside a goal (0.6 m deep).
        assert!((-0.6..=half_width).contains(&wall), "{f}");
        assert!(f["opponent_m"].as_f64().unwrap() >= 0.0, "{f}");
        // The plan is on by default, and the ball on the wire: each fall has its phase.
        assert!(f["plan_phase"].is_string(), "{f}");
        assert!(f["ball_wall_m"].as_f64().is_some(), "{f}");
        // The spell's tally: a tick per 10 ms down, to the hand-over (or the end), and the
        // opponent's near / down ticks among them.
        let spell = &f["spell"];
        let ticks = spell["ticks"].as_u64().unwrap();
        let until = spell["until_t"].as_f64().unwrap();
        let t = f["t"].as_f64().unwrap();
        assert!(ticks >= 1 && until >= t, "{f}");
        assert!(
            ((until - t) * 100.0 + 1.0 - ticks as f64).abs() < 2.0,
            "{f}"
        );
        let near = count(spell, "opponent_near_standing") + count(spell, "opponent_near_down");
        assert!(
            near <= ticks && count(spell, "opponent_down") <= ticks,
            "{f}"
        );
        assert!(
            count(spell, "opponent_near_down") <= count(spell, "opponent_down"),
            "{f}"
        );
        assert!(spell["least_opponent_m"].as_f64().unwrap() >= 0.0, "{f}");
        // The lowest torso of the spell, within it; the most tilt at least the fall rule's
        // unless the robot sank below the height line.
        let lowest = spell["lowest_t"].as_f64().unwrap();
        assert!((t..=until).contains(&lowest), "{f}");
        let least = spell["least_height_m"].as_f64().unwrap();
        assert!((0.0..0.5).contains(&least), "{f}");
        assert!(
            spell["most_tilt_deg"].as_f64().unwrap() >= 25.0 - 1e-9
                || least < tinker_controller::posture::FALL_HEIGHT_M,
            "{f}"
        );
        // The legs in the half second before: a fall this deep into the match has one, its
        // changes within the knees' range, its share a share.
        let legs = &f["legs"];
        if t >= 0.5 {
            for key in [
                "knee_flexion_change_rad",
                "knee_target_change_rad",
                "knee_tracking_error_rad",
                "stance_knee_residual_rad",
                "stance_knee_residual_mean_rad",
            ] {
                let v = legs[key].as_f64().unwrap_or_else(|| panic!("{key} in {f}"));
                assert!(v.abs() < 3.0, "{key} in {f}");
            }
            let limited = legs["torque_limited_share"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&limited), "{f}");
        }
    }
    assert!(count(summary, "long_spells") <= n);
    // The poses through the spells down: each taken 1 s or more into a fall of the list,
    // while it lasted, and a file the FRN's starts load from.
    let poses = poses_of(&path, &dir, ("1", "0.5"));
    for p in &poses {
        let fall = list
            .iter()
            .find(|f| f["robot"] == p.robot.as_str() && f["t"].as_f64() == Some(p.fall_t))
            .unwrap_or_else(|| panic!("{p:?} is of no fall in the list"));
        assert!(p.t >= p.fall_t + 1.0 - 1e-9, "{p:?}");
        assert_eq!(fall["down_s"].as_f64(), p.down_s, "{p:?} vs {fall}");
        if let Some(down) = p.down_s {
            assert!(p.t < p.fall_t + down, "{p:?} taken after its hand-over");
        }
    }
    for pair in poses.windows(2) {
        if (pair[0].robot.as_str(), pair[0].fall_t) == (pair[1].robot.as_str(), pair[1].fall_t) {
            assert!(pair[1].t - pair[0].t >= 0.5 - 1e-9, "{pair:?}");
        }
    }
    // A file that is not a recording is refused, not panicked on.
    let bad = dir.join("bad.tlog");
    std::fs::write(&bad, b"not a tlog").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["falls", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.tlog"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `tinker falls REC --poses` with these `--poses-after-s` and `--poses-every-s`, the file
/// written into `dir` and loaded as the trainer loads its recorded starts.
fn poses_of(
    recording: &Path,
    dir: &Path,
    (after_s, every_s): (&str, &str),
) -> Vec<tinker_train::recorded::RecordedStart> {
    let poses_path = dir.join("poses.json");
    let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
        .args(["falls", recording.to_str().unwrap(), "--poses"])
        .arg(&poses_path)
        .args(["--poses-after-s", after_s, "--poses-every-s", every_s])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let field = tinker_sim::FieldSpec::default();
    tinker_train::recorded::load_recorded_starts(&poses_path, &field)
        .expect("the poses load as recorded starts")
}

/// A recovery evaluation's recording has no field on the wire (no ball, no goals): its
/// spells' poses are put at the field's centre, so the trainer can start from its own slow
/// get-ups as from a match's.
#[test]
fn a_recovery_evaluations_spells_give_poses_at_the_centre() {
    let dir = scratch("record-recovery-poses");
    let path = dir.join("r.tlog");
    tinker(&[
        "eval",
        "recovery",
        "--starts",
        "lying",
        "--trials",
        "4",
        "--seed",
        "1",
        "--json",
        "--record",
        path.to_str().unwrap(),
    ]);
    let poses = poses_of(&path, &dir, ("0.2", "0.2"));
    assert!(!poses.is_empty(), "four lying starts, none down 0.2 s?");
    for p in &poses {
        assert_eq!(p.xy, [0.0, 0.0], "{p:?}");
        assert!(p.t >= p.fall_t + 0.2 - 1e-9, "{p:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_damaged_recording_is_refused_with_its_offset() {
    let dir = scratch("record-bad");
    let path = dir.join("good.tlog");
    tinker(&[
        "run",
        "--seconds",
        "1",
        "--lockstep",
        "--quiet",
        "--json",
        "--robot",
        &format!("recb{}", std::process::id()),
        "--record",
        path.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.tlog");
    std::fs::write(&cut, &bytes[..bytes.len() - 700]).unwrap();
    let mut flipped = bytes.clone();
    let at = bytes.len() / 2;
    flipped[at] ^= 0x10;
    let bad = dir.join("flipped.tlog");
    std::fs::write(&bad, &flipped).unwrap();
    for (file, expect) in [(&cut, "truncated at byte"), (&bad, "corrupt at byte")] {
        let out = Command::new(env!("CARGO_BIN_EXE_tinker"))
            .args(["replay", file.to_str().unwrap()])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(stderr.contains(expect), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}
