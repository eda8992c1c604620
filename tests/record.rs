//! Recording and replay through the real processes: a lockstep run recorded twice gives the
//! same content byte for byte, each replays with no difference, a match records both robots,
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
