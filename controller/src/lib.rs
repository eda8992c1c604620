//! `tinker-controller`: the onboard computer's software, the hard 100 Hz tick.
//!
//! It must run unchanged on the real Tinker, so it depends on `tinker-shared` only and never on
//! the simulator or the trainer. The tick ([`tick::Controller`]) is a pure step over
//! (state, clock, internal state) → command; the clock and the transport sit outside it.

pub mod app;
pub mod getup;
pub mod io;
pub mod mirror;
pub mod mlp;
pub mod observation;
pub mod onnx;
pub mod oscillator;
pub mod plan;
pub mod policy;
pub mod posture;
pub mod recorder;
pub mod replay;
pub mod retry;
pub mod runner;
pub mod safety;
pub mod tick;
pub mod tlog;
pub mod walk_command;
pub mod wide;

pub use policy::{Policy, ZeroPolicy};
pub use tick::{Controller, TickConfig, TickInput, TickStats};
