//! Latency benchmarks: the state → command round trip through the real processes, and the
//! transport ping-pong they are compared against.

pub mod latency;
pub mod physics;
pub mod pingpong;
