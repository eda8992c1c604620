//! The hardware boundary: the one small trait the control loop talks to.
//!
//! The loop reads the newest `RobotState` and writes a `JointCommand`; whether a simulator over
//! iceoryx2, the real robot's bridge, or a test double sits behind it is not its business.

use tinker_shared::{JointCommand, RobotState};

use tinker_shared::transport::{ControllerPorts, TransportError};

/// What the controller needs from the robot.
pub trait RobotIo {
    /// The newest state that arrived since the last call (`None` if nothing new).
    fn read_state(&mut self) -> Result<Option<RobotState>, TransportError>;
    /// Sends a command.
    fn write_command(&mut self, command: &JointCommand) -> Result<(), TransportError>;
    /// States that arrived but were displaced by newer ones before being read (counted, not lost
    /// silently).
    fn skipped_states(&self) -> u64 {
        0
    }
    /// Every state taken off the queue, including ones a newer state displaced within one read.
    fn received_states(&self) -> u64 {
        0
    }
}

impl RobotIo for ControllerPorts {
    fn read_state(&mut self) -> Result<Option<RobotState>, TransportError> {
        self.newest_state()
    }

    fn write_command(&mut self, command: &JointCommand) -> Result<(), TransportError> {
        self.send_command(command)
    }

    fn skipped_states(&self) -> u64 {
        self.state_seq.gaps
    }

    fn received_states(&self) -> u64 {
        self.state_seq.received
    }
}
