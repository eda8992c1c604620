//! The `.tlog` format: what is written reads back exactly; a truncated or damaged file is an
//! error that names the byte, never a panic; a replay of a recording finds no difference, and
//! finds the one planted in it.

mod common;

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use tinker_controller::recorder::Recorder;
use tinker_controller::replay::replay_file;
use tinker_controller::runner::Ticked;
use tinker_controller::tlog::{
    self, KIND_END, KIND_TICK, PolicyRecord, StreamHeader, TickRecord, TlogError, TlogReader,
};
use tinker_controller::{TickConfig, TickInput};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tinker-tlog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn stream() -> StreamHeader {
    StreamHeader {
        robot: "test".into(),
        session: 7,
        lockstep: true,
        tick_config: TickConfig::default(),
        observation: 1,
        policies: vec![
            PolicyRecord {
                slot: "bskn".into(),
                name: "zero residual".into(),
                path: None,
                blob: None,
            },
            PolicyRecord {
                slot: "frn".into(),
                name: "zero residual".into(),
                path: None,
                blob: None,
            },
        ],
        command_line: vec!["test".into()],
    }
}

/// Records `ticks` ticks of the zero-policy controller on synthetic states (standing, then
/// tilted past the fall threshold, then standing), as the runner would.
fn record(path: &Path, ticks: u64) -> Vec<TickRecord> {
    let mut c = common::controller();
    c.set_session(7);
    let mut rec = Recorder::create(path, stream(), Vec::new()).unwrap();
    let mut written = Vec::new();
    for k in 1..=ticks {
        let state = if (ticks / 3..2 * ticks / 3).contains(&k) {
            common::tilted(k, 60.0)
        } else {
            common::standing(k)
        };
        let input = TickInput {
            state: (k % 17 != 0).then_some(&state),
            now_ns: state.publish_time_ns + 1_000_000,
            tick: k,
            missed_ticks: 0,
        };
        let produced = c.tick(&input);
        let mut sent = produced;
        sent.publish_time_ns = input.now_ns + 50_000;
        sent.compute_ns = 40_000 + k;
        let r = TickRecord::of(&Ticked {
            input: &input,
            produced: &produced,
            sent: &sent,
        });
        rec.push(r);
        written.push(r);
    }
    let end = rec.finish().unwrap();
    assert_eq!(end.ticks, ticks);
    assert_eq!(end.dropped, 0);
    written
}

#[test]
fn a_recording_reads_back_exactly_and_replays_without_a_difference() {
    let path = scratch("roundtrip.tlog");
    let written = record(&path, 300);
    let mut r = TlogReader::open(&path).unwrap();
    r.check_layouts().unwrap();
    assert_eq!(r.header.streams, vec![stream()]);
    let mut read = Vec::new();
    while let Some(f) = r.next_frame().unwrap() {
        match f.kind {
            KIND_TICK => read.push(f.tick().unwrap()),
            KIND_END => assert_eq!(f.end().unwrap().ticks, 300),
            k => panic!("kind {k}"),
        }
    }
    assert_eq!(read, written, "what was recorded is what reads back");
    let report = replay_file(&path).unwrap();
    assert_eq!(report.ticks, 300);
    assert_eq!(report.commands_compared, 300);
    assert_eq!(report.mismatches, 0, "{report:?}");
    // The recording went through a fall and back: the replay covered both policies' paths.
    assert!(
        read.iter()
            .any(|t| t.command.posture != read[0].command.posture)
    );
}

#[test]
fn the_replay_finds_a_planted_difference_and_names_the_field() {
    let path = scratch("planted.tlog");
    record(&path, 120);
    // Rewrite the file with one command's target nudged by one ulp, its checksum redone.
    let mut r = TlogReader::open(&path).unwrap();
    let blobs = r.blobs.clone();
    let header = r.header.clone();
    let planted = scratch("planted-out.tlog");
    let mut out = std::io::BufWriter::new(std::fs::File::create(&planted).unwrap());
    tlog::write_header(&mut out, &header, &blobs).unwrap();
    while let Some(f) = r.next_frame().unwrap() {
        if f.kind == KIND_TICK {
            let mut t = f.tick().unwrap();
            if t.tick == 60 {
                t.command.q_target[3] = f64::from_bits(t.command.q_target[3].to_bits() + 1);
            }
            tlog::write_frame(&mut out, KIND_TICK, 0, &t.payload()).unwrap();
        } else {
            tlog::write_frame(&mut out, f.kind, f.stream, &f.payload).unwrap();
        }
    }
    drop(out);
    let report = replay_file(&planted).unwrap();
    assert_eq!(report.mismatches, 1, "{report:?}");
    let m = report.first_mismatch.unwrap();
    assert_eq!((m.tick, m.field.as_str()), (60, "q_target"));
}

#[test]
fn content_leaves_out_exactly_the_wall_clock() {
    let path = scratch("clock.tlog");
    let t = record(&path, 10)[5];
    let (content, clock) = t.split();
    assert_eq!(TickRecord::join(&content, &clock), t);
    assert_eq!(content.now_ns, 0);
    assert_eq!(content.state.publish_time_ns, 0);
    assert_eq!(content.command.session, 0);
    assert_eq!(content.command.q_target, t.command.q_target);
    assert_eq!(content.state.joint_q, t.state.joint_q);
}

#[test]
fn a_file_that_is_not_a_recording_is_named_as_such() {
    let path = scratch("not.tlog");
    std::fs::write(&path, b"hello, this is text").unwrap();
    let e = TlogReader::open(&path).err().unwrap();
    assert!(matches!(e, TlogError::Magic { .. }), "{e}");
    let e = replay_file(Path::new("/nonexistent/x.tlog")).err().unwrap();
    assert!(e.to_string().contains("/nonexistent/x.tlog"), "{e}");
}

/// Reads a whole file, frames and all; an error is fine, a panic is not.
fn read_all(path: &Path) -> Result<usize, TlogError> {
    let mut r = TlogReader::open(path)?;
    let mut n = 0;
    while let Some(f) = r.next_frame()? {
        if f.kind == KIND_TICK {
            f.tick()?;
        } else {
            f.end()?;
        }
        n += 1;
    }
    Ok(n)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Cut anywhere: an error naming the offset (or, cut exactly between frames, a clean
    /// shorter file, which the replay then calls incomplete).
    #[test]
    fn a_truncated_file_is_an_error_naming_the_offset(cut in 0.0f64..1.0) {
        let path = scratch("whole.tlog");
        if !path.exists() {
            record(&path, 40);
        }
        let bytes = std::fs::read(&path).unwrap();
        let at = (cut * bytes.len() as f64) as usize;
        let short = scratch(&format!("cut-{at}.tlog"));
        std::fs::write(&short, &bytes[..at]).unwrap();
        match read_all(&short) {
            Err(TlogError::Truncated { offset, .. }) => prop_assert!(offset <= at as u64),
            Err(TlogError::Magic { .. }) | Err(TlogError::Header(_)) => prop_assert!(at < 1000),
            Err(e) => prop_assert!(false, "unexpected error {e}"),
            Ok(_) => {
                let replay = replay_file(&short);
                prop_assert!(replay.is_err(), "a cut file replays as complete");
            }
        }
        std::fs::remove_file(&short).ok();
    }

    /// Flip one byte anywhere: the reader says where, or (in the header) what is wrong.
    #[test]
    fn a_flipped_byte_is_found(pos in 0.0f64..1.0, bit in 0u8..8) {
        let path = scratch("whole-flip.tlog");
        if !path.exists() {
            record(&path, 40);
        }
        let mut bytes = std::fs::read(&path).unwrap();
        let at = ((pos * bytes.len() as f64) as usize).min(bytes.len() - 1);
        bytes[at] ^= 1 << bit;
        let bad = scratch(&format!("flip-{at}-{bit}.tlog"));
        std::fs::write(&bad, &bytes).unwrap();
        let r = read_all(&bad);
        // The JSON header can survive a flip in a string's letter; everything after it cannot.
        let header_end = 16 + u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        if at >= header_end {
            prop_assert!(r.is_err(), "a flip at byte {at} went unnoticed");
        }
        if let Err(e) = r {
            prop_assert!(!e.to_string().is_empty());
        }
        std::fs::remove_file(&bad).ok();
    }
}

#[test]
fn a_configuration_recorded_before_the_rise_rule_replays_with_the_papers_rule() {
    use tinker_controller::posture::RiseRule;
    let mut v = serde_json::to_value(TickConfig::default()).unwrap();
    v.as_object_mut().unwrap().remove("rise");
    let old: TickConfig = serde_json::from_value(v).expect("an old header still reads");
    assert_eq!(old.rise, RiseRule::PAPER);
    assert_ne!(
        TickConfig::default().rise,
        RiseRule::PAPER,
        "the default is stricter"
    );
}

#[test]
fn a_stream_header_from_before_the_observation_version_reads_as_the_58_values() {
    let mut v = serde_json::to_value(stream()).unwrap();
    v.as_object_mut().unwrap().remove("observation");
    let old: StreamHeader = serde_json::from_value(v).expect("an old header still reads");
    assert_eq!(old.observation, 1);
}

#[test]
fn a_recording_of_another_observation_layout_is_refused_by_its_version() {
    use tinker_controller::replay::controller_for;
    // The zero residual reads the 58 values (version 1); a header claiming version 2 (a BSKN
    // reading the plan block) cannot be replayed with it.
    let mut header = stream();
    header.observation = 2;
    let err = match controller_for(0, &header, &[]) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a version mismatch must be refused"),
    };
    assert!(err.contains("observation layout version 2"), "{err}");
    assert!(err.contains("version 1"), "{err}");
    assert!(controller_for(0, &stream(), &[]).is_ok());
}
