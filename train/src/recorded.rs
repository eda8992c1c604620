//! Starts taken from recorded matches: the robot's pose through the spells down that a match's
//! FRN did not end quickly (`tinker falls FILE.tlog --poses OUT.json`), put back on the field
//! for the fall-recovery network to start from (`frn_check --recorded`).
//!
//! Why: the matches' long spells down came where the training's own starts — lying about a
//! body axis with the crouch jittered, or knocked down in the open — did not put the robot, so
//! the poses the robot was actually stuck in are the starts to test and train on (what they
//! showed: docs/experiments.md "Where a get-up fails", "Where it lay").
//!
//! What a recording cannot give back: velocities (the pose is put down at rest, as every start
//! is), the other robot (it is not placed), and contacts with the wall the pose leaned on (the
//! robot is moved just clear of any wall its limbs would reach into — or, with
//! [`where_it_lay`], dropped onto that wall from just above its top and left to settle there).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tinker_controller::posture::is_fallen_raw;
use tinker_shared::{JOINTS, NUM_JOINTS};
use tinker_sim::soccer::perception::{heading, to_heading_frame};
use tinker_sim::{FieldSpec, Placement, SimWorld};

use crate::recovery_start::Start;

/// One pose from a spell down.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordedStart {
    /// The recording's robot stream it came from.
    pub robot: String,
    /// When the fall began, and when this pose was taken, robot time, s.
    pub fall_t: f64,
    pub t: f64,
    /// The whole spell down, to the hand-over after it, s (`None`: still down where the
    /// recording ends).
    pub down_s: Option<f64>,
    /// Joint positions (encoders), joint-table order, rad.
    pub joints: [f64; NUM_JOINTS],
    /// Torso orientation (IMU), world frame, `[w, x, y, z]`.
    pub orientation: [f64; 4],
    /// Torso origin on the field, from the robot's view of the two goals, m.
    pub xy: [f64; 2],
}

impl RecordedStart {
    /// The pose as a placement: the orientation as the placement's yaw, pitch and roll
    /// (`R = Rz(yaw)·Ry(pitch)·Rx(roll)`, as `place_robot` composes them), the joints clamped to
    /// their limits (an encoder can read a hair past a stop).
    pub fn placement(&self) -> Placement {
        let [w, x, y, z] = self.orientation;
        let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
        let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
        // The ZYX yaw is the heading: where the torso's x axis points on the ground.
        let yaw = heading(self.orientation);
        let mut joints = self.joints;
        for (q, j) in joints.iter_mut().zip(JOINTS.iter()) {
            *q = j.clamp(*q);
        }
        Placement {
            joints,
            xy: self.xy,
            yaw,
            roll,
            pitch,
            clearance: 0.005,
        }
    }

    /// The training start class it falls under, for the per-start assist curriculum: lying
    /// about body x (a side) or y (front or back), whichever way the torso's up axis leans
    /// most; upright enough to stand on its feet counts as a knock-down.
    pub fn class(&self) -> Start {
        let [w, x, y, z] = self.orientation;
        // The torso's up axis (body z) in the world.
        let up = [2.0 * (x * z + w * y), 2.0 * (y * z - w * x)];
        let up_z = 1.0 - 2.0 * (x * x + y * y);
        if up_z > 0.7 {
            return Start::KnockDown;
        }
        // In the heading frame: a lean along the heading is a pitch, across it a roll.
        let [forward, left] = to_heading_frame(heading(self.orientation), up);
        if forward.abs() >= left.abs() {
            Start::LyingPitch(if forward > 0.0 { 1 } else { -1 })
        } else {
            Start::LyingRoll(if left > 0.0 { -1 } else { 1 })
        }
    }
}

/// A starts file that cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordedStartsError {
    #[error("reading {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a list of recorded starts: {source}")]
    Parse {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("{path} holds no starts")]
    Empty { path: PathBuf },
    #[error("{path}, start {index}: {why}")]
    Invalid {
        path: PathBuf,
        index: usize,
        why: String,
    },
}

/// The starts in `path` (a JSON list, as `tinker falls --poses` writes it), each checked: finite,
/// a unit orientation, on the field or within [`BEYOND_THE_WALLS_M`] outside it.
pub fn load_recorded_starts(
    path: &Path,
    field: &FieldSpec,
) -> Result<Vec<RecordedStart>, RecordedStartsError> {
    let text = std::fs::read_to_string(path).map_err(|source| RecordedStartsError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let starts: Vec<RecordedStart> =
        serde_json::from_str(&text).map_err(|source| RecordedStartsError::Parse {
            path: path.to_path_buf(),
            source,
        })?;
    if starts.is_empty() {
        return Err(RecordedStartsError::Empty {
            path: path.to_path_buf(),
        });
    }
    for (index, s) in starts.iter().enumerate() {
        let invalid = |why: String| RecordedStartsError::Invalid {
            path: path.to_path_buf(),
            index,
            why,
        };
        let finite = s
            .joints
            .iter()
            .chain(&s.orientation)
            .chain(&s.xy)
            .all(|v| v.is_finite());
        if !finite {
            return Err(invalid("a value is not finite".into()));
        }
        let norm = s.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-3 {
            return Err(invalid(format!(
                "orientation norm {norm}, not a unit quaternion"
            )));
        }
        // The walls are low: a robot can fall across one, or into a goal.
        if !field.contains(s.xy, -BEYOND_THE_WALLS_M) {
            return Err(invalid(format!(
                "{:?} is more than {BEYOND_THE_WALLS_M} m outside the field",
                s.xy
            )));
        }
    }
    Ok(starts)
}

/// `placement` put down in `world` (robot 0) and, where its limbs would reach into a wall of
/// `field` (a pose that leaned on one), shifted just clear of it, [`WALL_CLEARANCE_M`] away.
/// A pose inside a goal or beyond a wall comes onto the field by that wall the same way. The
/// robot is left placed there; returns the placement used.
pub fn clear_of_the_walls(
    world: &mut SimWorld,
    field: &FieldSpec,
    placement: &Placement,
) -> Placement {
    world.place(placement);
    let [lo, hi] = world.robot_footprint(0);
    let half = [field.length / 2.0, field.width / 2.0];
    let mut xy = placement.xy;
    for axis in 0..2 {
        let limit = half[axis] - WALL_CLEARANCE_M;
        if hi[axis] > limit {
            xy[axis] -= hi[axis] - limit;
        } else if lo[axis] < -limit {
            xy[axis] += -limit - lo[axis];
        }
    }
    if xy == placement.xy {
        return *placement;
    }
    let moved = Placement { xy, ..*placement };
    world.place(&moved);
    moved
}

/// `placement` put down in `world` (robot 0) where it lay: if its limbs would reach past a wall
/// line of `field` (a pose that leaned on or lay across a wall), dropped from just above the
/// wall's top instead of shifted clear, and held in its pose until it has come to rest on the
/// wall and the ground (or slid off it) — the contact [`clear_of_the_walls`] takes away. Returns
/// whether it reached past a wall line (the goal mouths are not told apart: there it is just
/// dropped).
pub fn where_it_lay(world: &mut SimWorld, field: &FieldSpec, placement: &Placement) -> bool {
    world.place(placement);
    let [lo, hi] = world.robot_footprint(0);
    let half = [field.length / 2.0, field.width / 2.0];
    if (0..2).all(|axis| hi[axis] <= half[axis] && lo[axis] >= -half[axis]) {
        return false;
    }
    world.place(&Placement {
        clearance: field.wall_height + WALL_CLEARANCE_M,
        ..*placement
    });
    let mut calm = 0;
    for _ in 0..SETTLE_MAX_STEPS {
        crate::env::step_world(world);
        let v = world.readings().truth.base_linear_velocity;
        let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
        calm = if speed < SETTLED_M_S { calm + 1 } else { 0 };
        if calm >= SETTLED_STEPS {
            break;
        }
    }
    true
}

/// Whether robot 0, as put down, lies fallen by the controller's fall rule (tilt over 25° or
/// torso under 0.22 m): a recorded pose propped up by a wall can stand by that rule once it is
/// put down at rest.
pub fn lies_fallen(world: &SimWorld) -> bool {
    let r = world.readings();
    is_fallen_raw(r.imu.orientation, r.truth.base_position[2])
}

/// A pose dropped onto a wall counts as at rest once its torso has moved slower than this for
/// [`SETTLED_STEPS`] physics steps in a row, m/s; it is held at most [`SETTLE_MAX_STEPS`] (3 s
/// at the default 10 ms step). Why not a fixed time: after 0.5 s a pose dropped on a wall's edge
/// was often still sliding or tipping off it (0.4–2 m/s).
pub const SETTLED_M_S: f64 = 0.05;
pub const SETTLED_STEPS: u32 = 10;
pub const SETTLE_MAX_STEPS: u32 = 300;

/// How far outside the walls a recorded pose may lie, m: the 0.6 m of a goal's depth, or a
/// robot fallen across a 0.25 m wall (seen: torso 0.49 m beyond a side wall).
pub const BEYOND_THE_WALLS_M: f64 = 0.65;

/// How far from a wall a recorded start's limbs are put when they would reach into it, m.
pub const WALL_CLEARANCE_M: f64 = 0.01;

#[cfg(test)]
mod tests {
    use super::*;

    /// `[w, x, y, z]` of `Rz(yaw)·Ry(pitch)·Rx(roll)`.
    fn zyx(yaw: f64, pitch: f64, roll: f64) -> [f64; 4] {
        let (sy, cy) = (yaw / 2.0).sin_cos();
        let (sp, cp) = (pitch / 2.0).sin_cos();
        let (sr, cr) = (roll / 2.0).sin_cos();
        [
            cy * cp * cr + sy * sp * sr,
            cy * cp * sr - sy * sp * cr,
            cy * sp * cr + sy * cp * sr,
            sy * cp * cr - cy * sp * sr,
        ]
    }

    fn start(orientation: [f64; 4]) -> RecordedStart {
        RecordedStart {
            robot: "r-0".into(),
            fall_t: 1.0,
            t: 4.0,
            down_s: Some(6.0),
            joints: tinker_shared::joints::nominal_pose(),
            orientation,
            xy: [0.5, -0.5],
        }
    }

    #[test]
    fn a_placement_has_the_recorded_orientation() {
        // Near the lying poses (pitch ±90°, where yaw and roll blur) and away from them.
        for (yaw, pitch, roll) in [
            (0.3, 0.2, 1.4),
            (-2.0, 1.5, 0.1),
            (1.0, -1.55, -0.7),
            (3.0, 0.0, -1.6),
            (-0.4, std::f64::consts::FRAC_PI_2 - 1e-5, 2.0),
        ] {
            let q = zyx(yaw, pitch, roll);
            let p = start(q).placement();
            let back = zyx(p.yaw, p.pitch, p.roll);
            let dot: f64 = q.iter().zip(&back).map(|(a, b)| a * b).sum();
            assert!(
                dot.abs() > 1.0 - 1e-9,
                "({yaw}, {pitch}, {roll}) came back as ({}, {}, {}): dot {dot}",
                p.yaw,
                p.pitch,
                p.roll
            );
        }
    }

    #[test]
    fn a_pose_falls_under_the_start_it_lies_like() {
        use std::f64::consts::FRAC_PI_2;
        // The training's own lying starts, at any heading, are told apart as drawn.
        for yaw in [-2.5, 0.0, 1.2] {
            for sign in [1.0, -1.0] {
                let side = start(zyx(yaw, 0.0, sign * FRAC_PI_2)).class();
                assert_eq!(side, Start::LyingRoll(sign as i8), "roll {sign}, yaw {yaw}");
                let front = start(zyx(yaw, sign * 1.3, 0.0)).class();
                assert_eq!(
                    front,
                    Start::LyingPitch(sign as i8),
                    "pitch {sign}, yaw {yaw}"
                );
            }
            assert_eq!(start(zyx(yaw, 0.2, 0.1)).class(), Start::KnockDown);
        }
    }

    #[test]
    fn a_bad_starts_file_is_refused_with_what_is_wrong() {
        let dir = std::env::temp_dir().join(format!("tinker-recorded-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let field = FieldSpec::default();
        let write = |name: &str, starts: &[RecordedStart]| {
            let path = dir.join(name);
            std::fs::write(&path, serde_json::to_string(starts).unwrap()).unwrap();
            path
        };
        let good = start(zyx(0.0, 0.0, 1.5));
        let path = write("good.json", std::slice::from_ref(&good));
        assert_eq!(
            load_recorded_starts(&path, &field).unwrap(),
            vec![good.clone()]
        );
        let path = write("empty.json", &[]);
        assert!(matches!(
            load_recorded_starts(&path, &field),
            Err(RecordedStartsError::Empty { .. })
        ));
        let outside = RecordedStart {
            xy: [0.0, 2.7],
            ..good.clone()
        };
        let path = write("outside.json", &[good.clone(), outside]);
        let e = load_recorded_starts(&path, &field).unwrap_err();
        assert!(
            matches!(e, RecordedStartsError::Invalid { index: 1, .. }),
            "{e}"
        );
        let skewed = RecordedStart {
            orientation: [1.0, 1.0, 0.0, 0.0],
            ..good
        };
        let path = write("skewed.json", &[skewed]);
        let e = load_recorded_starts(&path, &field).unwrap_err();
        assert!(e.to_string().contains("unit quaternion"), "{e}");
        let path = dir.join("junk.json");
        std::fs::write(&path, "{not json").unwrap();
        assert!(matches!(
            load_recorded_starts(&path, &field),
            Err(RecordedStartsError::Parse { .. })
        ));
        std::fs::remove_dir_all(&dir).ok();
    }
}
