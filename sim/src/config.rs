//! Simulator configuration, with the defaults measured to hold Tinker up (docs/sources.md §5, §6).
//!
//! Every figure is configurable from TOML (`assets/sim.toml` documents each one); the defaults
//! here are the ones that file states, and a test keeps the two equal.

use std::path::Path;

use serde::{Deserialize, Serialize};
use tinker_shared::JOINTS_PER_LEG;

use crate::error::ConfigError;

/// Everything that shapes a simulation run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    pub physics: PhysicsConfig,
    pub contact: ContactConfig,
    pub servo: ServoConfig,
    pub sensors: SensorConfig,
}

/// Integration and solver settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics step, s. One step per 100 Hz control period by default.
    pub dt: f64,
    /// rapier `num_solver_iterations` (TGS substeps). 2 stands with ~1 cm drift; 4 halves the
    /// residual lean at twice the cost (docs/sources.md §6).
    pub solver_iterations: usize,
    /// rapier `num_internal_pgs_iterations`. At 1 (rapier's default) the hip-roll joints ratchet
    /// outward and the robot creeps metres; 2 removes it at no measurable cost (docs/sources.md §6).
    pub internal_pgs_iterations: usize,
    /// Reflected rotor inertia added to every actuated DoF, kg·m². It is what lets the 0.03 kg
    /// hip-roll links stay stable with a 2-substep solver: a geared motor's rotor (6:1 Damiao
    /// DM-8006/6006 class) reflects roughly 0.005–0.02 kg·m² at the joint; 0.01 is the middle of
    /// that, and the lowest value measured to stand without creeping (0 creeps, 0.005 is marginal).
    pub armature: f64,
    /// Gravity magnitude, m/s² (acts along −z, the URDF's up is +z).
    pub gravity: f64,
}

/// Contact material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ContactConfig {
    /// Coulomb friction coefficient of the ground and of every robot collider (rapier averages the
    /// pair). 1.0 is rubber soles on artificial turf or carpet; 0.6 behaved the same
    /// (docs/sources.md §6).
    pub friction: f64,
    /// Restitution of the ground and the robot (0 = no bounce).
    pub restitution: f64,
}

/// Default servo gains, per joint kind `[hip yaw, hip roll, hip pitch, knee, ankle]`, used when
/// the simulator holds a pose by itself (`tinker stand`, spawn). A controller sends its own gains
/// in every command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ServoConfig {
    /// Stiffness, N·m/rad.
    pub kp: [f64; JOINTS_PER_LEG],
    /// Damping, N·m·s/rad.
    pub kd: [f64; JOINTS_PER_LEG],
    /// Share of the rated effort every motor delivers, 0..=1 (1: as rated; the `--effort-scale`
    /// fault multiplies it).
    pub effort_scale: f64,
}

/// Sensor noise (white, Gaussian; 0 = ideal) and the seed that makes it repeatable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    pub seed: u64,
    /// Gyro noise std, rad/s.
    pub gyro_noise: f64,
    /// Accelerometer noise std, m/s².
    pub accel_noise: f64,
    /// Encoder position noise std, rad.
    pub joint_position_noise: f64,
    /// Encoder velocity noise std, rad/s.
    pub joint_velocity_noise: f64,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 0.01,
            solver_iterations: 2,
            internal_pgs_iterations: 2,
            armature: 0.01,
            gravity: 9.81,
        }
    }
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            friction: 1.0,
            restitution: 0.0,
        }
    }
}

impl Default for ServoConfig {
    /// kp 100 / kd 3 on every joint. The real robot's RL gains (kp [13,15,15,15,13],
    /// kd [0.3,0.65,0.65,0.65,0.3]) fall from the open-loop crouch in 0.45 s here, because the
    /// knee needs 3–4 N·m of static torque and sags 0.27 rad; kp 50 / kd 2 leans 5.2°, kp 100 /
    /// kd 3 leans ~2° (docs/sources.md §6). See docs/real-robot.md.
    fn default() -> Self {
        Self {
            kp: [100.0; JOINTS_PER_LEG],
            kd: [3.0; JOINTS_PER_LEG],
            effort_scale: 1.0,
        }
    }
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            gyro_noise: 0.0,
            accel_noise: 0.0,
            joint_position_noise: 0.0,
            joint_velocity_noise: 0.0,
        }
    }
}

impl SimConfig {
    /// Reads a TOML file; missing fields take their defaults, unknown fields are an error.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates TOML text; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Rejects values no physical run could mean.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn check(
            field: &'static str,
            value: f64,
            ok: bool,
            reason: &'static str,
        ) -> Result<(), ConfigError> {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value,
                    reason,
                })
            }
        }
        let p = &self.physics;
        check(
            "physics.dt",
            p.dt,
            p.dt > 0.0 && p.dt <= 0.05,
            "0 < dt <= 0.05 s",
        )?;
        let it = p.solver_iterations as f64;
        check(
            "physics.solver_iterations",
            it,
            (1..=64).contains(&p.solver_iterations),
            "1..=64",
        )?;
        let pgs = p.internal_pgs_iterations as f64;
        check(
            "physics.internal_pgs_iterations",
            pgs,
            (1..=64).contains(&p.internal_pgs_iterations),
            "1..=64",
        )?;
        check("physics.armature", p.armature, p.armature >= 0.0, ">= 0")?;
        check("physics.gravity", p.gravity, p.gravity >= 0.0, ">= 0")?;
        let c = &self.contact;
        check("contact.friction", c.friction, c.friction >= 0.0, ">= 0")?;
        check(
            "contact.restitution",
            c.restitution,
            (0.0..=1.0).contains(&c.restitution),
            "0..=1",
        )?;
        for v in self.servo.kp {
            check("servo.kp", v, v >= 0.0, ">= 0")?;
        }
        for v in self.servo.kd {
            check("servo.kd", v, v >= 0.0, ">= 0")?;
        }
        let e = self.servo.effort_scale;
        check("servo.effort_scale", e, (0.0..=1.0).contains(&e), "0..=1")?;
        let s = &self.sensors;
        for (field, v) in [
            ("sensors.gyro_noise", s.gyro_noise),
            ("sensors.accel_noise", s.accel_noise),
            ("sensors.joint_position_noise", s.joint_position_noise),
            ("sensors.joint_velocity_noise", s.joint_velocity_noise),
        ] {
            check(field, v, v >= 0.0, ">= 0")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_equals_defaults() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/sim.toml");
        assert_eq!(SimConfig::load(path).unwrap(), SimConfig::default());
    }

    #[test]
    fn the_rough_config_loads_and_differs_only_where_it_says() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/sim_rough.toml");
        let rough = SimConfig::load(path).unwrap();
        assert_eq!(rough.contact.friction, 0.5);
        assert_eq!(rough.servo.effort_scale, 0.85);
        assert_eq!(rough.sensors.gyro_noise, 0.05);
        assert_eq!(rough.sensors.accel_noise, 0.2);
        assert_eq!(rough.sensors.joint_position_noise, 0.01);
        assert_eq!(rough.sensors.joint_velocity_noise, 0.1);
        assert_eq!(rough.physics, PhysicsConfig::default());
        assert_eq!(rough.servo.kp, ServoConfig::default().kp);
        let mut c = SimConfig::default();
        c.servo.effort_scale = 1.5;
        let err = c.validate().unwrap_err();
        assert!(err.to_string().contains("servo.effort_scale"), "{err}");
    }

    #[test]
    fn unknown_field_and_bad_value_are_errors() {
        let err = toml::from_str::<SimConfig>("[physics]\nsubsteps = 3\n").unwrap_err();
        assert!(err.to_string().contains("substeps"), "{err}");
        let mut c = SimConfig::default();
        c.physics.dt = -1.0;
        let err = c.validate().unwrap_err();
        assert!(err.to_string().contains("physics.dt"), "{err}");
    }
}
