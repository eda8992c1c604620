//! `tinker-shared`: what the simulator (or the hardware bridge) and the controller agree on.
//!
//! Nothing here needs rapier, a network or an allocator in steady state: the controller links this
//! crate on the real robot. It holds the joint table, the two wire messages, the service names,
//! the iceoryx2 transport of both ends, the loop's clock and the raw fall rule both sides apply.

pub mod clock;
pub mod fall;
pub mod joints;
pub mod layout;
pub mod messages;
pub mod services;
pub mod transport;

pub use joints::{JOINTS, JOINTS_PER_LEG, JointKind, JointSpec, NUM_JOINTS, Side};
pub use messages::{JointCommand, LAYOUT_VERSION, RobotState};
