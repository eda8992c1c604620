//! The wire messages' layouts, field by field: what a recording's header says about the bytes
//! it holds, so that a tool in another language (or a later build) can read a `.tlog` without
//! this source, and a replay can refuse a file whose layout is not its own.

use std::mem::{offset_of, size_of};

use crate::messages::{JointCommand, RobotState};

/// A field's scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    U32,
    U64,
    F64,
}

impl Scalar {
    pub const fn size(self) -> usize {
        match self {
            Scalar::U32 => 4,
            Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub const fn name(self) -> &'static str {
        match self {
            Scalar::U32 => "u32",
            Scalar::U64 => "u64",
            Scalar::F64 => "f64",
        }
    }
}

/// One field: little-endian `count` scalars at `offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    pub offset: usize,
    pub scalar: Scalar,
    pub count: usize,
}

/// A message's name (the iceoryx2 type name), size and fields in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    pub type_name: &'static str,
    pub size: usize,
    pub fields: &'static [Field],
}

impl Layout {
    /// The field holding byte `offset`, for naming where two messages differ.
    pub fn field_at(&self, offset: usize) -> Option<&'static Field> {
        self.fields
            .iter()
            .find(|f| (f.offset..f.offset + f.scalar.size() * f.count).contains(&offset))
    }
}

macro_rules! fields {
    ($t:ty: $($name:ident: $scalar:ident x $count:expr),* $(,)?) => {
        &[$(Field {
            name: stringify!($name),
            offset: offset_of!($t, $name),
            scalar: Scalar::$scalar,
            count: $count,
        }),*]
    };
}

const N: usize = crate::NUM_JOINTS;

pub const ROBOT_STATE: Layout = Layout {
    type_name: "tinker::RobotState/v4",
    size: size_of::<RobotState>(),
    fields: fields!(RobotState:
        layout_version: U32 x 1, flags: U32 x 1, seq: U64 x 1, robot_time_ns: U64 x 1,
        sample_time_ns: U64 x 1, publish_time_ns: U64 x 1, imu_orientation: F64 x 4,
        imu_gyro: F64 x 3, imu_accel: F64 x 3, joint_q: F64 x N, joint_dq: F64 x N,
        joint_tau: F64 x N, base_height: F64 x 1, base_linear_velocity: F64 x 3,
        ball_position: F64 x 2, ball_velocity: F64 x 2, target_goal: F64 x 2, own_goal: F64 x 2,
        opponent_position: F64 x 2, opponent_velocity: F64 x 2, servo_mode: U32 x 1,
        session: U32 x 1, last_command_seq: U64 x 1, commands_applied: U64 x 1,
        commands_rejected: U64 x 1,
    ),
};

pub const JOINT_COMMAND: Layout = Layout {
    type_name: "tinker::JointCommand/v4",
    size: size_of::<JointCommand>(),
    fields: fields!(JointCommand:
        layout_version: U32 x 1, mode: U32 x 1, seq: U64 x 1, session: U32 x 1,
        reserved: U32 x 1, state_seq: U64 x 1, state_publish_time_ns: U64 x 1,
        state_read_time_ns: U64 x 1, publish_time_ns: U64 x 1, q_target: F64 x N,
        dq_target: F64 x N, kp: F64 x N, kd: F64 x N, tau_ff: F64 x N, posture: U32 x 1,
        active_policy: U32 x 1, blend: F64 x 1, tick: U64 x 1, compute_ns: U64 x 1,
        missed_ticks: U64 x 1, wake_lateness_ns: U64 x 1, rejected_states: U64 x 1,
    ),
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The table is the struct: fields in order, back to back, covering every byte. A field
    /// added to a message without a row here fails this test.
    fn tiles(layout: &Layout) {
        let mut at = 0;
        for f in layout.fields {
            assert_eq!(
                f.offset, at,
                "{}.{} is not where the table says",
                layout.type_name, f.name
            );
            at += f.scalar.size() * f.count;
        }
        assert_eq!(
            at, layout.size,
            "{} has bytes the table does not name",
            layout.type_name
        );
    }

    #[test]
    fn layouts_cover_the_messages_exactly() {
        tiles(&ROBOT_STATE);
        tiles(&JOINT_COMMAND);
    }

    #[test]
    fn type_names_match_the_wire() {
        use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
        // SAFETY: type_name only reads the name the derive recorded.
        assert_eq!(unsafe { RobotState::type_name() }, ROBOT_STATE.type_name);
        assert_eq!(
            unsafe { JointCommand::type_name() },
            JOINT_COMMAND.type_name
        );
    }

    #[test]
    fn field_at_names_the_field_of_a_byte() {
        let f = JOINT_COMMAND
            .field_at(offset_of!(JointCommand, q_target) + 9)
            .unwrap();
        assert_eq!(f.name, "q_target");
        assert!(JOINT_COMMAND.field_at(JOINT_COMMAND.size).is_none());
    }
}
