//! The `.tlog` recording format: what the controller saw and said, tick by tick, in a file that
//! describes itself.
//!
//! ```text
//! file   := MAGIC (8 bytes "TINKTLOG") | version u32 | header_len u32 | header (JSON)
//!           | blob* (the header's `blobs`, raw, in order) | frame*
//! frame  := len u32 | kind u8 | stream u8 | reserved u16 | payload[len] | crc32 u32
//! ```
//! All integers little-endian. The CRC (IEEE) covers kind, stream, reserved and payload, so a
//! flipped bit anywhere in a frame is found and named by its offset. A `Tick` frame's payload is
//! one [`TickRecord`] with its wall-clock fields zeroed (its bytes exactly: `Pod`, no padding),
//! then those fields as [`ClockStamps`]; an `End` frame's is a JSON [`StreamEnd`]. The header
//! holds, per stream (one controller run), the tick configuration, the session id and the
//! policies — their ONNX files embedded as blobs, so a replay runs the
//! very networks that ran — and the byte layouts of every record, so the file can be read
//! without this source.
//!
//! `record.rs` holds the tick record and the layouts, `read.rs` the reader, `write.rs` the
//! writers and the merge.

mod read;
mod record;
mod write;

pub use read::{Frame, TlogReader};
pub use record::{
    CLOCK_STAMPS_SIZE, ClockStamps, FieldRecord, LayoutRecord, TICK_PAYLOAD_SIZE, TICK_RECORD_SIZE,
    TickRecord, layouts,
};
pub use write::{append_event, merge, write_frame, write_header, write_json_frame};

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::observation::ObservationLayout;
use crate::tick::TickConfig;

pub const MAGIC: &[u8; 8] = b"TINKTLOG";
/// Bumped whenever the framing, the header's meaning or [`TickRecord`] changes.
pub const FORMAT_VERSION: u32 = 1;
/// Frame kinds.
pub const KIND_TICK: u8 = 1;
pub const KIND_END: u8 = 2;
/// A JSON event of the run the controllers could not see (a match's goals), appended by the
/// command that ran it; a replay skips it.
pub const KIND_EVENT: u8 = 3;
/// A header larger than this is not a header (a corrupted length).
const MAX_HEADER: u32 = 1 << 20;
/// An `End` payload larger than this is corrupt.
const MAX_END: u32 = 1 << 16;
/// A blob larger than this is corrupt (the policies are ~100 KB).
const MAX_BLOB: u64 = 64 << 20;

/// A policy slot as recorded: what was loaded and, if a file, its bytes (blob index).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyRecord {
    /// "bskn" or "frn".
    pub slot: String,
    /// What the controller said it loaded ("zero residual", or the path and runtime).
    pub name: String,
    /// The path the ONNX file was loaded from, if any.
    pub path: Option<PathBuf>,
    /// Index into the header's blobs of the file's bytes; `None` for the zero residual.
    pub blob: Option<usize>,
}

/// One controller run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StreamHeader {
    /// Robot id (the services tinker/<id>/…).
    pub robot: String,
    /// The session id every command carried.
    pub session: u32,
    pub lockstep: bool,
    pub tick_config: TickConfig,
    pub policies: Vec<PolicyRecord>,
    /// The controller's command line, for the curious.
    pub command_line: Vec<String>,
    /// The BSKN's observation layout version ([`ObservationLayout::version`]; files from before
    /// the field have 1, the 58 values).
    #[serde(default = "first_observation")]
    pub observation: u32,
}

fn first_observation() -> u32 {
    ObservationLayout::Base.version()
}

/// A policy slot to record: its slot name ("bskn", "frn"), what was loaded, and the file (path
/// and bytes) it came from, if any.
#[derive(Debug, Clone, Copy)]
pub struct PolicySource<'a> {
    pub slot: &'a str,
    pub name: &'a str,
    pub file: Option<(&'a Path, &'a [u8])>,
}

impl StreamHeader {
    /// The header of one controller run and the blobs it names (the policy files, in slot
    /// order), the BSKN reading `observation`; the command line is this process's.
    pub fn new(
        robot: &str,
        session: u32,
        lockstep: bool,
        tick_config: &TickConfig,
        policies: &[PolicySource<'_>],
        observation: ObservationLayout,
    ) -> (Self, Vec<Vec<u8>>) {
        let mut blobs = Vec::new();
        let policies = policies
            .iter()
            .map(|p| PolicyRecord {
                slot: p.slot.to_string(),
                name: p.name.to_string(),
                path: p.file.map(|(path, _)| path.to_path_buf()),
                blob: p.file.map(|(_, bytes)| {
                    blobs.push(bytes.to_vec());
                    blobs.len() - 1
                }),
            })
            .collect();
        let header = Self {
            robot: robot.to_string(),
            session,
            lockstep,
            tick_config: tick_config.clone(),
            policies,
            command_line: std::env::args().collect(),
            observation: observation.version(),
        };
        (header, blobs)
    }
}

/// A blob's name and length in the header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlobRecord {
    pub name: String,
    pub len: u64,
}

/// The file header.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// What wrote the file ("tinker-controller 0.1.0").
    pub writer: String,
    pub streams: Vec<StreamHeader>,
    pub layouts: Vec<LayoutRecord>,
    pub blobs: Vec<BlobRecord>,
}

/// How a stream ended: the writer's own count, so a reader knows whether it has everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StreamEnd {
    /// Tick records written.
    pub ticks: u64,
    /// Tick records the tick could not hand to the writer (ring full): counted, never silent.
    pub dropped: u64,
    /// The writer never finished (its process was killed): the frames up to the cut are kept,
    /// and this end frame was written by [`merge`], not by the recorder.
    #[serde(default)]
    pub cut: bool,
}

/// Why a recording could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TlogError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("not a .tlog file: the first bytes are {found:?}, not \"TINKTLOG\"")]
    Magic { found: Vec<u8> },
    #[error("format version {found} (this build reads version {FORMAT_VERSION})")]
    Version { found: u32 },
    #[error("truncated at byte {offset}: {what} needs {needed} bytes, {available} left")]
    Truncated {
        offset: u64,
        what: &'static str,
        needed: u64,
        available: u64,
    },
    #[error("corrupt at byte {offset}: {what}")]
    Corrupt { offset: u64, what: String },
    #[error("the header at byte 16 is not valid: {0}")]
    Header(String),
    #[error("the recording's {name} layout differs from this build's ({detail})")]
    Layout { name: String, detail: String },
}
