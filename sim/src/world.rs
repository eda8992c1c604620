//! The simulated world: a ground plane, one or two Tinkers as multibodies with their hardware
//! (`hardware.rs`), and on a soccer field the walls, goals and ball (`field.rs`) with what each
//! robot's perception would see of them (`perception.rs`). One `step` is one physics step of
//! `config.physics.dt`.
//!
//! Stepping allocates nothing and is deterministic: the same model, config, seed and sequence of
//! calls give a bit-identical trajectory (rapier is locally deterministic, the noise is seeded).

use rapier3d::prelude::*;
use tinker_shared::NUM_JOINTS;

use crate::config::SimConfig;
use crate::error::{CommandError, SimError};
use crate::robot::hardware::{RobotHardware, arr3, vec3};
use crate::robot::model::RobotModel;
use crate::robot::sensors::SensorReadings;
use crate::robot::servo::{ServoCommand, ServoMode};
use crate::robot::{self, Placement, SCENE_GROUP};
use crate::soccer::field::{self, FieldSpec};
use crate::soccer::perception::{self, BallTruth};

/// Half extent of the square ground plane, m (a slab, top face at z = 0).
const GROUND_HALF_EXTENT: Real = 50.0;
const GROUND_THICKNESS: Real = 0.5;

/// What to build: how many robots where, and whether on a soccer field.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// One placement per robot (robot 0 first; at most two play).
    pub robots: Vec<Placement>,
    /// The soccer field with its ball; `None` is flat open ground.
    pub field: Option<FieldSpec>,
}

impl Default for Scene {
    /// One robot standing at the origin on flat ground.
    fn default() -> Self {
        Self {
            robots: vec![Placement::default()],
            field: None,
        }
    }
}

/// Most robots one scene holds (1v1).
pub const MAX_ROBOTS: usize = 2;

/// The simulated hardware: a ground plane, one or two Tinkers as multibodies with their servos
/// and sensors, and on a field the walls, goals and ball.
///
/// The single-robot methods (`readings`, `set_commands`, `push`…) address robot 0, which is all
/// the standalone scenes have; [`SimWorld::robot`] and [`SimWorld::robot_mut`] reach any robot.
pub struct SimWorld {
    physics: PhysicsWorld,
    robots: Vec<RobotHardware>,
    field: Option<(FieldSpec, RigidBodyHandle)>,
    config: SimConfig,
    steps: u64,
}

impl SimWorld {
    /// Builds the world with the robot standing in the nominal crouch, servos holding it.
    pub fn new(model: &RobotModel, config: &SimConfig) -> Result<Self, SimError> {
        Self::with_placement(model, config, &Placement::default())
    }

    /// Builds the world with the robot at rest in `placement`, servos holding that pose.
    pub fn with_placement(
        model: &RobotModel,
        config: &SimConfig,
        placement: &Placement,
    ) -> Result<Self, SimError> {
        Self::build(
            model,
            config,
            &Scene {
                robots: vec![*placement],
                field: None,
            },
        )
    }

    /// Builds a scene: its robots at rest in their placements, servos holding those poses.
    pub fn build(model: &RobotModel, config: &SimConfig, scene: &Scene) -> Result<Self, SimError> {
        config.validate()?;
        if scene.robots.is_empty() || scene.robots.len() > MAX_ROBOTS {
            return Err(SimError::Scene(format!(
                "a scene holds 1 to {MAX_ROBOTS} robots, not {}",
                scene.robots.len()
            )));
        }
        if let Some(f) = &scene.field {
            f.validate().map_err(SimError::Scene)?;
        }
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -(config.physics.gravity as Real));
        let ip = &mut physics.integration_parameters;
        ip.dt = config.physics.dt as Real;
        ip.num_solver_iterations = config.physics.solver_iterations;
        ip.num_internal_pgs_iterations = config.physics.internal_pgs_iterations;

        let ground =
            ColliderBuilder::cuboid(GROUND_HALF_EXTENT, GROUND_HALF_EXTENT, GROUND_THICKNESS)
                .translation(Vector::new(0.0, 0.0, -GROUND_THICKNESS))
                .friction(config.contact.friction as Real)
                .restitution(config.contact.restitution as Real)
                .collision_groups(InteractionGroups::new(
                    SCENE_GROUP,
                    Group::ALL,
                    InteractionTestMode::And,
                ))
                .build();
        physics.colliders.insert(ground);
        let field = scene.field.map(|spec| {
            let ball = field::insert_field(
                &spec,
                config.contact.friction,
                &mut physics.bodies,
                &mut physics.colliders,
            );
            (spec, ball)
        });

        let mut robots = Vec::with_capacity(scene.robots.len());
        for i in 0..scene.robots.len() {
            let handles = robot::insert_robot(
                model,
                config,
                &mut physics.bodies,
                &mut physics.colliders,
                &mut physics.multibody_joints,
            )?;
            robots.push(RobotHardware::new(handles, config, i));
        }
        let mut world = Self {
            physics,
            robots,
            field,
            config: config.clone(),
            steps: 0,
        };
        for (i, p) in scene.robots.iter().enumerate() {
            world.place_robot(i, p);
        }
        Ok(world)
    }

    /// Teleports robot 0 to rest in `placement` (see [`SimWorld::place_robot`]).
    pub fn place(&mut self, placement: &Placement) {
        self.place_robot(0, placement);
    }

    /// Teleports robot `index` to rest in `placement` and makes its servos hold that pose with
    /// the default gains. Time keeps running; its external forces are cleared.
    ///
    /// # Panics
    /// If `index` is not a robot of this scene (a programming error).
    pub fn place_robot(&mut self, index: usize, placement: &Placement) {
        let p = &mut self.physics;
        let hw = &mut self.robots[index];
        robot::place_robot(
            &hw.handles,
            &mut p.bodies,
            &p.colliders,
            &mut p.multibody_joints,
            placement,
        );
        hw.hold_pose(&placement.joints);
        hw.clear_forces();
        self.sample_sensors();
    }

    /// The ground-plane box robot `index` covers now, `[min, max]` of x and y, m: where a start
    /// placed by a wall must keep its limbs (a lying robot reaches 0.5 m from its torso).
    ///
    /// # Panics
    /// If `index` is not a robot of this scene (a programming error).
    pub fn robot_footprint(&self, index: usize) -> [[f64; 2]; 2] {
        let b = robot::robot_bounds(
            &self.robots[index].handles,
            &self.physics.bodies,
            &self.physics.colliders,
        );
        [
            [b.mins.x as f64, b.mins.y as f64],
            [b.maxs.x as f64, b.maxs.y as f64],
        ]
    }

    /// Puts the ball at rest (or rolling with `velocity`, m/s) at ground point `xy`. No-op
    /// without a field.
    pub fn place_ball(&mut self, xy: [f64; 2], velocity: [f64; 2]) {
        if let Some((spec, h)) = &self.field {
            let b = &mut self.physics.bodies[*h];
            b.set_translation(vec3([xy[0], xy[1], spec.ball_radius]), true);
            b.set_rotation(Rotation::IDENTITY, true);
            b.set_linvel(vec3([velocity[0], velocity[1], 0.0]), true);
            b.set_angvel(Vector::ZERO, true);
        }
        self.sample_sensors();
    }

    /// The ball's position and velocity, if there is a field.
    pub fn ball(&self) -> Option<BallTruth> {
        self.field.as_ref().map(|(_, h)| {
            let b = &self.physics.bodies[*h];
            BallTruth {
                position: arr3(b.translation()),
                velocity: arr3(b.linvel()),
            }
        })
    }

    /// Which robots touch the ball now (an active contact between the ball and any of their
    /// links); none without a field.
    pub fn ball_touched_by(&self) -> [bool; MAX_ROBOTS] {
        let mut touched = [false; MAX_ROBOTS];
        let Some((_, ball)) = &self.field else {
            return touched;
        };
        let p = &self.physics;
        for &collider in p.bodies[*ball].colliders() {
            for pair in p.narrow_phase.contact_pairs_with(collider) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let other = if pair.collider1 == collider {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let Some(body) = p.colliders.get(other).and_then(|c| c.parent()) else {
                    continue;
                };
                for (i, robot) in self.robots.iter().enumerate() {
                    if robot.handles.links.contains(&body) {
                        touched[i] = true;
                    }
                }
            }
        }
        touched
    }

    /// The field's figures, if there is one.
    pub fn field(&self) -> Option<&FieldSpec> {
        self.field.as_ref().map(|(spec, _)| spec)
    }

    /// Robots in the scene.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Robot `index`'s hardware (panics on an index outside the scene: a programming error).
    pub fn robot(&self, index: usize) -> &RobotHardware {
        &self.robots[index]
    }

    /// Robot `index`'s hardware, to command or disturb it.
    pub fn robot_mut(&mut self, index: usize) -> &mut RobotHardware {
        &mut self.robots[index]
    }

    /// Robot 0's servos hold `q` with the default gains (see [`RobotHardware::hold_pose`]).
    pub fn hold_pose(&mut self, q: &[f64; NUM_JOINTS]) {
        self.robots[0].hold_pose(q);
    }

    /// Robot 0's servo commands (see [`RobotHardware::set_commands`]).
    pub fn set_commands(
        &mut self,
        mode: ServoMode,
        commands: &[ServoCommand; NUM_JOINTS],
    ) -> Result<(), CommandError> {
        self.robots[0].set_commands(mode, commands)
    }

    /// Robot 0's servo mode only.
    pub fn set_mode(&mut self, mode: ServoMode) {
        self.robots[0].set_mode(mode);
    }

    /// A push on robot 0 (see [`RobotHardware::push`]).
    pub fn push(&mut self, impulse: [f64; 3]) {
        self.robots[0].push(impulse);
    }

    /// A sustained force on robot 0 (see [`RobotHardware::set_sustained_force`]).
    pub fn set_sustained_force(&mut self, force: [f64; 3]) {
        self.robots[0].set_sustained_force(force);
    }

    /// Weakens robot 0's motors (see [`RobotHardware::set_effort_scale`]).
    pub fn set_effort_scale(&mut self, scale: f64) {
        self.robots[0].set_effort_scale(scale);
    }

    /// Robot 0's friction on everything it touches (see [`RobotHardware::set_friction`]).
    pub fn set_friction(&mut self, friction: f64) {
        self.robots[0].set_friction(&mut self.physics, friction);
    }

    /// Scales robot 0's servo gains (see [`RobotHardware::set_gain_scale`]).
    pub fn set_gain_scale(&mut self, scale: f64) {
        self.robots[0].set_gain_scale(scale);
    }

    /// Advances the physics by one step and samples every robot's sensors.
    pub fn step(&mut self) {
        for hw in &mut self.robots {
            hw.apply(&mut self.physics);
        }
        self.physics.step();
        self.steps += 1;
        self.sample_sensors();
    }

    fn sample_sensors(&mut self) {
        let time = self.time();
        for hw in &mut self.robots {
            hw.sample(&self.physics, time);
        }
        let ball = self.ball();
        let field = self.field.as_ref().map(|(spec, _)| *spec);
        let truths: [Option<crate::robot::sensors::GroundTruth>; MAX_ROBOTS] =
            std::array::from_fn(|i| self.robots.get(i).map(|hw| hw.readings.truth));
        let two = self.robots.len() == MAX_ROBOTS;
        for (i, hw) in self.robots.iter_mut().enumerate() {
            let opponent = if two { truths[1 - i] } else { None };
            hw.readings.extero = perception::observe(
                i,
                &hw.readings.truth,
                field.as_ref().zip(ball.as_ref()),
                opponent.as_ref(),
            );
        }
    }

    /// Robot 0's latest sensor sample (taken after the last step).
    pub fn readings(&self) -> &SensorReadings {
        &self.robots[0].readings
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.config.physics.dt
    }

    /// Physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The configuration this world was built with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Robot 0's servo mode.
    pub fn mode(&self) -> ServoMode {
        self.robots[0].mode()
    }

    /// Commands robot 0 refused so far.
    pub fn rejected_commands(&self) -> u64 {
        self.robots[0].rejected_commands()
    }

    /// Robot 0's total mass as the physics engine has it, kg.
    pub fn robot_mass(&self) -> f64 {
        robot::robot_mass(&self.robots[0].handles, &self.physics.bodies)
    }

    /// Direct access to the physics, for scenes and tests that add bodies.
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }
}
