//! The standing scenario: the servos hold the nominal crouch, nothing else acts, and the run is
//! measured (tilt, torso height, drift, physics speed). `tinker stand` and the tests share it.

use std::time::Instant;

use serde::Serialize;
use tinker_shared::fall;

use crate::robot::sensors::SensorReadings;
use crate::world::SimWorld;

/// Running extremes of the torso's posture over a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostureTrack {
    start_xy: [f64; 2],
    pub max_tilt_deg: f64,
    pub min_base_height_m: f64,
    pub max_base_height_m: f64,
    /// Largest horizontal distance of the torso origin from where it started, m.
    pub drift_m: f64,
    /// Simulated time of the first sample meeting the raw fallen rule, s.
    pub fell_at_s: Option<f64>,
}

impl PostureTrack {
    pub fn new(first: &SensorReadings) -> Self {
        let p = first.truth.base_position;
        let mut t = Self {
            start_xy: [p[0], p[1]],
            max_tilt_deg: 0.0,
            min_base_height_m: f64::INFINITY,
            max_base_height_m: f64::NEG_INFINITY,
            drift_m: 0.0,
            fell_at_s: None,
        };
        t.record(first);
        t
    }

    pub fn record(&mut self, r: &SensorReadings) {
        let p = r.truth.base_position;
        let q = r.truth.base_orientation;
        self.max_tilt_deg = self.max_tilt_deg.max(fall::tilt_deg(q));
        self.min_base_height_m = self.min_base_height_m.min(p[2]);
        self.max_base_height_m = self.max_base_height_m.max(p[2]);
        let d = (p[0] - self.start_xy[0]).hypot(p[1] - self.start_xy[1]);
        self.drift_m = self.drift_m.max(d);
        if self.fell_at_s.is_none() && fall::is_fallen_raw(q, p[2]) {
            self.fell_at_s = Some(r.time);
        }
    }
}

/// What `tinker stand --json` prints.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StandReport {
    pub seconds: f64,
    pub fell: bool,
    /// First time the raw fallen rule held (tilt > 25° or base < 0.22 m), if it did.
    pub fell_at_s: Option<f64>,
    pub max_tilt_deg: f64,
    pub min_base_height_m: f64,
    pub max_base_height_m: f64,
    pub drift_m: f64,
    pub physics_steps: u64,
    pub physics_steps_per_s: f64,
    pub real_time_factor: f64,
}

/// Holds the current servo commands for `seconds` of simulated time and reports.
pub fn run_stand(world: &mut SimWorld, seconds: f64) -> StandReport {
    let dt = world.config().physics.dt;
    let steps = (seconds / dt).round().max(0.0) as u64;
    let mut track = PostureTrack::new(world.readings());
    let started = Instant::now();
    for _ in 0..steps {
        world.step();
        track.record(world.readings());
    }
    let wall = started.elapsed().as_secs_f64();
    let steps_per_s = if wall > 0.0 {
        steps as f64 / wall
    } else {
        f64::INFINITY
    };
    StandReport {
        seconds,
        fell: track.fell_at_s.is_some(),
        fell_at_s: track.fell_at_s,
        max_tilt_deg: track.max_tilt_deg,
        min_base_height_m: track.min_base_height_m,
        max_base_height_m: track.max_base_height_m,
        drift_m: track.drift_m,
        physics_steps: steps,
        physics_steps_per_s: steps_per_s,
        real_time_factor: steps_per_s * dt,
    }
}
