//! The open-loop gait oscillator and the target law θ = d_h·u_f + d_0 + k·a (docs/sources.md §2).
//!
//! Within a gait cycle of 2·T1 ticks the right leg swings first (u_f1 rises and falls over T1
//! ticks), then the left (u_f2). Hip pitch, knee and ankle follow the swing signal with the crouch
//! gains of the joint table (∓1, ±2, ±1); hip yaw and roll move by the residual only.
//! The phase comes from the tick index alone, so it never drifts from the clock.

use std::f64::consts::PI;

use tinker_shared::{JOINTS, NUM_JOINTS, Side};

/// Parameters of one oscillator mode.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OscillatorMode {
    /// Swing amplitude d_h, rad (scaled per joint by the crouch gain).
    pub swing: f64,
    /// Crouch depth d_0, rad (scaled per joint by the crouch gain).
    pub crouch: f64,
    /// Residual scale k per joint kind [yaw, roll, pitch, knee, ankle], rad per unit action.
    pub residual: [f64; 5],
}

/// Walk: d_h = 40°, d_0 = 0.5 rad, k = [30, 60, 80, 30, 80]° (Tinker2Agent).
pub const WALK: OscillatorMode = OscillatorMode {
    swing: 40.0 * PI / 180.0,
    crouch: tinker_shared::joints::NOMINAL_CROUCH_D0,
    residual: [
        30.0 * PI / 180.0,
        60.0 * PI / 180.0,
        80.0 * PI / 180.0,
        30.0 * PI / 180.0,
        80.0 * PI / 180.0,
    ],
};

/// Stand: the walk mode without swing (what the zero-residual policy runs by default, because
/// the walk oscillator alone falls within a second).
pub const STAND: OscillatorMode = OscillatorMode { swing: 0.0, ..WALK };

/// Recovery (FRN): no swing, residual ×1.25 = [37.5, 75, 100, 37.5, 100]° (Tinker3Agent).
pub const RECOVERY: OscillatorMode = OscillatorMode {
    swing: 0.0,
    crouch: tinker_shared::joints::NOMINAL_CROUCH_D0,
    residual: [
        1.25 * 30.0 * PI / 180.0,
        1.25 * 60.0 * PI / 180.0,
        1.25 * 80.0 * PI / 180.0,
        1.25 * 30.0 * PI / 180.0,
        1.25 * 80.0 * PI / 180.0,
    ],
};

/// Recovery with the knee and hip pitch reaching their joint ranges: knee 75° (the paper's
/// 37.5° about the crouch's 1 rad leaves 0.35–1.65 rad of the knee's 0–2.35), hip pitch 120°
/// (100° stops 0.3 rad short of full extension); the other kinds as [`RECOVERY`]. Why: the
/// shipped FRN held its knee target at the paper's reach on a third of its ticks
/// (docs/experiments.md "The get-up's reach").
pub const RECOVERY_FULL_REACH: OscillatorMode = OscillatorMode {
    residual: [
        RECOVERY.residual[0],
        RECOVERY.residual[1],
        120.0 * PI / 180.0,
        75.0 * PI / 180.0,
        RECOVERY.residual[4],
    ],
    ..RECOVERY
};

/// The gait phase at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    /// Right-leg swing signal, 0..1.
    pub u_f1: f64,
    /// Left-leg swing signal, 0..1.
    pub u_f2: f64,
    /// Phase encoding [sin(π·tp/T1), cos(π·tp/T1)].
    pub encoding: [f64; 2],
}

/// The phase at tick `k` with half-cycle `t1` ticks; tp = (k mod 2·T1) + 1 runs 1..=2·T1.
pub fn phase(k: u64, t1: u32) -> Phase {
    let t1 = t1.max(1) as u64;
    let tp = (k % (2 * t1)) + 1;
    let t1f = t1 as f64;
    let (u_f1, u_f2) = if tp <= t1 {
        ((1.0 - (2.0 * PI * tp as f64 / t1f).cos()) / 2.0, 0.0)
    } else {
        (0.0, (1.0 - (2.0 * PI * (tp - t1) as f64 / t1f).cos()) / 2.0)
    };
    let angle = PI * tp as f64 / t1f;
    Phase {
        u_f1,
        u_f2,
        encoding: [angle.sin(), angle.cos()],
    }
}

/// Joint targets θ_i = g_i·(d_h·u_f,leg + d_0) + k_i·u_i before limits (g_i = crouch gain).
pub fn targets(mode: &OscillatorMode, phase: &Phase, u: &[f64; NUM_JOINTS]) -> [f64; NUM_JOINTS] {
    let mut out = [0.0; NUM_JOINTS];
    for (i, j) in JOINTS.iter().enumerate() {
        let swing = match j.side {
            Side::Right => phase.u_f1,
            Side::Left => phase.u_f2,
        };
        out[i] = j.crouch_gain * (mode.swing * swing + mode.crouch)
            + mode.residual[j.kind.index()] * u[i];
    }
    out
}

/// Linear blend of two modes, `beta` = share of `b`.
pub fn blend_modes(a: &OscillatorMode, b: &OscillatorMode, beta: f64) -> OscillatorMode {
    let mix = |x: f64, y: f64| x + (y - x) * beta;
    let mut residual = [0.0; 5];
    for (r, (x, y)) in residual.iter_mut().zip(a.residual.iter().zip(&b.residual)) {
        *r = mix(*x, *y);
    }
    OscillatorMode {
        swing: mix(a.swing, b.swing),
        crouch: mix(a.crouch, b.crouch),
        residual,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tinker_shared::JointKind;

    /// Each joint's reachable targets in a mode without swing, u ∈ [−1, 1], within its limits.
    fn reach(mode: &OscillatorMode) -> Vec<(JointKind, f64, f64)> {
        let still = phase(0, 30);
        let at = |u: f64| {
            targets(
                mode,
                &Phase {
                    u_f1: 0.0,
                    u_f2: 0.0,
                    ..still
                },
                &[u; NUM_JOINTS],
            )
        };
        let (lo, hi) = (at(-1.0), at(1.0));
        JOINTS
            .iter()
            .enumerate()
            .map(|(i, j)| (j.kind, j.clamp(lo[i].min(hi[i])), j.clamp(lo[i].max(hi[i]))))
            .collect()
    }

    #[test]
    fn the_full_reach_spans_the_knee_and_hip_pitch_ranges_the_paper_s_does_not() {
        for ((kind, lo, hi), j) in reach(&RECOVERY_FULL_REACH).into_iter().zip(JOINTS) {
            if matches!(kind, JointKind::Knee | JointKind::HipPitch) {
                // Within 0.05 rad of either end (the knee's 0–2.35 from 1 ± 1.31).
                assert!(
                    lo - j.lower < 0.05 && j.upper - hi < 0.05,
                    "{}: {lo}..{hi}",
                    j.name
                );
            }
        }
        let knee_short = reach(&RECOVERY)
            .into_iter()
            .zip(JOINTS)
            .filter(|((kind, ..), _)| *kind == JointKind::Knee)
            .all(|((_, lo, hi), j)| hi - lo < 0.6 * (j.upper - j.lower));
        assert!(
            knee_short,
            "the paper's knee reach is ±37.5° about the crouch"
        );
        // The other kinds are the paper's.
        for k in [0, 1, 4] {
            assert_eq!(RECOVERY_FULL_REACH.residual[k], RECOVERY.residual[k]);
        }
        assert_eq!(RECOVERY_FULL_REACH.crouch, RECOVERY.crouch);
        assert_eq!(RECOVERY_FULL_REACH.swing, 0.0);
    }

    #[test]
    fn right_leg_swings_first_then_left() {
        let t1 = 30;
        let mid_right = phase(14, t1); // tp = 15, half of T1
        assert!((mid_right.u_f1 - 1.0).abs() < 1e-12 && mid_right.u_f2 == 0.0);
        let mid_left = phase(44, t1); // tp = 45
        assert!((mid_left.u_f2 - 1.0).abs() < 1e-12 && mid_left.u_f1 == 0.0);
        // Period 2·T1.
        assert_eq!(phase(3, t1), phase(3 + 60, t1));
        let p = phase(29, t1); // tp = T1: sin(π) ≈ 0, cos = -1
        assert!(p.encoding[0].abs() < 1e-12 && (p.encoding[1] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn stand_at_zero_action_is_the_nominal_pose() {
        let q = targets(&STAND, &phase(7, 30), &[0.0; NUM_JOINTS]);
        assert_eq!(q, tinker_shared::joints::nominal_pose());
    }

    #[test]
    fn walk_bends_the_swinging_knee_by_twice_the_swing() {
        let p = phase(14, 30); // right leg at full swing
        let q = targets(&WALK, &p, &[0.0; NUM_JOINTS]);
        assert!((q[8] - 2.0 * (WALK.swing + WALK.crouch)).abs() < 1e-12); // J_R3
        assert!((q[3] + 2.0 * WALK.crouch).abs() < 1e-12); // J_L3 at rest
        // A unit residual on hip roll moves it by k_roll.
        let mut u = [0.0; NUM_JOINTS];
        u[1] = 1.0;
        let q = targets(&WALK, &p, &u);
        assert!((q[1] - 60f64.to_radians()).abs() < 1e-12);
    }
}
