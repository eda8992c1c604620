//! What the ball in a goal is worth to the BSKN task: the attacked goal pays the goal weight and
//! ends the episode in success; the defended one ends it in failure at the own-goal price (0
//! unless set, as the shipped run).

mod common;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tinker_sim::{FieldSpec, GoalSide};
use tinker_train::bskn::{BsknTask, BsknWeights};
use tinker_train::env::{Outcome, Task};

/// The step reward and outcome with the ball at rest deep inside the goal on `side`.
fn ball_in(side: GoalSide, weights: BsknWeights) -> (f32, Outcome) {
    let field = FieldSpec::default();
    let mut world = common::field_world(field);
    let mut task = BsknTask::new(field);
    task.weights = weights;
    task.reset(&mut world, &mut ChaCha8Rng::seed_from_u64(1));
    let x = side.sign() * (field.length / 2.0 + 0.3);
    world.place_ball([x, 0.0], [0.0, 0.0]);
    assert_eq!(
        field.goal_containing(world.ball().unwrap().position),
        Some(side)
    );
    task.reward(&world, &[0.0; 10])
}

#[test]
fn a_goal_pays_and_an_own_goal_costs_its_price() {
    let attacked = GoalSide::attacked_by(0);
    let defended = GoalSide::attacked_by(1);
    let shipped = BsknWeights::default();
    assert_eq!(ball_in(attacked, shipped), (50.0, Outcome::Success));
    assert_eq!(ball_in(defended, shipped), (0.0, Outcome::Failure));
    let priced = BsknWeights {
        own_goal: 40.0,
        ..shipped
    };
    assert_eq!(ball_in(defended, priced), (-40.0, Outcome::Failure));
    assert_eq!(ball_in(attacked, priced), (50.0, Outcome::Success));
}
