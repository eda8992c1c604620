//! A robot started in the strip by a wall stands clear of it: placed at the strip's inner edge
//! at any heading, the first physics steps do not push it out of the wall.

mod common;

use tinker_sim::{FieldSpec, Placement};
use tinker_train::starts::WALL_STRIP_M;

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
