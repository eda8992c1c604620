//! `tinker-shared`: what the simulator (or the hardware bridge) and the controller agree on.
//!
//! Nothing here needs rapier, a network or an allocator in steady state: the controller links this
//! crate on the real robot. Today it holds the joint table; the wire messages join it next.

pub mod joints;

pub use joints::{JOINTS, JOINTS_PER_LEG, JointKind, JointSpec, NUM_JOINTS, Side};
