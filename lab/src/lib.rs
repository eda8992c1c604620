//! The lab: starts, watches and judges Tinker's real processes. The `tinker` command line is a
//! thin shell over this crate — every command that runs the simulator and the controller as
//! processes (a run, a match, the fault suite, the recovery evaluation, the latency benchmarks)
//! or analyses what they left (falls in a recording, plots) lives here, with its options as a
//! plain struct and its result as a typed report.

pub mod bench;
pub mod eval;
pub mod falls;
pub mod faults;
pub mod live_view;
pub mod load;
pub mod machine;
pub mod options;
pub mod plot;
pub mod record;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod run;
pub mod sim_process;
pub mod soak;
pub mod soccer_match;
pub mod stats;
pub mod supervisor;
pub mod switches;

pub use options::SimFiles;
