//! `tinker-controller`: the onboard computer's software, the hard 100 Hz tick.
//!
//! It must run unchanged on the real Tinker, so it depends on `tinker-shared` only and never on
//! the simulator. The tick, the posture state machine, the oscillator and the `RobotIo` boundary
//! arrive with the runtime issue; today the crate holds the posture measurement the simulator's
//! own checks share with it, so "fallen" means one thing everywhere.

pub mod posture;
