//! A second robot on the field for part of the BSKN episodes: the runtime stack (walk
//! oscillator, posture FSM, BSKN ↔ FRN with the blend) driven by frozen policies, attacking the
//! other goal. In a match the learner is bumped, blocked and pushed by such a robot; without one
//! in training those states are never seen (issue 7: "an opponent robot present in part of the
//! episodes").

use crate::frozen::FrozenPolicy;
use rand_chacha::ChaCha8Rng;
use tinker_controller::plan::PlanConfig;
use tinker_controller::{Controller, TickConfig};
use tinker_sim::soccer::field::ground_distance;
use tinker_sim::{FieldSpec, Placement, SimWorld};

use crate::env::control_robot;
use crate::starts::random_robot;

/// The opponent's scene index.
pub const OPPONENT: usize = 1;
/// Least distance of the opponent's start from the learner's and from the ball, m: apart
/// enough that an episode does not begin in a collision.
const START_CLEARANCE: f64 = 0.8;

/// A run's opponents: the frozen policies and the tick they play under, in the first `envs`
/// environments.
#[derive(Clone)]
pub struct Opponents {
    /// How many environments (the first ones) have an opponent.
    pub envs: usize,
    policies: Option<(FrozenPolicy, FrozenPolicy)>,
    config: TickConfig,
    plan: Option<PlanConfig>,
}

impl Opponents {
    /// The opponents of `envs` environments (none without `policies`), playing on `config`
    /// with `plan` in front of their BSKN.
    pub fn new(
        envs: usize,
        policies: Option<(FrozenPolicy, FrozenPolicy)>,
        config: TickConfig,
        plan: Option<PlanConfig>,
    ) -> Self {
        Self {
            envs: if policies.is_some() { envs } else { 0 },
            policies,
            config,
            plan,
        }
    }

    /// Environment `i`'s opponent, if it has one.
    pub fn for_env(&self, i: usize) -> Option<Opponent> {
        let (bskn, frn) = self.policies.as_ref().filter(|_| i < self.envs)?;
        Some(Opponent::new(
            bskn.clone(),
            frn.clone(),
            self.config.clone(),
            self.plan,
        ))
    }
}

/// The frozen opponent: its policies and a controller of its own, ticked before each physics
/// step on the readings of robot [`OPPONENT`].
pub struct Opponent {
    bskn: FrozenPolicy,
    frn: FrozenPolicy,
    config: TickConfig,
    controller: Controller,
    tick: u64,
}

impl Opponent {
    /// The opponent with the runtime's tick (`config`: `TickConfig::walking()`, with the
    /// learner's rise rule) as training runs it (`env::as_trained`), with `plan` in front of
    /// its BSKN.
    pub fn new(
        bskn: FrozenPolicy,
        frn: FrozenPolicy,
        config: TickConfig,
        plan: Option<PlanConfig>,
    ) -> Self {
        let config = TickConfig {
            plan,
            ..crate::env::as_trained(config)
        };
        let controller = fresh_controller(&bskn, &frn, &config);
        Self {
            config,
            bskn,
            frn,
            controller,
            tick: 0,
        }
    }

    /// Places the opponent standing at a random pose clear of the ball and of the learner, and
    /// gives it a fresh controller (posture FSM, filter and blend start over).
    pub fn reset(
        &mut self,
        world: &mut SimWorld,
        field: &FieldSpec,
        rng: &mut ChaCha8Rng,
        ball: [f64; 2],
        learner: [f64; 2],
    ) {
        let mut placement: Placement = random_robot(field, rng, ball, START_CLEARANCE);
        for _ in 0..100 {
            if ground_distance(placement.xy, learner) >= START_CLEARANCE {
                break;
            }
            placement = random_robot(field, rng, ball, START_CLEARANCE);
        }
        world.place_robot(OPPONENT, &placement);
        self.controller = fresh_controller(&self.bskn, &self.frn, &self.config);
        self.tick = 0;
    }

    /// One control period of the opponent: its tick on its own readings, its commands to its
    /// servos (the physics step is the environment's).
    pub fn control(&mut self, world: &mut SimWorld) {
        self.tick += 1;
        control_robot(&mut self.controller, world, OPPONENT, self.tick);
    }
}

fn fresh_controller(bskn: &FrozenPolicy, frn: &FrozenPolicy, config: &TickConfig) -> Controller {
    Controller::new(
        config.clone(),
        Box::new(bskn.clone()),
        Box::new(frn.clone()),
    )
}
