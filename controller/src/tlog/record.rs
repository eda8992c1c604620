//! The tick record and the byte layouts a recording's header describes.

use bytemuck::{Pod, Zeroable};
use serde::{Deserialize, Serialize};
use tinker_shared::layout::{self, Layout};
use tinker_shared::{JointCommand, RobotState};

use super::FORMAT_VERSION;
use crate::tick::TickInput;

/// One tick: the tick's whole input and its output, plus the runner's timing stamps.
///
/// The command is the tick's output as it returned it; the runner then stamps three timing
/// fields (`publish_time_ns`, `compute_ns`, `wake_lateness_ns`) measured around the tick, which
/// are wall-clock facts, not the tick's — recorded here beside it, and put back into the sent
/// command by [`TickRecord::sent_command`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct TickRecord {
    pub tick: u64,
    pub now_ns: u64,
    pub missed_ticks: u64,
    /// 1: `state` is the newest state the tick was given; 0: it had none (and `state` is zero).
    pub has_state: u64,
    pub state: RobotState,
    pub command: JointCommand,
    pub publish_time_ns: u64,
    pub compute_ns: u64,
    pub wake_lateness_ns: u64,
}

/// The part of a tick record that is the wall clock's, not the robot's: CLOCK_MONOTONIC stamps
/// and the per-process random session ids. A frame stores the record with these fields zeroed
/// (the *content*) followed by this block, so two lockstep runs of the same scene — whose
/// content must be identical — can be compared byte for byte, while the stamps stay in the file
/// for latency analysis and the replay puts them back.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ClockStamps {
    pub now_ns: u64,
    pub state_sample_time_ns: u64,
    pub state_publish_time_ns: u64,
    pub command_state_publish_time_ns: u64,
    pub command_state_read_time_ns: u64,
    pub publish_time_ns: u64,
    pub compute_ns: u64,
    pub wake_lateness_ns: u64,
    pub state_session: u32,
    pub command_session: u32,
}

impl TickRecord {
    /// The content (clock fields zeroed) and the clock stamps.
    pub fn split(&self) -> (TickRecord, ClockStamps) {
        let clock = ClockStamps {
            now_ns: self.now_ns,
            state_sample_time_ns: self.state.sample_time_ns,
            state_publish_time_ns: self.state.publish_time_ns,
            command_state_publish_time_ns: self.command.state_publish_time_ns,
            command_state_read_time_ns: self.command.state_read_time_ns,
            publish_time_ns: self.publish_time_ns,
            compute_ns: self.compute_ns,
            wake_lateness_ns: self.wake_lateness_ns,
            state_session: self.state.session,
            command_session: self.command.session,
        };
        let mut content = *self;
        content.now_ns = 0;
        content.state.sample_time_ns = 0;
        content.state.publish_time_ns = 0;
        content.state.session = 0;
        content.command.state_publish_time_ns = 0;
        content.command.state_read_time_ns = 0;
        content.command.session = 0;
        content.publish_time_ns = 0;
        content.compute_ns = 0;
        content.wake_lateness_ns = 0;
        (content, clock)
    }

    /// The record from its content and clock stamps (the inverse of [`TickRecord::split`]).
    pub fn join(content: &TickRecord, clock: &ClockStamps) -> TickRecord {
        let mut r = *content;
        r.now_ns = clock.now_ns;
        r.state.sample_time_ns = clock.state_sample_time_ns;
        r.state.publish_time_ns = clock.state_publish_time_ns;
        r.state.session = clock.state_session;
        r.command.state_publish_time_ns = clock.command_state_publish_time_ns;
        r.command.state_read_time_ns = clock.command_state_read_time_ns;
        r.command.session = clock.command_session;
        r.publish_time_ns = clock.publish_time_ns;
        r.compute_ns = clock.compute_ns;
        r.wake_lateness_ns = clock.wake_lateness_ns;
        r
    }

    /// A tick frame's payload: the content, then the clock stamps.
    pub fn payload(&self) -> [u8; TICK_PAYLOAD_SIZE] {
        let (content, clock) = self.split();
        let mut out = [0u8; TICK_PAYLOAD_SIZE];
        out[..TICK_RECORD_SIZE].copy_from_slice(bytemuck::bytes_of(&content));
        out[TICK_RECORD_SIZE..].copy_from_slice(bytemuck::bytes_of(&clock));
        out
    }

    /// The command as it went on the wire.
    pub fn sent_command(&self) -> JointCommand {
        JointCommand {
            publish_time_ns: self.publish_time_ns,
            compute_ns: self.compute_ns,
            wake_lateness_ns: self.wake_lateness_ns,
            ..self.command
        }
    }

    /// The record of one tick as the loop saw it.
    pub fn of(t: &crate::runner::Ticked<'_>) -> Self {
        Self::new(t.input, t.produced, t.sent)
    }

    /// The record of one tick: its input, the command it returned, and the command as sent
    /// (whose timing stamps are kept; equal to `produced` where nothing stamps it).
    pub fn new(input: &TickInput<'_>, produced: &JointCommand, sent: &JointCommand) -> Self {
        Self {
            tick: input.tick,
            now_ns: input.now_ns,
            missed_ticks: input.missed_ticks,
            has_state: input.state.is_some() as u64,
            state: input.state.copied().unwrap_or_else(RobotState::zeroed),
            command: *produced,
            publish_time_ns: sent.publish_time_ns,
            compute_ns: sent.compute_ns,
            wake_lateness_ns: sent.wake_lateness_ns,
        }
    }

    /// The recorded state, if the tick had one.
    pub fn state(&self) -> Option<&RobotState> {
        (self.has_state == 1).then_some(&self.state)
    }
}

/// Size of a [`TickRecord`].
pub const TICK_RECORD_SIZE: usize = std::mem::size_of::<TickRecord>();
/// Size of [`ClockStamps`].
pub const CLOCK_STAMPS_SIZE: usize = std::mem::size_of::<ClockStamps>();
/// Size of a tick frame's payload: content then clock.
pub const TICK_PAYLOAD_SIZE: usize = TICK_RECORD_SIZE + CLOCK_STAMPS_SIZE;

/// A field row of a layout, as written in the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldRecord {
    pub name: String,
    pub offset: usize,
    #[serde(rename = "type")]
    pub scalar: String,
    pub count: usize,
}

/// A record layout, as written in the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayoutRecord {
    pub type_name: String,
    pub size: usize,
    pub fields: Vec<FieldRecord>,
}

impl From<&Layout> for LayoutRecord {
    fn from(l: &Layout) -> Self {
        Self {
            type_name: l.type_name.to_string(),
            size: l.size,
            fields: l
                .fields
                .iter()
                .map(|f| FieldRecord {
                    name: f.name.to_string(),
                    offset: f.offset,
                    scalar: f.scalar.name().to_string(),
                    count: f.count,
                })
                .collect(),
        }
    }
}

/// The layouts of this build: RobotState, JointCommand and the TickRecord around them.
pub fn layouts() -> Vec<LayoutRecord> {
    let state = std::mem::offset_of!(TickRecord, state);
    let command = std::mem::offset_of!(TickRecord, command);
    let u64_field = |name: &str, offset| FieldRecord {
        name: name.into(),
        offset,
        scalar: "u64".into(),
        count: 1,
    };
    let nested = |name: &str, offset, l: &Layout| FieldRecord {
        name: name.into(),
        offset,
        scalar: l.type_name.into(),
        count: 1,
    };
    let tick = LayoutRecord {
        type_name: format!("tinker::TickRecord/v{FORMAT_VERSION}"),
        size: TICK_RECORD_SIZE,
        fields: vec![
            u64_field("tick", std::mem::offset_of!(TickRecord, tick)),
            u64_field("now_ns", std::mem::offset_of!(TickRecord, now_ns)),
            u64_field(
                "missed_ticks",
                std::mem::offset_of!(TickRecord, missed_ticks),
            ),
            u64_field("has_state", std::mem::offset_of!(TickRecord, has_state)),
            nested("state", state, &layout::ROBOT_STATE),
            nested("command", command, &layout::JOINT_COMMAND),
            u64_field(
                "publish_time_ns",
                std::mem::offset_of!(TickRecord, publish_time_ns),
            ),
            u64_field("compute_ns", std::mem::offset_of!(TickRecord, compute_ns)),
            u64_field(
                "wake_lateness_ns",
                std::mem::offset_of!(TickRecord, wake_lateness_ns),
            ),
        ],
    };
    let clock_field = |name: &str, offset, scalar: &str| FieldRecord {
        name: name.into(),
        offset,
        scalar: scalar.into(),
        count: 1,
    };
    macro_rules! stamp {
        ($f:ident, $t:literal) => {
            clock_field(stringify!($f), std::mem::offset_of!(ClockStamps, $f), $t)
        };
    }
    let clock = LayoutRecord {
        type_name: format!("tinker::ClockStamps/v{FORMAT_VERSION}"),
        size: CLOCK_STAMPS_SIZE,
        fields: vec![
            stamp!(now_ns, "u64"),
            stamp!(state_sample_time_ns, "u64"),
            stamp!(state_publish_time_ns, "u64"),
            stamp!(command_state_publish_time_ns, "u64"),
            stamp!(command_state_read_time_ns, "u64"),
            stamp!(publish_time_ns, "u64"),
            stamp!(compute_ns, "u64"),
            stamp!(wake_lateness_ns, "u64"),
            stamp!(state_session, "u32"),
            stamp!(command_session, "u32"),
        ],
    };
    vec![
        LayoutRecord::from(&layout::ROBOT_STATE),
        LayoutRecord::from(&layout::JOINT_COMMAND),
        tick,
        clock,
    ]
}
