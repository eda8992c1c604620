//! The soccer scene: the ball rolls, slows, stays inside the walls, goes into a goal, and every
//! robot's exteroception agrees with the truth.

mod common;

use tinker_sim::{FieldSpec, GoalSide, Placement, Scene, SimConfig, SimWorld};

fn field_world(robots: Vec<Placement>) -> SimWorld {
    SimWorld::build(
        &common::model(),
        &SimConfig::default(),
        &Scene {
            robots,
            field: Some(FieldSpec::default()),
        },
    )
    .expect("the soccer scene builds")
}

fn far_robot() -> Placement {
    // Out of the ball's way: near the north-west corner.
    Placement {
        xy: [-2.5, 1.5],
        ..Placement::default()
    }
}

fn roll(world: &mut SimWorld, seconds: f64) {
    for _ in 0..(seconds / world.config().physics.dt) as usize {
        world.step();
    }
}

#[test]
fn a_kicked_ball_rolls_slows_and_stops() {
    let mut w = field_world(vec![far_robot()]);
    w.place_ball([-1.0, -1.0], [1.0, 0.0]);
    roll(&mut w, 1.0);
    let b = w.ball().unwrap();
    let moved = b.position[0] + 1.0;
    assert!(moved > 0.5 && moved < 1.0, "rolled {moved:.2} m in 1 s");
    assert!((b.position[2] - 0.07).abs() < 0.01, "stays on the ground");
    roll(&mut w, 15.0);
    let b = w.ball().unwrap();
    assert!(
        b.velocity[0].hypot(b.velocity[1]) < 0.05,
        "{:?}",
        b.velocity
    );
    let total = b.position[0] + 1.0;
    eprintln!("a 1 m/s ball rolled {total:.2} m");
    assert!(total > 1.5 && total < 4.0, "rolled {total:.2} m in all");
}

#[test]
fn the_walls_keep_the_ball_in_and_the_goal_takes_it() {
    let spec = FieldSpec::default();
    // Toward the side wall: it bounces back and stays inside.
    let mut w = field_world(vec![far_robot()]);
    w.place_ball([1.0, 1.0], [0.0, 3.0]);
    roll(&mut w, 3.0);
    let b = w.ball().unwrap();
    assert!(spec.contains([b.position[0], b.position[1]], 0.0), "{b:?}");
    assert!(b.position[1] < 1.95, "bounced back from the wall");
    // Into the east goal: scored, and stopped by the goal's back wall.
    w.place_ball([2.0, 0.2], [2.0, 0.0]);
    let mut scored = None;
    for _ in 0..300 {
        w.step();
        scored = scored.or(spec.goal_containing(w.ball().unwrap().position));
    }
    assert_eq!(scored, Some(GoalSide::East));
    let x = w.ball().unwrap().position[0];
    assert!(x > 3.0 && x < 3.6, "inside the goal box at {x:.2}");
}

#[test]
fn exteroception_matches_the_truth_for_both_robots() {
    let east_facing = Placement {
        xy: [-1.0, 0.0],
        ..Placement::default()
    };
    let west_facing = Placement {
        xy: [1.0, 0.0],
        yaw: std::f64::consts::PI,
        ..Placement::default()
    };
    let mut w = field_world(vec![east_facing, west_facing]);
    w.place_ball([0.0, 0.5], [0.0, 0.0]);
    let e0 = w.robot(0).readings().extero;
    let e1 = w.robot(1).readings().extero;
    assert!(e0.ball_valid && e0.opponent_valid && e1.opponent_valid);
    // Robot 0 at (-1, 0) facing +x: ball 1 m ahead, 0.5 m left; its target 4 m ahead.
    assert!((e0.ball_position[0] - 1.0).abs() < 0.02 && (e0.ball_position[1] - 0.5).abs() < 0.02);
    assert!((e0.target_goal[0] - 4.0).abs() < 0.02);
    assert!((e0.opponent_position[0] - 2.0).abs() < 0.02);
    // Robot 1 at (1, 0) facing −x: ball 1 m ahead, 0.5 m to its right; its target (west) 4 m ahead.
    assert!((e1.ball_position[0] - 1.0).abs() < 0.02 && (e1.ball_position[1] + 0.5).abs() < 0.02);
    assert!((e1.target_goal[0] - 4.0).abs() < 0.02);
    assert!((e1.own_goal[0] + 2.0).abs() < 0.02);
    // The wire carries it.
    let s = tinker_sim::process::bridge::state_from_readings(w.robot(1).readings(), 1, 0);
    assert_ne!(
        s.flags & tinker_shared::messages::state_flags::BALL_VALID,
        0
    );
    assert_eq!(s.target_goal, e1.target_goal);
}

#[test]
fn a_scene_holds_one_or_two_robots() {
    let r = SimWorld::build(
        &common::model(),
        &SimConfig::default(),
        &Scene {
            robots: vec![],
            field: None,
        },
    );
    assert!(matches!(r, Err(tinker_sim::SimError::Scene(_))));
}

/// A robot standing off the field (over the low wall) is put back inside by the wall it crossed
/// and counted; a fallen one there is left to its FRN.
#[test]
fn the_referee_puts_a_robot_standing_off_the_field_back_inside() {
    use tinker_shared::messages::{WirePolicy, WirePosture};
    use tinker_sim::process::SceneHook;
    use tinker_sim::soccer::match_hook::MatchHook;
    use tinker_sim::soccer::referee::{MatchRules, PUT_BACK_INSET_M};
    let field = FieldSpec::default();
    let outside = Placement {
        xy: [0.8, field.width / 2.0 + 0.5],
        ..Placement::default()
    };
    let mut world = field_world(vec![outside, far_robot()]);
    let mut hook = MatchHook::new(field, MatchRules::default(), 2);
    // Fallen out there: left alone.
    hook.controller_said(0, WirePosture::Fallen as u32, WirePolicy::Frn as u32, 0.0);
    world.step();
    hook.after_step(&mut world);
    assert_eq!(hook.put_back, vec![0, 0]);
    // Standing out there: put back, 0.4 m inside the wall it crossed.
    hook.controller_said(
        0,
        WirePosture::Standing as u32,
        WirePolicy::Bskn as u32,
        0.01,
    );
    hook.controller_said(
        0,
        WirePosture::Standing as u32,
        WirePolicy::Bskn as u32,
        1.5,
    );
    world.step();
    hook.after_step(&mut world);
    assert_eq!(hook.put_back, vec![1, 0]);
    let p = world.robot(0).readings().truth.base_position;
    assert!((p[0] - 0.8).abs() < 1e-3, "{p:?}");
    assert!(
        (p[1] - (field.width / 2.0 - PUT_BACK_INSET_M)).abs() < 1e-3,
        "{p:?}"
    );
    // The robot on the field is not moved.
    world.step();
    hook.after_step(&mut world);
    assert_eq!(hook.put_back, vec![1, 0]);
}

#[test]
fn a_ball_rolled_into_a_robot_is_touched_by_that_robot_only() {
    let mut w = field_world(vec![
        Placement {
            xy: [0.0, 0.0],
            ..Placement::default()
        },
        far_robot(),
    ]);
    w.hold_pose(&tinker_shared::joints::nominal_pose());
    // Rolling at robot 0's left shin from 0.6 m in front of it.
    w.place_ball([0.6, 0.1], [-1.5, 0.0]);
    let mut touched = [false; 2];
    for _ in 0..100 {
        w.step();
        for (i, t) in w.ball_touched_by().into_iter().enumerate() {
            touched[i] |= t;
        }
    }
    assert_eq!(touched, [true, false]);
    assert!(
        w.ball().unwrap().position[0] > 0.1,
        "stopped by the shin, not rolled through"
    );
    // Without a field nothing is touched.
    let mut open = SimWorld::new(&common::model(), &SimConfig::default()).unwrap();
    open.step();
    assert_eq!(open.ball_touched_by(), [false, false]);
}
