//! One simulated robot's hardware: the servo commands and mode its drivers hold, the external
//! forces on its torso, its sensor noise and last sample, its fault state. The bodies it drives
//! live in the shared physics world ([`crate::SimWorld`]); this holds what belongs to the robot.

use rapier3d::prelude::*;
use tinker_shared::{JOINTS, JointSpec, NUM_JOINTS};

use crate::config::SimConfig;
use crate::error::CommandError;
use crate::robot::sensors::{GroundTruth, Imu, SensorNoise, SensorReadings};
use crate::robot::servo::{self, ServoCommand, ServoMode};
use crate::robot::{self, RobotHandles};

/// One robot's drivers, sensors and faults.
pub struct RobotHardware {
    pub(crate) handles: RobotHandles,
    mode: ServoMode,
    commands: [ServoCommand; NUM_JOINTS],
    default_kp: [f64; NUM_JOINTS],
    default_kd: [f64; NUM_JOINTS],
    /// World force on the torso CoM applied every step until changed (e.g. an assist force), N.
    sustained_force: Vector,
    /// World force on the torso CoM for the next step only (pushes), N.
    next_step_force: Vector,
    previous_base_velocity: Vector,
    noise: SensorNoise,
    pub(crate) readings: SensorReadings,
    rejected_commands: u64,
    /// Share of the rated effort the motors deliver (fault injection: weak motors).
    effort_scale: f64,
    /// Factor on the commanded stiffness and damping (domain randomisation: the drivers' gains
    /// are not the ones asked for).
    gain_scale: f64,
    dt: f64,
}

impl RobotHardware {
    /// Robot `index`'s hardware: servos holding nothing yet, noise seeded per robot.
    pub(crate) fn new(handles: RobotHandles, config: &SimConfig, index: usize) -> Self {
        let mut sensors = config.sensors.clone();
        sensors.seed = sensors.seed.wrapping_add(index as u64);
        Self {
            handles,
            mode: ServoMode::Active,
            commands: [ServoCommand::default(); NUM_JOINTS],
            default_kp: tinker_shared::joints::per_joint(config.servo.kp),
            default_kd: tinker_shared::joints::per_joint(config.servo.kd),
            sustained_force: Vector::ZERO,
            next_step_force: Vector::ZERO,
            previous_base_velocity: Vector::ZERO,
            noise: SensorNoise::new(&sensors),
            readings: SensorReadings::default(),
            rejected_commands: 0,
            effort_scale: config.servo.effort_scale,
            gain_scale: 1.0,
            dt: config.physics.dt,
        }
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
        self.next_step_force += vec3(impulse) / self.dt as Real;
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

    /// Scales the stiffness and damping of every command the servos apply (1: as commanded;
    /// clamped to 0.5..=1.5). Domain randomisation for drivers whose gains are off.
    pub fn set_gain_scale(&mut self, scale: f64) {
        self.gain_scale = if scale.is_finite() {
            scale.clamp(0.5, 1.5)
        } else {
            1.0
        };
    }

    /// Sets the friction of every collider of this robot, combined with what it touches by
    /// product: on the ground (1.0) the sole's coefficient is `friction` itself. Domain
    /// randomisation; until it is called the colliders keep the config's friction, averaged.
    pub fn set_friction(&mut self, physics: &mut PhysicsWorld, friction: f64) {
        let friction = if friction.is_finite() {
            friction.max(0.0) as Real
        } else {
            return;
        };
        for &b in &self.handles.links {
            let colliders: Vec<ColliderHandle> = physics.bodies[b].colliders().to_vec();
            for c in colliders {
                let collider = &mut physics.colliders[c];
                collider.set_friction(friction);
                collider.set_friction_combine_rule(CoefficientCombineRule::Multiply);
            }
        }
    }

    /// The latest sensor sample (taken after the last step).
    pub fn readings(&self) -> &SensorReadings {
        &self.readings
    }

    /// The current servo mode.
    pub fn mode(&self) -> ServoMode {
        self.mode
    }

    /// Commands refused by `set_commands` so far.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    /// Forgets external forces and the velocity history (after a teleport).
    pub(crate) fn clear_forces(&mut self) {
        self.sustained_force = Vector::ZERO;
        self.next_step_force = Vector::ZERO;
        self.previous_base_velocity = Vector::ZERO;
    }

    /// Joint `i`'s spec with the effort the motors currently deliver.
    fn joint(&self, i: usize) -> JointSpec {
        let mut spec = JOINTS[i];
        spec.effort *= self.effort_scale;
        spec
    }

    /// Joint `i`'s command as the driver applies it: the gains scaled by `gain_scale`.
    fn applied_command(&self, i: usize) -> ServoCommand {
        let mut command = self.commands[i];
        command.kp *= self.gain_scale;
        command.kd *= self.gain_scale;
        command
    }

    /// Hands the servo law to rapier's joint motors (and direct torques) and the external forces
    /// to the torso, for the next physics step.
    pub(crate) fn apply(&mut self, physics: &mut PhysicsWorld) {
        let dt = self.dt;
        let specs: [JointSpec; NUM_JOINTS] = std::array::from_fn(|i| self.joint(i));
        let h = &self.handles;
        for &b in &h.links {
            let b = &mut physics.bodies[b];
            b.reset_forces(false);
            b.reset_torques(false);
        }
        let (mb, _) = physics
            .multibody_joints
            .get_mut(h.joints[0])
            .expect("robot handles are valid");
        for i in 0..NUM_JOINTS {
            let setting = servo::motor_setting(&specs[i], self.mode, &self.applied_command(i));
            let link = mb.link(h.link_ids[i]).expect("valid link");
            let q = link.joint.coords()[3] as f64;
            let dq = mb.joint_velocity(link)[0] as f64;
            let limits = robot::speculative_limits(&JOINTS[i], q, dq, dt);
            let link = mb.link_mut(h.link_ids[i]).expect("valid link");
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
                let child = &physics.bodies[h.joint_child[i]];
                let axis = *child.rotation() * (frame * Vector::X);
                let torque = axis * setting.direct_torque as Real;
                physics.bodies[h.joint_child[i]].add_torque(torque, true);
                physics.bodies[h.joint_parent[i]].add_torque(-torque, true);
            }
        }
        let base = &mut physics.bodies[h.base];
        base.add_force(self.sustained_force + self.next_step_force, true);
        self.next_step_force = Vector::ZERO;
    }

    /// Samples the IMU, encoders and torques (exteroception is the world's: it needs the scene).
    pub(crate) fn sample(&mut self, physics: &PhysicsWorld, time: f64) {
        let dt = self.dt as Real;
        let base = &physics.bodies[self.handles.base];
        let origin = base.translation();
        let rot = *base.rotation();
        let angvel = base.angvel();
        let linvel = base.velocity_at_point(origin);
        let accel_world = (linvel - self.previous_base_velocity) / dt - physics.gravity;
        self.previous_base_velocity = linvel;
        let inv = rot.inverse();

        let mut r = SensorReadings {
            time,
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
            extero: self.readings.extero,
            ..SensorReadings::default()
        };
        robot::read_joints(
            &self.handles,
            &physics.multibody_joints,
            &mut r.joints.q,
            &mut r.joints.dq,
        );
        for i in 0..NUM_JOINTS {
            r.joints.tau[i] = servo::applied_torque(
                &self.joint(i),
                self.mode,
                &self.applied_command(i),
                r.joints.q[i],
                r.joints.dq[i],
            );
        }
        self.noise.apply(&mut r);
        self.readings = r;
    }
}

pub(crate) fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0] as Real, v[1] as Real, v[2] as Real)
}

pub(crate) fn arr3(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}

fn quat_wxyz(q: Rotation) -> [f64; 4] {
    [q.w as f64, q.x as f64, q.y as f64, q.z as f64]
}
