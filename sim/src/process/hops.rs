//! Latency of every hop of the loop — state age, compute, command transit, sensor to
//! actuation, wake-up lateness — measured by the simulator from the timestamps each command
//! carries back, and summarised as percentiles. Kept apart from the process loop that feeds it:
//! the benchmark commands read the same figures.

use hdrhistogram::Histogram;
use serde::Serialize;
use tinker_shared::JointCommand;

/// Percentiles in µs.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize, PartialEq, Default)]
pub struct Percentiles {
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
    pub count: u64,
}

impl Percentiles {
    pub fn of(h: &Histogram<u64>) -> Self {
        let us = |ns: u64| ns as f64 / 1e3;
        if h.is_empty() {
            return Self::default();
        }
        Self {
            p50: us(h.value_at_quantile(0.5)),
            p90: us(h.value_at_quantile(0.9)),
            p99: us(h.value_at_quantile(0.99)),
            p999: us(h.value_at_quantile(0.999)),
            max: us(h.max()),
            count: h.len(),
        }
    }
}

/// Latency of every hop of the loop, one sample per applied command, ns histograms.
pub struct HopHistograms {
    pub state_age: Histogram<u64>,
    pub compute: Histogram<u64>,
    pub command: Histogram<u64>,
    pub sensor_to_actuation: Histogram<u64>,
    pub wake_late: Histogram<u64>,
}

impl HopHistograms {
    pub(crate) fn new() -> Self {
        let h = || Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
        Self {
            state_age: h(),
            compute: h(),
            command: h(),
            sensor_to_actuation: h(),
            wake_late: h(),
        }
    }

    pub(crate) fn record(h: &mut Histogram<u64>, ns: u64) {
        // Values are clamped into the histogram's range (1 ns .. 60 s), never dropped.
        let _ = h.record(ns.clamp(1, 60_000_000_000));
    }

    /// Each histogram as (value ns, count) pairs of its recorded buckets.
    pub fn samples(&self) -> std::collections::BTreeMap<String, Vec<[u64; 2]>> {
        let pairs = |h: &Histogram<u64>| {
            h.iter_recorded()
                .map(|v| [v.value_iterated_to(), v.count_at_value()])
                .collect::<Vec<_>>()
        };
        [
            ("state_age_us", &self.state_age),
            ("compute_us", &self.compute),
            ("command_us", &self.command),
            ("sensor_to_actuation_us", &self.sensor_to_actuation),
            ("wake_late_us", &self.wake_late),
        ]
        .into_iter()
        .map(|(k, h)| (k.to_string(), pairs(h)))
        .collect()
    }

    pub fn summary(&self) -> HopSummary {
        HopSummary {
            state_age_us: Percentiles::of(&self.state_age),
            compute_us: Percentiles::of(&self.compute),
            command_us: Percentiles::of(&self.command),
            sensor_to_actuation_us: Percentiles::of(&self.sensor_to_actuation),
            wake_late_us: Percentiles::of(&self.wake_late),
        }
    }
}

/// The hops in µs.
#[derive(Debug, Clone, Copy, Serialize, serde::Deserialize, PartialEq, Default)]
pub struct HopSummary {
    /// Controller read time − state publish time.
    pub state_age_us: Percentiles,
    /// Command publish − controller read.
    pub compute_us: Percentiles,
    /// Simulator receive − command publish.
    pub command_us: Percentiles,
    /// Command applied (physics step starts) − state sampled.
    pub sensor_to_actuation_us: Percentiles,
    /// Controller wake-up − its deadline.
    pub wake_late_us: Percentiles,
}

/// Records the hops a received command carries; returns its state's sample time if known.
pub(crate) fn record_hops(
    hops: &mut HopHistograms,
    cmd: &JointCommand,
    received_ns: u64,
    sampled_at: &[(u64, u64)],
) -> Option<u64> {
    if cmd.state_seq == 0 || cmd.state_publish_time_ns == 0 {
        return None;
    }
    let r = &mut *hops;
    HopHistograms::record(
        &mut r.state_age,
        cmd.state_read_time_ns
            .saturating_sub(cmd.state_publish_time_ns),
    );
    HopHistograms::record(
        &mut r.compute,
        cmd.publish_time_ns.saturating_sub(cmd.state_read_time_ns),
    );
    HopHistograms::record(
        &mut r.command,
        received_ns.saturating_sub(cmd.publish_time_ns),
    );
    HopHistograms::record(&mut r.wake_late, cmd.wake_lateness_ns);
    let (seq, t) = sampled_at[(cmd.state_seq as usize) % sampled_at.len()];
    (seq == cmd.state_seq).then_some(t)
}
