//! The simulated robot hardware: a ground plane, Tinker as a multibody, its servos and sensors,
//! and external forces on request. One `step` is one physics step of `config.physics.dt`.
//!
//! Stepping allocates nothing and is deterministic: the same model, config, seed and sequence of
//! calls give a bit-identical trajectory (rapier is locally deterministic, the noise is seeded).

use rapier3d::prelude::*;
use tinker_shared::{JOINTS, NUM_JOINTS};

use crate::config::SimConfig;
use crate::error::{CommandError, SimError};
use crate::model::RobotModel;
use crate::robot::{self, Placement, RobotHandles, SCENE_GROUP};
use crate::sensors::{GroundTruth, Imu, SensorNoise, SensorReadings};
use crate::servo::{self, ServoCommand, ServoMode};

/// Half extent of the square ground plane, m (a slab, top face at z = 0).
const GROUND_HALF_EXTENT: Real = 50.0;
const GROUND_THICKNESS: Real = 0.5;

/// One simulated Tinker on flat ground.
pub struct SimWorld {
    physics: PhysicsWorld,
    robot: RobotHandles,
    config: SimConfig,
    mode: ServoMode,
    commands: [ServoCommand; NUM_JOINTS],
    default_kp: [f64; NUM_JOINTS],
    default_kd: [f64; NUM_JOINTS],
    steps: u64,
    /// World force on the torso CoM applied every step until changed (e.g. an assist force), N.
    sustained_force: Vector,
    /// World force on the torso CoM for the next step only (pushes), N.
    next_step_force: Vector,
    previous_base_velocity: Vector,
    noise: SensorNoise,
    readings: SensorReadings,
    rejected_commands: u64,
    /// Share of the rated effort the motors deliver (fault injection: weak motors).
    effort_scale: f64,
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
        config.validate()?;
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

        let robot = robot::insert_robot(
            model,
            config,
            &mut physics.bodies,
            &mut physics.colliders,
            &mut physics.multibody_joints,
        )?;
        let default_kp = tinker_shared::joints::per_joint(config.servo.kp);
        let default_kd = tinker_shared::joints::per_joint(config.servo.kd);
        let mut world = Self {
            physics,
            robot,
            config: config.clone(),
            mode: ServoMode::Active,
            commands: [ServoCommand::default(); NUM_JOINTS],
            default_kp,
            default_kd,
            steps: 0,
            sustained_force: Vector::ZERO,
            next_step_force: Vector::ZERO,
            previous_base_velocity: Vector::ZERO,
            noise: SensorNoise::new(&config.sensors),
            readings: SensorReadings::default(),
            rejected_commands: 0,
            effort_scale: 1.0,
        };
        world.place(placement);
        Ok(world)
    }

    /// Teleports the robot to rest in `placement` and makes the servos hold that pose with the
    /// default gains. Time keeps running; external forces are cleared.
    pub fn place(&mut self, placement: &Placement) {
        let p = &mut self.physics;
        robot::place_robot(
            &self.robot,
            &mut p.bodies,
            &p.colliders,
            &mut p.multibody_joints,
            placement,
        );
        self.hold_pose(&placement.joints);
        self.sustained_force = Vector::ZERO;
        self.next_step_force = Vector::ZERO;
        self.previous_base_velocity = Vector::ZERO;
        self.sample_sensors();
    }

    /// Servos hold `q` (clamped into the limits) with the configured default gains, `Active`.
    pub fn hold_pose(&mut self, q: &[f64; NUM_JOINTS]) {
        for i in 0..NUM_JOINTS {
            self.commands[i] = ServoCommand::hold(q[i], self.default_kp[i], self.default_kd[i]);
        }
        self.mode = ServoMode::Active;
    }

    /// Sets all ten servo commands and the mode at once. A command with a non-finite value or a
    /// negative gain is refused whole (counted in `rejected_commands`); the previous one stays.
    pub fn set_commands(
        &mut self,
        mode: ServoMode,
        commands: &[ServoCommand; NUM_JOINTS],
    ) -> Result<(), CommandError> {
        for (c, spec) in commands.iter().zip(JOINTS.iter()) {
            if let Err(e) = c.validate(spec) {
                self.rejected_commands += 1;
                return Err(e);
            }
        }
        self.commands = *commands;
        self.mode = mode;
        Ok(())
    }

    /// Changes only the mode (e.g. to `ZeroTorque` to go limp), keeping the commands.
    pub fn set_mode(&mut self, mode: ServoMode) {
        self.mode = mode;
    }

    /// A push: impulse `j` (world frame, N·s) on the torso's centre of mass, delivered as the
    /// force j/dt during the next step. (rapier ignores impulses on multibody links: their
    /// velocities are rewritten from the generalized velocities, so a force is the way in.)
    pub fn push(&mut self, impulse: [f64; 3]) {
        let dt = self.config.physics.dt;
        self.next_step_force += vec3(impulse) / dt as Real;
    }

    /// A force (world frame, N) on the torso's centre of mass on every step until changed;
    /// `[0, 0, 0]` removes it. The fall-recovery curriculum's assist force is one.
    pub fn set_sustained_force(&mut self, force: [f64; 3]) {
        self.sustained_force = vec3(force);
    }

    /// Weakens (or restores) every motor: they deliver `scale` × their rated effort (clamped to
    /// 0..=1). Fault injection for tired or under-volted motors.
    pub fn set_effort_scale(&mut self, scale: f64) {
        self.effort_scale = if scale.is_finite() {
            scale.clamp(0.0, 1.0)
        } else {
            1.0
        };
    }

    /// Joint `i`'s spec with the effort the motors currently deliver.
    fn joint(&self, i: usize) -> tinker_shared::JointSpec {
        let mut spec = JOINTS[i];
        spec.effort *= self.effort_scale;
        spec
    }

    /// Advances the physics by one step and samples the sensors.
    pub fn step(&mut self) {
        self.apply_servos();
        let base = &mut self.physics.bodies[self.robot.base];
        base.add_force(self.sustained_force + self.next_step_force, true);
        self.physics.step();
        self.next_step_force = Vector::ZERO;
        self.steps += 1;
        self.sample_sensors();
    }

    fn apply_servos(&mut self) {
        let dt = self.config.physics.dt;
        let specs: [tinker_shared::JointSpec; NUM_JOINTS] = std::array::from_fn(|i| self.joint(i));
        let p = &mut self.physics;
        for &h in &self.robot.links {
            let b = &mut p.bodies[h];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        let (mb, _) = p
            .multibody_joints
            .get_mut(self.robot.joints[0])
            .expect("robot handles are valid");
        for i in 0..NUM_JOINTS {
            let setting = servo::motor_setting(&specs[i], self.mode, &self.commands[i]);
            let link = mb.link(self.robot.link_ids[i]).expect("valid link");
            let q = link.joint.coords()[3] as f64;
            let dq = mb.joint_velocity(link)[0] as f64;
            let limits = robot::speculative_limits(&JOINTS[i], q, dq, dt);
            let link = mb.link_mut(self.robot.link_ids[i]).expect("valid link");
            let data = &mut link.joint.data;
            data.set_limits(JointAxis::AngX, [limits[0] as Real, limits[1] as Real]);
            data.set_motor(
                JointAxis::AngX,
                setting.target_pos as Real,
                setting.target_vel as Real,
                setting.stiffness as Real,
                setting.damping as Real,
            );
            data.set_motor_max_force(JointAxis::AngX, setting.max_torque as Real);
            if setting.direct_torque != 0.0 {
                // A couple on the joint's two bodies about the joint axis is exactly a
                // generalized torque on this joint and nothing else.
                let frame = data.local_frame2.rotation;
                let child = &p.bodies[self.robot.joint_child[i]];
                let axis = *child.rotation() * (frame * Vector::X);
                let torque = axis * setting.direct_torque as Real;
                p.bodies[self.robot.joint_child[i]].add_torque(torque, true);
                p.bodies[self.robot.joint_parent[i]].add_torque(-torque, true);
            }
        }
    }

    fn sample_sensors(&mut self) {
        let dt = self.config.physics.dt as Real;
        let base = &self.physics.bodies[self.robot.base];
        let origin = base.translation();
        let rot = *base.rotation();
        let angvel = base.angvel();
        let linvel = base.velocity_at_point(origin);
        let gravity = self.physics.gravity;
        let accel_world = (linvel - self.previous_base_velocity) / dt - gravity;
        self.previous_base_velocity = linvel;
        let inv = rot.inverse();

        let mut r = SensorReadings {
            time: self.steps as f64 * self.config.physics.dt,
            imu: Imu {
                orientation: quat_wxyz(rot),
                gyro: arr3(inv * angvel),
                accel: arr3(inv * accel_world),
            },
            truth: GroundTruth {
                base_position: arr3(origin),
                base_orientation: quat_wxyz(rot),
                base_linear_velocity: arr3(linvel),
                base_angular_velocity: arr3(angvel),
            },
            ..SensorReadings::default()
        };
        robot::read_joints(
            &self.robot,
            &self.physics.multibody_joints,
            &mut r.joints.q,
            &mut r.joints.dq,
        );
        for i in 0..NUM_JOINTS {
            r.joints.tau[i] = servo::applied_torque(
                &self.joint(i),
                self.mode,
                &self.commands[i],
                r.joints.q[i],
                r.joints.dq[i],
            );
        }
        self.noise.apply(&mut r);
        self.readings = r;
    }

    /// The latest sensor sample (taken after the last step).
    pub fn readings(&self) -> &SensorReadings {
        &self.readings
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

    /// The current servo mode.
    pub fn mode(&self) -> ServoMode {
        self.mode
    }

    /// Commands refused by `set_commands` so far.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    /// Total robot mass as the physics engine has it, kg.
    pub fn robot_mass(&self) -> f64 {
        robot::robot_mass(&self.robot, &self.physics.bodies)
    }

    /// Direct access to the physics, for scenes and tests that add bodies.
    pub fn physics(&self) -> &PhysicsWorld {
        &self.physics
    }
}

fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as Real, v[1] as Real, v[2] as Real)
}

fn arr3(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn quat_wxyz(q: Rotation) -> [f64; 4] {
    [q.w as f64, q.x as f64, q.y as f64, q.z as f64]
}
