//! How much of its reach the FRN uses: over a recording's ticks where the FRN alone has the
//! robot, per joint kind, the share of targets at the end of the recovery residual's reach
//! (|u| ≥ 0.95 toward flexion or extension, u read back from the target) or at the joint's
//! limit, and a histogram of u; then how often the PD torque asked is past the motor's peak
//! and how often the damping alone is half of it. The reach is the recorded stream's own.
//!
//! `cargo run --release -p tinker-lab --example getup_range -- R.tlog` (e.g. a recording of
//! `tinker eval recovery --record R.tlog`).

use std::path::Path;

use tinker_controller::tlog::{KIND_TICK, TlogReader};
use tinker_shared::messages::{WirePolicy, WirePosture};
use tinker_shared::{JOINTS, JointKind};

fn main() -> anyhow::Result<()> {
    let path = std::env::args()
        .nth(1)
        .ok_or_else(|| anyhow::anyhow!("usage: getup_range R.tlog"))?;
    let mut reader = TlogReader::open(Path::new(&path))?;
    let modes: Vec<_> = reader
        .header
        .streams
        .iter()
        .map(|s| s.tick_config.fallen_mode)
        .collect();
    let mut samples = [0u64; 5];
    let mut flexed = [0u64; 5];
    let mut extended = [0u64; 5];
    let mut at_limit = [0u64; 5];
    let mut histogram = [[0u64; 10]; 5];
    // The commanded PD torque's parts, as the servo computes it before its limit.
    let mut saturated = [0u64; 5];
    let mut damping_heavy = [0u64; 5];
    let mut speed_sum = [0f64; 5];
    while let Some(frame) = reader.next_frame()? {
        if frame.kind != KIND_TICK {
            continue;
        }
        let record = frame.tick()?;
        let (c, state) = (record.command, record.state);
        if record.has_state != 1
            || c.posture != WirePosture::Fallen as u32
            || c.active_policy != WirePolicy::Frn as u32
            || c.blend < 1.0
        {
            continue;
        }
        let mode = &modes[frame.stream as usize];
        for (i, j) in JOINTS.iter().enumerate() {
            let k = j.kind.index();
            let u = (c.q_target[i] - j.crouch_gain * mode.crouch) / mode.residual[k];
            // Toward the crouch's sign is flexion (the legs mirror each other's signs).
            let flexion = if j.crouch_gain < 0.0 { -u } else { u };
            samples[k] += 1;
            flexed[k] += u64::from(flexion >= 0.95);
            extended[k] += u64::from(flexion <= -0.95);
            let q = c.q_target[i];
            at_limit[k] += u64::from((q - j.lower).abs() < 1e-3 || (q - j.upper).abs() < 1e-3);
            let bin = ((flexion + 1.0) * 5.0).floor().clamp(0.0, 9.0) as usize;
            histogram[k][bin] += 1;
            let dq = state.joint_dq[i];
            let spring = c.kp[i] * (q - state.joint_q[i]);
            let damping = c.kd[i] * (c.dq_target[i] - dq);
            saturated[k] += u64::from((spring + damping).abs() >= j.effort);
            damping_heavy[k] += u64::from(damping.abs() >= 0.5 * j.effort);
            speed_sum[k] += dq.abs();
        }
    }
    println!(
        "{} FRN ticks; per kind, % of both legs' targets",
        samples[0] / 2
    );
    for k in 0..5 {
        let pct = |n: u64| 100.0 * n as f64 / samples[k].max(1) as f64;
        let bins: Vec<String> = histogram[k]
            .iter()
            .map(|&n| format!("{:.0}", pct(n)))
            .collect();
        println!(
            "{:6} flexed to the reach {:5.1}  extended to it {:5.1}  at the joint limit {:5.1}  u from −1 to 1: {}",
            JointKind::ALL[k].name(),
            pct(flexed[k]),
            pct(extended[k]),
            pct(at_limit[k]),
            bins.join(" ")
        );
    }
    for k in 0..5 {
        let pct = |n: u64| 100.0 * n as f64 / samples[k].max(1) as f64;
        println!(
            "{:6} PD torque at the motor's peak {:5.1}  damping ≥ half the peak {:5.1}  mean |dq| {:.2} rad/s",
            JointKind::ALL[k].name(),
            pct(saturated[k]),
            pct(damping_heavy[k]),
            speed_sum[k] / samples[k].max(1) as f64
        );
    }
    Ok(())
}
