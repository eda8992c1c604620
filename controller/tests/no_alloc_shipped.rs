//! The real tick allocates nothing: the shipped BSKN and FRN, loaded from their ONNX files, run
//! through a fall (BSKN → FRN) and a rise (FRN → BSKN) under a counting allocator.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use common::ALLOCATIONS;
use tinker_controller::app::{DEFAULT_BSKN, DEFAULT_FRN};
use tinker_controller::observation::OBS_DIM;
use tinker_controller::{Controller, Policy, TickConfig};
use tinker_shared::NUM_JOINTS;

#[global_allocator]
static GLOBAL: common::Counting = common::Counting;

/// A loaded policy that counts its calls and its non-zero actions, so the test knows both
/// networks really ran.
struct Counted {
    inner: Box<dyn Policy>,
    calls: Arc<AtomicU64>,
    nonzero: Arc<AtomicU64>,
}

impl Policy for Counted {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        self.inner.act(observation, action);
        self.calls.fetch_add(1, Ordering::Relaxed);
        if action.iter().any(|a| *a != 0.0) {
            self.nonzero.fetch_add(1, Ordering::Relaxed);
        }
    }
    fn reset(&mut self) {
        self.inner.reset();
    }
    fn layout(&self) -> tinker_controller::observation::ObservationLayout {
        self.inner.layout()
    }
}

fn shipped(relative: &str) -> (Counted, Arc<AtomicU64>, Arc<AtomicU64>) {
    let calls = Arc::new(AtomicU64::new(0));
    let nonzero = Arc::new(AtomicU64::new(0));
    let counted = Counted {
        inner: common::shipped_policy(relative),
        calls: Arc::clone(&calls),
        nonzero: Arc::clone(&nonzero),
    };
    (counted, calls, nonzero)
}

#[test]
fn the_shipped_policies_tick_without_allocating_through_a_fall_and_a_rise() {
    common::count_this_thread();
    let (bskn, bskn_calls, bskn_nonzero) = shipped(DEFAULT_BSKN);
    let (frn, frn_calls, frn_nonzero) = shipped(DEFAULT_FRN);
    let mut c = Controller::new(TickConfig::walking(), Box::new(bskn), Box::new(frn));
    // Standing with the ball about, fallen on the side, standing again, fallen again: the
    // second round is counted, after the first has warmed every path.
    let mut states = Vec::new();
    for k in 1..=2000u64 {
        let s = match (k / 250) % 4 {
            0 | 2 => common::with_ball(common::standing(k), k),
            _ => common::tilted(k, 90.0),
        };
        states.push(s);
    }
    for s in &states[..1000] {
        common::tick(&mut c, s);
    }
    let switches_before = c.stats().posture_switches;
    let (bskn_before, frn_before) = (
        bskn_calls.load(Ordering::Relaxed),
        frn_calls.load(Ordering::Relaxed),
    );
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut checksum = 0.0;
    for s in &states[1000..] {
        let cmd = common::tick(&mut c, s);
        checksum += cmd.q_target.iter().sum::<f64>();
    }
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert!(checksum.is_finite());
    assert!(
        c.stats().posture_switches - switches_before >= 3,
        "a fall, a rise and a fall in the counted round: {:?}",
        c.stats()
    );
    assert!(bskn_calls.load(Ordering::Relaxed) - bskn_before >= 400);
    assert!(frn_calls.load(Ordering::Relaxed) - frn_before >= 400);
    assert!(bskn_nonzero.load(Ordering::Relaxed) > 0, "the BSKN acted");
    assert!(frn_nonzero.load(Ordering::Relaxed) > 0, "the FRN acted");
    assert_eq!(
        after - before,
        0,
        "the tick with the shipped policies allocated {} times in 1000 ticks",
        after - before
    );
}
