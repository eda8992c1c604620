//! A robot started in the strip by a wall stands clear of it: placed at the strip's inner edge
//! at any heading, the first physics steps do not push it out of the wall. The FRN's starts
//! against a wall lie or stand right by one, inside the field.

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tinker_sim::{FieldSpec, Placement};
use tinker_train::frn::lying;
use tinker_train::recorded::{SETTLED_M_S, WALL_CLEARANCE_M, clear_of_the_walls, where_it_lay};
use tinker_train::starts::{AGAINST_WALL_GAP_M, WALL_STRIP_M, against_a_wall};

/// How far the base slides in the first 0.1 s after a standing placement `gap` m from the
/// north wall, facing `yaw`, m.
fn start_shift(gap: f64, yaw: f64) -> f64 {
    let field = FieldSpec::default();
    let mut world = common::field_world(field);
    // The ball out of the way, in the far corner.
    world.place_ball(
        [-field.length / 2.0 + 0.2, -field.width / 2.0 + 0.2],
        [0.0, 0.0],
    );
    let xy = [0.0, field.width / 2.0 - gap];
    world.place(&Placement {
        xy,
        yaw,
        ..Placement::default()
    });
    world.hold_pose(&tinker_shared::joints::nominal_pose());
    let steps = (0.1 / world.config().physics.dt).round() as usize;
    for _ in 0..steps {
        world.step();
    }
    let p = world.readings().truth.base_position;
    ((p[0] - xy[0]).powi(2) + (p[1] - xy[1]).powi(2)).sqrt()
}

#[test]
fn a_start_at_the_strips_inner_edge_is_clear_of_the_wall() {
    let open = start_shift(1.0, 0.0);
    for k in 0..16 {
        let yaw = -std::f64::consts::PI + k as f64 * std::f64::consts::PI / 8.0;
        let shift = start_shift(WALL_STRIP_M.start, yaw);
        eprintln!("yaw {yaw:.2}: {shift:.4} m (open field {open:.4})");
        assert!(
            shift < open + 0.01,
            "facing {yaw:.2} rad, {:.2} m from the wall the base slid {shift:.3} m (in the open {open:.3})",
            WALL_STRIP_M.start
        );
    }
}

/// Gaps between the robot's ground box and the four walls, m (+x, −x, +y, −y).
fn wall_gaps(field: &FieldSpec, [lo, hi]: [[f64; 2]; 2]) -> [f64; 4] {
    let (hx, hy) = (field.length / 2.0, field.width / 2.0);
    [hx - hi[0], lo[0] + hx, hy - hi[1], lo[1] + hy]
}

#[test]
fn starts_against_a_wall_lie_by_one_and_inside_the_field() {
    let field = FieldSpec::default();
    let mut world = common::field_world(field);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for k in 0..60 {
        let yaw = rand::Rng::random_range(&mut rng, -std::f64::consts::PI..std::f64::consts::PI);
        let drawn = if k % 3 == 0 {
            Placement {
                yaw,
                ..Placement::default()
            }
        } else {
            lying(&mut rng, [0.0; 2], yaw).0
        };
        let placed = against_a_wall(&mut world, &field, &mut rng, &drawn);
        assert_eq!(
            (placed.yaw, placed.roll, placed.pitch),
            (drawn.yaw, drawn.roll, drawn.pitch)
        );
        let gaps = wall_gaps(&field, world.robot_footprint(0));
        let nearest = gaps.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            AGAINST_WALL_GAP_M.contains(&nearest)
                || (nearest - AGAINST_WALL_GAP_M.end).abs() < 1e-6,
            "start {k}: {nearest:.3} m from the nearest wall, gaps {gaps:?}"
        );
        assert!(
            gaps.iter().all(|g| *g >= AGAINST_WALL_GAP_M.start - 1e-6),
            "start {k}: reaches into a wall, gaps {gaps:?}"
        );
    }
}

#[test]
fn a_recorded_pose_reaching_into_a_wall_is_moved_just_clear_of_it() {
    let field = FieldSpec::default();
    let mut world = common::field_world(field);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (hx, hy) = (field.length / 2.0, field.width / 2.0);
    for (k, xy) in [[hx - 0.05, 0.3], [-hx + 0.02, -hy + 0.02], [0.2, hy - 0.1]]
        .into_iter()
        .enumerate()
    {
        let yaw = k as f64 * 1.1;
        let drawn = Placement {
            xy,
            ..lying(&mut rng, xy, yaw).0
        };
        let placed = clear_of_the_walls(&mut world, &field, &drawn);
        let gaps = wall_gaps(&field, world.robot_footprint(0));
        assert!(
            gaps.iter().all(|g| *g >= WALL_CLEARANCE_M - 1e-6),
            "{xy:?} → {:?}: gaps {gaps:?}",
            placed.xy
        );
        assert!(
            gaps.iter().any(|g| (*g - WALL_CLEARANCE_M).abs() < 1e-6),
            "moved further than needed: gaps {gaps:?}"
        );
    }
    // In the open it stays where it was.
    let open = lying(&mut rng, [0.5, 0.5], 0.3).0;
    assert_eq!(clear_of_the_walls(&mut world, &field, &open), open);
}

#[test]
fn a_recorded_pose_left_where_it_lay_rests_on_the_wall_it_reached_past() {
    let field = FieldSpec::default();
    let mut world = common::field_world(field);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let hy = field.width / 2.0;
    // Lying with its limbs across the north wall, the torso 10 cm inside, at eight headings:
    // each dropped onto the wall from above its top (not moved clear) and held until at rest,
    // on the wall or slid off it, where it fell.
    let mut across = 0;
    for k in 0..8 {
        let xy = [0.2, hy - 0.1];
        let drawn = Placement {
            xy,
            ..lying(&mut rng, xy, k as f64 * 0.8).0
        };
        assert!(where_it_lay(&mut world, &field, &drawn), "heading {k}");
        let truth = world.readings().truth;
        let speed = truth
            .base_linear_velocity
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        assert!(speed < SETTLED_M_S, "heading {k}: {speed} m/s at the start");
        let [x, y, _] = truth.base_position;
        assert!(
            (x - xy[0]).hypot(y - xy[1]) < 0.5,
            "heading {k}: {xy:?} → {:?}",
            [x, y]
        );
        across += (world.robot_footprint(0)[1][1] > hy) as usize;
    }
    assert!(
        across >= 2,
        "only {across} of 8 came to rest across the wall"
    );
    // In the open it is only put down, as `world.place` puts it.
    let open = lying(&mut rng, [0.5, 0.5], 0.3).0;
    let before = world.steps();
    assert!(!where_it_lay(&mut world, &field, &open));
    assert_eq!(world.steps(), before, "no settling steps in the open");
}
