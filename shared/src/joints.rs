//! The joint table: names, order, limits and the nominal pose of Tinker's ten joints.
//!
//! This table is the single source of truth for joint order on the wire, in observations and in
//! every array indexed by joint. The simulator checks on load that `assets/tinker.urdf` agrees
//! with it, so the controller (which never reads the URDF) and the robot model cannot drift apart.
//!
//! Order: left leg hip-yaw, hip-roll, hip-pitch, knee, ankle, then the right leg in the same order
//! (the URDF's order and the NanoLoong hardware order). The Gewu/Unity scripts use right-leg first;
//! code ported from them must remap.

/// Number of actuated joints.
pub const NUM_JOINTS: usize = 10;

/// Joints per leg.
pub const JOINTS_PER_LEG: usize = 5;

/// Which leg a joint belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
}

/// What a joint does; also the index into per-kind gain tables (`JointKind::index`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    HipYaw,
    HipRoll,
    HipPitch,
    Knee,
    Ankle,
}

impl JointKind {
    /// Every kind, in leg order (the order of [`JointKind::index`]).
    pub const ALL: [JointKind; JOINTS_PER_LEG] = [
        JointKind::HipYaw,
        JointKind::HipRoll,
        JointKind::HipPitch,
        JointKind::Knee,
        JointKind::Ankle,
    ];

    /// A short name for tables and command lines: yaw, roll, pitch, knee, ankle.
    pub const fn name(self) -> &'static str {
        match self {
            JointKind::HipYaw => "yaw",
            JointKind::HipRoll => "roll",
            JointKind::HipPitch => "pitch",
            JointKind::Knee => "knee",
            JointKind::Ankle => "ankle",
        }
    }

    /// Position of this kind within a leg (0 = hip yaw … 4 = ankle).
    pub const fn index(self) -> usize {
        match self {
            JointKind::HipYaw => 0,
            JointKind::HipRoll => 1,
            JointKind::HipPitch => 2,
            JointKind::Knee => 3,
            JointKind::Ankle => 4,
        }
    }
}

/// One actuated joint, with the figures of the TinkerV2 (Gewu/Unity) URDF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSpec {
    /// URDF joint name.
    pub name: &'static str,
    pub side: Side,
    pub kind: JointKind,
    /// Lower position limit, rad.
    pub lower: f64,
    /// Upper position limit, rad.
    pub upper: f64,
    /// Peak torque, N·m (URDF `effort`).
    pub effort: f64,
    /// Speed limit, rad/s (URDF `velocity`).
    pub velocity: f64,
    /// Multiplier of the crouch depth `d_0` in the nominal pose (and of the oscillator's swing,
    /// later): hip pitch ∓1, knee ±2, ankle ±1, 0 for yaw and roll. The signs differ between the
    /// legs because the URDF mirrors the pitch axes, so equal *values* would not be a mirror pose.
    pub crouch_gain: f64,
}

impl JointSpec {
    /// Clamps a position into the joint's range.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.lower, self.upper)
    }
}

/// Crouch depth of the nominal pose, rad: the Gewu oscillator's `d_0` (cr = 0.5 rad).
pub const NOMINAL_CROUCH_D0: f64 = 0.5;

/// The joint table, in wire order.
pub const JOINTS: [JointSpec; NUM_JOINTS] = [
    JointSpec {
        name: "J_L0",
        side: Side::Left,
        kind: JointKind::HipYaw,
        lower: -0.7,
        upper: 0.7,
        effort: 12.0,
        velocity: 20.0,
        crouch_gain: 0.0,
    },
    JointSpec {
        name: "J_L1",
        side: Side::Left,
        kind: JointKind::HipRoll,
        lower: -0.38,
        upper: 0.46,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: 0.0,
    },
    JointSpec {
        name: "J_L2",
        side: Side::Left,
        kind: JointKind::HipPitch,
        lower: -1.57,
        upper: 1.57,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: 1.0,
    },
    JointSpec {
        name: "J_L3",
        side: Side::Left,
        kind: JointKind::Knee,
        lower: -2.35,
        upper: 0.0,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: -2.0,
    },
    JointSpec {
        name: "J_L4_ankle",
        side: Side::Left,
        kind: JointKind::Ankle,
        lower: -1.0,
        upper: 1.0,
        effort: 12.0,
        velocity: 20.0,
        crouch_gain: -1.0,
    },
    JointSpec {
        name: "J_R0",
        side: Side::Right,
        kind: JointKind::HipYaw,
        lower: -0.7,
        upper: 0.7,
        effort: 12.0,
        velocity: 20.0,
        crouch_gain: 0.0,
    },
    JointSpec {
        name: "J_R1",
        side: Side::Right,
        kind: JointKind::HipRoll,
        lower: -0.38,
        upper: 0.47,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: 0.0,
    },
    JointSpec {
        name: "J_R2",
        side: Side::Right,
        kind: JointKind::HipPitch,
        lower: -1.57,
        upper: 1.57,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: -1.0,
    },
    JointSpec {
        name: "J_R3",
        side: Side::Right,
        kind: JointKind::Knee,
        lower: 0.0,
        upper: 2.35,
        effort: 20.0,
        velocity: 20.0,
        crouch_gain: 2.0,
    },
    JointSpec {
        name: "J_R4_ankle",
        side: Side::Right,
        kind: JointKind::Ankle,
        lower: -1.0,
        upper: 1.0,
        effort: 12.0,
        velocity: 20.0,
        crouch_gain: 1.0,
    },
];

/// Index of a joint in the table by URDF name.
pub fn joint_index(name: &str) -> Option<usize> {
    JOINTS.iter().position(|j| j.name == name)
}

/// The crouch with depth `d0` (rad): hip pitch ∓d0, knee ±2·d0, ankle ±d0, yaw and roll 0.
/// With the mirrored axes this is a mirror-symmetric pose with flat feet.
pub fn crouch_pose(d0: f64) -> [f64; NUM_JOINTS] {
    let mut q = [0.0; NUM_JOINTS];
    for (qi, j) in q.iter_mut().zip(JOINTS.iter()) {
        *qi = j.crouch_gain * d0;
    }
    q
}

/// The nominal pose: the oscillator at rest, the pose the robot spawns in and servos hold.
pub fn nominal_pose() -> [f64; NUM_JOINTS] {
    crouch_pose(NOMINAL_CROUCH_D0)
}

/// Expands a per-kind table (`[yaw, roll, pitch, knee, ankle]`) to all ten joints.
pub fn per_joint(per_kind: [f64; JOINTS_PER_LEG]) -> [f64; NUM_JOINTS] {
    let mut out = [0.0; NUM_JOINTS];
    for (o, j) in out.iter_mut().zip(JOINTS.iter()) {
        *o = per_kind[j.kind.index()];
    }
    out
}

/// The joint that mirrors joint `i` across the robot's sagittal plane: the same kind on the
/// other leg.
pub const fn mirror_joint(i: usize) -> usize {
    (i + JOINTS_PER_LEG) % NUM_JOINTS
}

/// Per-joint values (positions, velocities, actions) of the left–right mirror image: each leg's
/// values on the other leg, negated. Negated because every axis of the right leg is the
/// reflection of its left partner's with the opposite sense (the URDF mirrors them: roll −x on
/// both legs, pitch +y left and −y right, …), so the mirrored motion is the same angle the
/// other way round; the nominal pose is its own image. Exact for every joint range but the hip
/// roll's: the original URDF gives both rolls [−0.38, 0.46/0.47] rad, so the left roll's
/// mirrored range is [−0.46, 0.38], not the right's — an image within 0.08 rad of those limits
/// is one the robot cannot take.
pub fn mirror_legs<T: Copy + core::ops::Neg<Output = T>>(
    values: &[T; NUM_JOINTS],
) -> [T; NUM_JOINTS] {
    std::array::from_fn(|i| -values[mirror_joint(i)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_is_listed_once_in_leg_order() {
        for (i, kind) in JointKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
        }
        for (i, j) in JOINTS[..JOINTS_PER_LEG].iter().enumerate() {
            assert_eq!(j.kind, JointKind::ALL[i], "{}", j.name);
        }
    }

    #[test]
    fn nominal_pose_is_inside_limits_and_mirrored() {
        let q = nominal_pose();
        for (j, qi) in JOINTS.iter().zip(q) {
            assert!(qi >= j.lower && qi <= j.upper, "{} = {qi}", j.name);
        }
        for k in 0..JOINTS_PER_LEG {
            assert_eq!(
                q[k],
                -q[k + JOINTS_PER_LEG],
                "joint kind {k} is not mirrored"
            );
        }
        assert_eq!(q[3], -1.0);
        assert_eq!(q[8], 1.0);
    }

    #[test]
    fn table_is_consistent() {
        for (i, j) in JOINTS.iter().enumerate() {
            assert_eq!(j.kind.index(), i % JOINTS_PER_LEG);
            assert_eq!(j.side == Side::Left, i < JOINTS_PER_LEG);
            assert!(j.lower < j.upper);
            assert_eq!(joint_index(j.name), Some(i));
        }
        assert_eq!(joint_index("J_X9"), None);
    }

    #[test]
    fn the_mirror_swaps_the_legs_and_keeps_the_nominal_pose() {
        let q = nominal_pose();
        assert_eq!(mirror_legs(&q), q);
        let v: [f64; NUM_JOINTS] = std::array::from_fn(|i| i as f64 + 1.0);
        let m = mirror_legs(&v);
        assert_eq!(m[0], -6.0);
        assert_eq!(m[9], -5.0);
        assert_eq!(mirror_legs(&m), v, "the mirror is its own inverse");
        for (i, j) in JOINTS.iter().enumerate() {
            let o = &JOINTS[mirror_joint(i)];
            assert_eq!(o.kind, j.kind);
            assert_ne!(o.side, j.side);
            // The image of the range [lower, upper] is [-upper, -lower]: the same joint range
            // on the other leg, within the hip roll's 0.08 rad.
            let tol = if j.kind == JointKind::HipRoll {
                0.1
            } else {
                1e-12
            };
            assert!((o.lower + j.upper).abs() <= tol, "{} lower", o.name);
            assert!((o.upper + j.lower).abs() <= tol, "{} upper", o.name);
        }
    }

    #[test]
    fn per_joint_expands_by_kind() {
        let g = per_joint([1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(g, [1.0, 2.0, 3.0, 4.0, 5.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    }
}
