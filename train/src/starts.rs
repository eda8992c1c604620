//! Where the BSKN's episodes start: the ball (anywhere, or near a corner, the corners weighted
//! toward one end if asked) and the standing robot (anywhere 0.4 m in, or in the strip by a
//! wall). The corner scenario (`tinker eval corners`) and the training opponent draw from here
//! too, so a trial and a training episode start alike; and the FRN's starts against a wall.

use std::f64::consts::PI;

use rand::Rng;
use tinker_sim::soccer::field::{CORNERS, ground_distance};
use tinker_sim::{FieldSpec, GoalSide, Placement, SimWorld};

/// A ball within 0.3 m of corner `sign` (one of [`CORNERS`]): its centre 3 cm clear of both
/// walls up to 0.3 m in from each.
pub fn corner_ball(field: &FieldSpec, rng: &mut impl Rng, sign: [f64; 2]) -> [f64; 2] {
    let r = field.ball_radius;
    let mut inset = || rng.random_range(r + 0.03..0.3);
    let (ix, iy) = (inset(), inset());
    [
        sign[0] * (field.length / 2.0 - ix),
        sign[1] * (field.width / 2.0 - iy),
    ]
}

/// The ball's start: near a random corner or anywhere inside.
pub fn random_ball(field: &FieldSpec, rng: &mut impl Rng, corner: bool) -> [f64; 2] {
    let r = field.ball_radius;
    if corner {
        let (_, sign) = CORNERS[rng.random_range(0..CORNERS.len())];
        corner_ball(field, rng, sign)
    } else {
        let m = r + 0.05;
        [
            rng.random_range(-(field.length / 2.0 - m)..field.length / 2.0 - m),
            rng.random_range(-(field.width / 2.0 - m)..field.width / 2.0 - m),
        ]
    }
}

/// A ball near a corner by robot 0's attacked goal with probability `attacked_share`, else by
/// its own goal (either corner of that end alike).
pub fn weighted_corner_ball(
    field: &FieldSpec,
    rng: &mut impl Rng,
    attacked_share: f64,
) -> [f64; 2] {
    let attacked_x = field.goal_centre(GoalSide::attacked_by(0))[0].signum();
    let by_attacked = rng.random_bool(attacked_share);
    let which = rng.random_range(0..2);
    let sign = CORNERS
        .iter()
        .map(|(_, sign)| *sign)
        .filter(|sign| (sign[0] == attacked_x) == by_attacked)
        .nth(which)
        .expect("two corners at each end");
    corner_ball(field, rng, sign)
}

/// The open field's margin: how near a wall a robot starts in general, m.
pub const OPEN_MARGIN_M: f64 = 0.4;

/// The strip by a wall where `robot_by_a_wall` starts a robot: its base this far from the
/// wall, m. Not nearer than 0.2 m: the feet reach 0.15 m to the side and the base box's
/// half-diagonal is 0.18 m, so nearer some headings would start inside the wall
/// (`tests/starts.rs`).
pub const WALL_STRIP_M: std::ops::Range<f64> = 0.2..OPEN_MARGIN_M;

/// A standing robot at a random point of the field (`OPEN_MARGIN_M` from the walls) and
/// heading, at least `min_distance` from `ball`, joints jittered ±0.05 rad around the crouch.
pub fn random_robot(
    field: &FieldSpec,
    rng: &mut impl Rng,
    ball: [f64; 2],
    min_distance: f64,
) -> Placement {
    let m = OPEN_MARGIN_M;
    let (hx, hy) = (field.length / 2.0 - m, field.width / 2.0 - m);
    let xy = away_from(ball, min_distance, rng, |rng| {
        [rng.random_range(-hx..hx), rng.random_range(-hy..hy)]
    });
    standing(rng, xy)
}

/// A standing robot in the strip `WALL_STRIP_M` from one of the four walls (and as far from
/// the walls beside it), at a random heading, at least `min_distance` from `ball`.
pub fn robot_by_a_wall(
    field: &FieldSpec,
    rng: &mut impl Rng,
    ball: [f64; 2],
    min_distance: f64,
) -> Placement {
    let (hx, hy) = (field.length / 2.0, field.width / 2.0);
    let inner = WALL_STRIP_M.start;
    let xy = away_from(ball, min_distance, rng, |rng| {
        let d = rng.random_range(WALL_STRIP_M);
        let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        if rng.random_bool(0.5) {
            [side * (hx - d), rng.random_range(-(hy - inner)..hy - inner)]
        } else {
            [rng.random_range(-(hx - inner)..hx - inner), side * (hy - d)]
        }
    });
    standing(rng, xy)
}

/// A point from `draw` at least `min_distance` from `ball` (the last of 100 draws if none is).
fn away_from<R: Rng>(
    ball: [f64; 2],
    min_distance: f64,
    rng: &mut R,
    mut draw: impl FnMut(&mut R) -> [f64; 2],
) -> [f64; 2] {
    let mut xy = draw(rng);
    for _ in 1..100 {
        if ground_distance(xy, ball) >= min_distance {
            break;
        }
        xy = draw(rng);
    }
    xy
}

/// How far a start [`against_a_wall`] leaves the robot's ground box from the wall, m: touching
/// (1 cm: a placement must not start inside it) to 0.15 m, within reach of a flailing limb.
pub const AGAINST_WALL_GAP_M: std::ops::Range<f64> = 0.01..0.15;

/// `placement` moved against a wall of `field`, in `world` (robot 0): its pose kept, its torso
/// shifted so that the box its limbs cover on the ground is [`AGAINST_WALL_GAP_M`] from one of
/// the four walls (each alike) and anywhere along it, clear of the walls beside it — where 17
/// of the 18 long spells down in the matches began (docs/experiments.md "The get-up retry"). The
/// robot is left placed there. A goal mouth counts as wall: a robot there lies on the goal line.
pub fn against_a_wall(
    world: &mut SimWorld,
    field: &FieldSpec,
    rng: &mut impl Rng,
    placement: &Placement,
) -> Placement {
    world.place(placement);
    let [lo, hi] = world.robot_footprint(0);
    // The box's reach from the torso origin, per axis.
    let (below, above) = (
        [placement.xy[0] - lo[0], placement.xy[1] - lo[1]],
        [hi[0] - placement.xy[0], hi[1] - placement.xy[1]],
    );
    let half = [field.length / 2.0, field.width / 2.0];
    let along_margin = AGAINST_WALL_GAP_M.start;
    let across = rng.random_range(0..2);
    let side = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let gap = rng.random_range(AGAINST_WALL_GAP_M);
    let mut xy = [0.0; 2];
    xy[across] = if side > 0.0 {
        half[across] - gap - above[across]
    } else {
        -half[across] + gap + below[across]
    };
    let along = 1 - across;
    let (from, to) = (
        -half[along] + along_margin + below[along],
        half[along] - along_margin - above[along],
    );
    xy[along] = if from < to {
        rng.random_range(from..to)
    } else {
        0.0
    };
    let moved = Placement { xy, ..*placement };
    world.place(&moved);
    moved
}

/// Standing at `xy` at a random heading, joints jittered ±0.05 rad around the crouch.
fn standing(rng: &mut impl Rng, xy: [f64; 2]) -> Placement {
    let mut joints = tinker_shared::joints::nominal_pose();
    for (q, j) in joints.iter_mut().zip(tinker_shared::JOINTS.iter()) {
        *q = j.clamp(*q + rng.random_range(-0.05..0.05));
    }
    Placement {
        joints,
        xy,
        yaw: rng.random_range(-PI..PI),
        ..Placement::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn wall_starts_stand_in_the_strip_by_a_wall() {
        let field = FieldSpec::default();
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        for _ in 0..400 {
            let ball = random_ball(&field, &mut rng, false);
            let p = robot_by_a_wall(&field, &mut rng, ball, 0.5);
            let gap_x = field.length / 2.0 - p.xy[0].abs();
            let gap_y = field.width / 2.0 - p.xy[1].abs();
            let nearest = gap_x.min(gap_y);
            assert!(
                WALL_STRIP_M.contains(&nearest),
                "{:?}: {nearest} m from a wall",
                p.xy
            );
            assert!(
                gap_x >= WALL_STRIP_M.start && gap_y >= WALL_STRIP_M.start,
                "{:?}",
                p.xy
            );
            assert!(p.yaw.is_finite() && p.joints.iter().all(|q| q.is_finite()));
        }
    }

    #[test]
    fn corner_starts_can_favour_the_attacked_end() {
        let field = FieldSpec::default();
        let attacked_x = field.goal_centre(GoalSide::attacked_by(0))[0];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let by_attacked = |rng: &mut ChaCha8Rng, share| {
            (0..400)
                .filter(|_| {
                    let b = weighted_corner_ball(&field, rng, share);
                    assert!(
                        b[0].abs() > field.length / 2.0 - 0.3
                            && b[1].abs() > field.width / 2.0 - 0.3
                    );
                    b[0].signum() == attacked_x.signum()
                })
                .count()
        };
        assert_eq!(by_attacked(&mut rng, 1.0), 400);
        assert_eq!(by_attacked(&mut rng, 0.0), 0);
        let n = by_attacked(&mut rng, 0.75);
        assert!((260..340).contains(&n), "{n} of 400 at 0.75");
    }
}
