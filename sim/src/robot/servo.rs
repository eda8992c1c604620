//! The servo model: what one joint's motor driver does with an MIT-mode command.
//!
//! Law: tau = clamp(kp·(q* − q) + kd·(dq* − dq) + tau_ff, ±effort), as the real Damiao drivers
//! compute it. It is realised with rapier's joint motor, which solves the spring-damper
//! *implicitly* (a soft constraint, backward Euler over each substep) with the impulse clamped to
//! effort·dt. An explicit PD at dt = 10 ms would blow up on the 0.03 kg hip-roll links; the
//! implicit one is stable at any gain.
//!
//! rapier's motor has no feed-forward input, so `tau_ff` is folded into the targets where that is
//! exact: with kp > 0, q* + tau_ff/kp gives the same law; with kp = 0 and kd > 0, dq* + tau_ff/kd
//! does. With kp = kd = 0 the torque is applied directly as a couple on the joint's two bodies.
//! The effort clamp therefore applies to the whole torque, feed-forward included.

use tinker_shared::JointSpec;

use crate::error::CommandError;

/// What the driver is doing, as on a real motor driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ServoMode {
    /// Following the command.
    #[default]
    Active,
    /// kp forced to 0, kd kept: the joint resists motion but holds no position (safe stop).
    Damping,
    /// Limp: no torque at all.
    ZeroTorque,
}

/// One joint's MIT-mode command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ServoCommand {
    /// Position target, rad. Clamped into the joint's range by the driver.
    pub q_target: f64,
    /// Velocity target, rad/s.
    pub dq_target: f64,
    /// Stiffness, N·m/rad (≥ 0).
    pub kp: f64,
    /// Damping, N·m·s/rad (≥ 0).
    pub kd: f64,
    /// Feed-forward torque, N·m.
    pub tau_ff: f64,
}

impl ServoCommand {
    /// Hold `q` with the given gains.
    pub fn hold(q: f64, kp: f64, kd: f64) -> Self {
        Self {
            q_target: q,
            dq_target: 0.0,
            kp,
            kd,
            tau_ff: 0.0,
        }
    }

    /// Refuses non-finite values and negative gains, naming the joint and field.
    pub fn validate(&self, joint: &JointSpec) -> Result<(), CommandError> {
        let fields = [
            ("q_target", self.q_target),
            ("dq_target", self.dq_target),
            ("kp", self.kp),
            ("kd", self.kd),
            ("tau_ff", self.tau_ff),
        ];
        for (field, value) in fields {
            if !value.is_finite() {
                return Err(CommandError::NotFinite {
                    joint: joint.name,
                    field,
                    value,
                });
            }
        }
        for (field, value) in [("kp", self.kp), ("kd", self.kd)] {
            if value < 0.0 {
                return Err(CommandError::NegativeGain {
                    joint: joint.name,
                    field,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// How one joint's rapier motor is set for a step (all in joint coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorSetting {
    pub target_pos: f64,
    pub target_vel: f64,
    pub stiffness: f64,
    pub damping: f64,
    /// Impulse clamp of the motor, N·m (0 = motor off).
    pub max_torque: f64,
    /// Torque applied directly as a couple (only when both gains are 0), N·m, already clamped.
    pub direct_torque: f64,
}

/// The effective gains and targets after the mode is applied.
fn effective(spec: &JointSpec, mode: ServoMode, cmd: &ServoCommand) -> MotorSetting {
    let (kp, kd) = match mode {
        ServoMode::Active => (cmd.kp, cmd.kd),
        ServoMode::Damping => (0.0, cmd.kd),
        ServoMode::ZeroTorque => (0.0, 0.0),
    };
    let q_target = spec.clamp(cmd.q_target);
    let mut setting = MotorSetting {
        target_pos: q_target,
        target_vel: cmd.dq_target,
        stiffness: kp,
        damping: kd,
        max_torque: spec.effort,
        direct_torque: 0.0,
    };
    match mode {
        ServoMode::ZeroTorque => {
            setting.max_torque = 0.0;
            setting.target_vel = 0.0;
        }
        ServoMode::Damping => {
            // A damping driver brakes toward standstill; the feed-forward is dropped.
            setting.target_vel = 0.0;
        }
        ServoMode::Active => {
            if kp > 0.0 {
                setting.target_pos = q_target + cmd.tau_ff / kp;
            } else if kd > 0.0 {
                setting.target_vel = cmd.dq_target + cmd.tau_ff / kd;
            } else {
                setting.max_torque = 0.0;
                setting.direct_torque = cmd.tau_ff.clamp(-spec.effort, spec.effort);
            }
        }
    }
    setting
}

/// The rapier motor setting for this joint, mode and command.
pub fn motor_setting(spec: &JointSpec, mode: ServoMode, cmd: &ServoCommand) -> MotorSetting {
    effective(spec, mode, cmd)
}

/// The torque the driver applies at joint state (q, dq), clamped to effort.
///
/// Evaluated at the end-of-step state this is the torque the implicit solver applied over the
/// step (backward Euler evaluates the spring-damper at the new state); it is what a real driver
/// reports from its current loop. rapier does not write multibody motor impulses back, so this
/// is computed rather than read.
pub fn applied_torque(
    spec: &JointSpec,
    mode: ServoMode,
    cmd: &ServoCommand,
    q: f64,
    dq: f64,
) -> f64 {
    let s = effective(spec, mode, cmd);
    if s.max_torque == 0.0 {
        return s.direct_torque;
    }
    let tau = s.stiffness * (s.target_pos - q) + s.damping * (s.target_vel - dq);
    tau.clamp(-s.max_torque, s.max_torque)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use tinker_shared::JOINTS;

    fn pd(spec: &JointSpec, c: &ServoCommand, q: f64, dq: f64) -> f64 {
        (c.kp * (spec.clamp(c.q_target) - q) + c.kd * (c.dq_target - dq) + c.tau_ff)
            .clamp(-spec.effort, spec.effort)
    }

    proptest! {
        #[test]
        fn active_torque_is_the_mit_law_clamped(
            j in 0usize..10, q_t in -3.0f64..3.0, dq_t in -5.0f64..5.0,
            kp in 0.0f64..200.0, kd in 0.0f64..10.0, ff in -30.0f64..30.0,
            q in -3.0f64..3.0, dq in -10.0f64..10.0,
        ) {
            let spec = &JOINTS[j];
            let c = ServoCommand { q_target: q_t, dq_target: dq_t, kp, kd, tau_ff: ff };
            let tau = applied_torque(spec, ServoMode::Active, &c, q, dq);
            prop_assert!(tau.abs() <= spec.effort);
            prop_assert!((tau - pd(spec, &c, q, dq)).abs() < 1e-9 * (1.0 + ff.abs() + kp * 6.0));
        }

        #[test]
        fn limp_is_zero_and_damping_ignores_position(
            j in 0usize..10, q_t in -3.0f64..3.0, kp in 0.0f64..200.0, kd in 0.0f64..10.0,
            q in -3.0f64..3.0, dq in -10.0f64..10.0,
        ) {
            let spec = &JOINTS[j];
            let c = ServoCommand { q_target: q_t, dq_target: 1.0, kp, kd, tau_ff: 5.0 };
            prop_assert_eq!(applied_torque(spec, ServoMode::ZeroTorque, &c, q, dq), 0.0);
            let tau = applied_torque(spec, ServoMode::Damping, &c, q, dq);
            prop_assert!((tau - (-kd * dq).clamp(-spec.effort, spec.effort)).abs() < 1e-9);
        }
    }

    #[test]
    fn target_outside_range_is_clamped() {
        let spec = &JOINTS[3]; // left knee, -2.35..0
        let s = motor_setting(spec, ServoMode::Active, &ServoCommand::hold(1.0, 50.0, 1.0));
        assert_eq!(s.target_pos, 0.0);
    }

    #[test]
    fn non_finite_command_is_refused_with_its_joint() {
        let c = ServoCommand {
            kd: f64::NAN,
            ..ServoCommand::default()
        };
        let err = c.validate(&JOINTS[7]).unwrap_err();
        assert_eq!(err.to_string(), "joint J_R2: kd = NaN is not finite");
        let c = ServoCommand::hold(0.0, -1.0, 0.0);
        assert!(matches!(
            c.validate(&JOINTS[0]),
            Err(CommandError::NegativeGain { .. })
        ));
    }
}
