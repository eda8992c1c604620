//! Recording costs the tick no allocation: a push into the recorder's ring, with the writer
//! thread draining it to disk meanwhile, allocates nothing (a counting allocator proves it; its
//! count is process-wide, so the writer thread is counted too).

mod common;

use std::sync::atomic::Ordering;

use common::ALLOCATIONS;
use tinker_controller::recorder::Recorder;
use tinker_controller::runner::Ticked;
use tinker_controller::tlog::{StreamHeader, TickRecord};
use tinker_controller::{TickConfig, TickInput};

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

#[test]
fn recording_a_tick_allocates_nothing() {
    common::count_this_thread();
    let path = std::env::temp_dir().join(format!("tinker-noalloc-{}.tlog", std::process::id()));
    let header = StreamHeader {
        robot: "test".into(),
        session: 1,
        lockstep: true,
        tick_config: TickConfig::default(),
        policies: Vec::new(),
        command_line: Vec::new(),
        observation: 1,
    };
    let mut rec = Recorder::create(&path, header, Vec::new()).unwrap();
    let mut c = common::controller();
    let states: Vec<_> = (1..=3000u64).map(common::standing).collect();
    let step = |c: &mut tinker_controller::Controller, rec: &mut Recorder, s| {
        let input = TickInput {
            state: Some(s),
            now_ns: 0,
            tick: 0,
            missed_ticks: 0,
        };
        let produced = c.tick(&input);
        rec.push(TickRecord::of(&Ticked {
            input: &input,
            produced: &produced,
            sent: &produced,
        }));
    };
    for s in &states[..200] {
        step(&mut c, &mut rec, s);
    }
    // Let the writer's first pass (its buffer is allocated up front) happen before counting.
    std::thread::sleep(std::time::Duration::from_millis(50));
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for (i, s) in states[200..].iter().enumerate() {
        step(&mut c, &mut rec, s);
        if i % 500 == 0 {
            // Give the writer time to drain, as 100 Hz would.
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    let dropped = rec.dropped();
    let end = rec.finish().unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(
        after - before,
        0,
        "recording allocated {} times",
        after - before
    );
    assert_eq!(
        end.ticks + dropped,
        3000,
        "every record written or counted as dropped"
    );
}
