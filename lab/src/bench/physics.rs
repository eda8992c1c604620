//! `tinker bench physics`: how fast rapier steps one robot standing — per-step wall time and
//! whole-run throughput, over fresh worlds.

use std::fmt;
use std::time::Instant;

use anyhow::ensure;
use serde::Serialize;
use tinker_sim::SimWorld;

use crate::SimFiles;
use crate::stats::{median, percentile};

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsOptions {
    pub sim: SimFiles,
    /// Simulated seconds per repetition.
    pub seconds: f64,
    /// Repetitions (a fresh world each).
    pub repeat: u32,
}

#[derive(Debug, Clone, Serialize)]
pub struct PhysicsReport {
    pub scene: &'static str,
    pub dt_s: f64,
    pub solver_iterations: usize,
    pub internal_pgs_iterations: usize,
    pub steps_per_repeat: u64,
    pub repeats: u32,
    /// Per-step wall time over all repetitions, µs (nearest rank).
    pub step_us_p50: f64,
    pub step_us_p99: f64,
    pub step_us_max: f64,
    /// Whole-run throughput of each repetition.
    pub steps_per_s: Vec<f64>,
    pub steps_per_s_median: f64,
    pub real_time_factor_median: f64,
    pub world_build_ms_median: f64,
}

impl fmt::Display for PhysicsReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} x {} steps at dt {} s ({} iterations, {} PGS)",
            self.scene,
            self.repeats,
            self.steps_per_repeat,
            self.dt_s,
            self.solver_iterations,
            self.internal_pgs_iterations
        )?;
        writeln!(
            f,
            "step wall time p50 {:.1} µs, p99 {:.1} µs, max {:.0} µs",
            self.step_us_p50, self.step_us_p99, self.step_us_max
        )?;
        write!(
            f,
            "throughput median {:.0} steps/s = {:.0}x real time; world build {:.2} ms",
            self.steps_per_s_median, self.real_time_factor_median, self.world_build_ms_median
        )
    }
}

pub fn run(args: PhysicsOptions) -> anyhow::Result<PhysicsReport> {
    ensure!(args.repeat >= 1, "--repeat must be at least 1");
    ensure!(
        args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 3600.0,
        "--seconds must be in (0, 3600], got {}",
        args.seconds
    );
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let dt = config.physics.dt;
    let steps = ((args.seconds / dt).round() as u64).max(1);
    let mut step_us = Vec::with_capacity((steps * args.repeat as u64) as usize);
    let mut rates = Vec::new();
    let mut builds = Vec::new();
    for _ in 0..args.repeat {
        let t = Instant::now();
        let mut world = SimWorld::new(&model, &config)?;
        builds.push(t.elapsed().as_secs_f64() * 1e3);
        let run = Instant::now();
        for _ in 0..steps {
            let s = Instant::now();
            world.step();
            step_us.push(s.elapsed().as_secs_f64() * 1e6);
        }
        rates.push(steps as f64 / run.elapsed().as_secs_f64());
    }
    step_us.sort_by(f64::total_cmp);
    let steps_per_s_median = median(&mut rates.clone());
    let at = |q: f64| percentile(&step_us, q).unwrap_or(f64::NAN);
    Ok(PhysicsReport {
        scene: "one robot standing (nominal crouch, servos holding)",
        dt_s: dt,
        solver_iterations: config.physics.solver_iterations,
        internal_pgs_iterations: config.physics.internal_pgs_iterations,
        steps_per_repeat: steps,
        repeats: args.repeat,
        step_us_p50: at(0.5),
        step_us_p99: at(0.99),
        step_us_max: at(1.0),
        steps_per_s: rates,
        steps_per_s_median,
        real_time_factor_median: steps_per_s_median * dt,
        world_build_ms_median: median(&mut builds),
    })
}
