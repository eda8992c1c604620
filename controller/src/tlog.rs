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
//! then those fields as [`ClockStamps`]; an `End` frame's is a JSON [`StreamEnd`]. The header holds, per stream (one controller run), the tick configuration,
//! the session id and the policies — their ONNX files embedded as blobs, so a replay runs the
//! very networks that ran — and the byte layouts of every record, so the file can be read
//! without this source.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use bytemuck::{Pod, Zeroable};
use serde::{Deserialize, Serialize};
use tinker_shared::layout::{self, Layout};
use tinker_shared::{JointCommand, RobotState};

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
        Self {
            tick: t.input.tick,
            now_ns: t.input.now_ns,
            missed_ticks: t.input.missed_ticks,
            has_state: t.input.state.is_some() as u64,
            state: t.input.state.copied().unwrap_or_else(RobotState::zeroed),
            command: *t.produced,
            publish_time_ns: t.sent.publish_time_ns,
            compute_ns: t.sent.compute_ns,
            wake_lateness_ns: t.sent.wake_lateness_ns,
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
}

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

/// A frame as read: where it starts, its kind, stream and payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub offset: u64,
    pub kind: u8,
    pub stream: u8,
    pub payload: Vec<u8>,
}

impl Frame {
    /// The payload as a tick record (content and clock joined).
    pub fn tick(&self) -> Result<TickRecord, TlogError> {
        let content = self.tick_content()?;
        let clock: ClockStamps = bytemuck::pod_read_unaligned(&self.payload[TICK_RECORD_SIZE..]);
        Ok(TickRecord::join(
            &bytemuck::pod_read_unaligned(content),
            &clock,
        ))
    }

    /// A tick frame's content bytes: the record with its clock fields zeroed. Two lockstep
    /// runs of one scene have the same content, frame for frame.
    pub fn tick_content(&self) -> Result<&[u8], TlogError> {
        if self.kind != KIND_TICK || self.payload.len() != TICK_PAYLOAD_SIZE {
            return Err(TlogError::Corrupt {
                offset: self.offset,
                what: format!(
                    "a frame of kind {} and {} bytes where a tick frame ({TICK_PAYLOAD_SIZE} \
                     bytes) belongs",
                    self.kind,
                    self.payload.len()
                ),
            });
        }
        Ok(&self.payload[..TICK_RECORD_SIZE])
    }

    /// The payload as a stream's end.
    pub fn end(&self) -> Result<StreamEnd, TlogError> {
        serde_json::from_slice(&self.payload).map_err(|e| TlogError::Corrupt {
            offset: self.offset,
            what: format!("an end frame that is not JSON ({e})"),
        })
    }
}

/// Writes the file header (magic, version, JSON, blobs).
pub fn write_header(
    out: &mut impl Write,
    header: &Header,
    blobs: &[Vec<u8>],
) -> std::io::Result<()> {
    let json = serde_json::to_vec(header).map_err(std::io::Error::other)?;
    out.write_all(MAGIC)?;
    out.write_all(&FORMAT_VERSION.to_le_bytes())?;
    out.write_all(&(json.len() as u32).to_le_bytes())?;
    out.write_all(&json)?;
    for b in blobs {
        out.write_all(b)?;
    }
    Ok(())
}

/// Writes one frame.
pub fn write_frame(
    out: &mut impl Write,
    kind: u8,
    stream: u8,
    payload: &[u8],
) -> std::io::Result<()> {
    let tag = [kind, stream, 0, 0];
    let mut crc = crc32fast::Hasher::new();
    crc.update(&tag);
    crc.update(payload);
    out.write_all(&(payload.len() as u32).to_le_bytes())?;
    out.write_all(&tag)?;
    out.write_all(payload)?;
    out.write_all(&crc.finalize().to_le_bytes())
}

/// Reads a `.tlog` front to back, knowing at every byte where it is.
pub struct TlogReader<R: Read> {
    input: R,
    /// Names the file in I/O errors.
    path: PathBuf,
    offset: u64,
    remaining: u64,
    pub header: Header,
    pub blobs: Vec<Vec<u8>>,
}

impl TlogReader<std::io::BufReader<std::fs::File>> {
    /// Opens a file and reads its header; the frames follow with [`TlogReader::next_frame`].
    pub fn open(path: &Path) -> Result<Self, TlogError> {
        let io = |source| TlogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        Self::new(std::io::BufReader::new(file), len, path)
    }
}

impl<R: Read> TlogReader<R> {
    /// Reads the header from `input` of `len` bytes; `path` names it in errors.
    pub fn new(input: R, len: u64, path: &Path) -> Result<Self, TlogError> {
        let mut r = Self {
            input,
            path: path.to_path_buf(),
            offset: 0,
            remaining: len,
            header: Header {
                writer: String::new(),
                streams: Vec::new(),
                layouts: Vec::new(),
                blobs: Vec::new(),
            },
            blobs: Vec::new(),
        };
        let magic = r.take(8, "the magic bytes")?;
        if magic != MAGIC {
            return Err(TlogError::Magic { found: magic });
        }
        let version = r.u32("the format version")?;
        if version != FORMAT_VERSION {
            return Err(TlogError::Version { found: version });
        }
        let at = r.offset;
        let header_len = r.u32("the header length")?;
        if header_len > MAX_HEADER {
            return Err(TlogError::Corrupt {
                offset: at,
                what: format!("a header length of {header_len} bytes"),
            });
        }
        let json = r.take(header_len as u64, "the header")?;
        r.header = serde_json::from_slice(&json).map_err(|e| TlogError::Header(e.to_string()))?;
        for b in r.header.blobs.clone() {
            if b.len > MAX_BLOB {
                return Err(TlogError::Header(format!(
                    "blob {} of {} bytes",
                    b.name, b.len
                )));
            }
            let bytes = r.take(b.len, "an embedded policy")?;
            r.blobs.push(bytes);
        }
        Ok(r)
    }

    /// Checks the recording's layouts against this build's: a replay needs the very bytes.
    pub fn check_layouts(&self) -> Result<(), TlogError> {
        let ours = layouts();
        for l in &ours {
            match self
                .header
                .layouts
                .iter()
                .find(|r| r.type_name == l.type_name)
            {
                Some(r) if r == l => {}
                Some(r) => {
                    return Err(TlogError::Layout {
                        name: l.type_name.clone(),
                        detail: format!("{} bytes there, {} here", r.size, l.size),
                    });
                }
                None => {
                    return Err(TlogError::Layout {
                        name: l.type_name.clone(),
                        detail: "the recording does not have it".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// The next frame, or `None` at a clean end of file.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, TlogError> {
        if self.remaining == 0 {
            return Ok(None);
        }
        let offset = self.offset;
        let len = self.u32("a frame length")?;
        let limit = (TICK_PAYLOAD_SIZE as u32).max(MAX_END);
        if len > limit {
            return Err(TlogError::Corrupt {
                offset,
                what: format!("a frame length of {len} bytes (at most {limit})"),
            });
        }
        let tag = self.take(4, "a frame tag")?;
        let payload = self.take(len as u64, "a frame payload")?;
        let crc = self.u32("a frame checksum")?;
        let mut h = crc32fast::Hasher::new();
        h.update(&tag);
        h.update(&payload);
        if h.finalize() != crc {
            return Err(TlogError::Corrupt {
                offset,
                what: "the frame's checksum does not match its bytes".into(),
            });
        }
        let (kind, stream) = (tag[0], tag[1]);
        if !matches!(kind, KIND_TICK | KIND_END | KIND_EVENT) {
            return Err(TlogError::Corrupt {
                offset,
                what: format!("unknown frame kind {kind}"),
            });
        }
        if stream as usize >= self.header.streams.len() {
            return Err(TlogError::Corrupt {
                offset,
                what: format!(
                    "stream {stream}, but the header has {}",
                    self.header.streams.len()
                ),
            });
        }
        Ok(Some(Frame {
            offset,
            kind,
            stream,
            payload,
        }))
    }

    fn take(&mut self, n: u64, what: &'static str) -> Result<Vec<u8>, TlogError> {
        if n > self.remaining {
            return Err(TlogError::Truncated {
                offset: self.offset,
                what,
                needed: n,
                available: self.remaining,
            });
        }
        let mut buf = vec![0u8; n as usize];
        self.input
            .read_exact(&mut buf)
            .map_err(|source| TlogError::Io {
                path: self.path.clone(),
                source,
            })?;
        self.offset += n;
        self.remaining -= n;
        Ok(buf)
    }

    fn u32(&mut self, what: &'static str) -> Result<u32, TlogError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// Appends an event frame (JSON) to a finished recording.
pub fn append_event(path: &Path, event: &serde_json::Value) -> Result<(), TlogError> {
    let io = |source| TlogError::Io {
        path: path.to_path_buf(),
        source,
    };
    let json = serde_json::to_vec(event).map_err(|e| io(std::io::Error::other(e)))?;
    if json.len() as u32 > MAX_END {
        return Err(TlogError::Header(format!(
            "an event of {} bytes",
            json.len()
        )));
    }
    let mut out = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(io)?;
    write_frame(&mut out, KIND_EVENT, 0, &json).map_err(io)?;
    out.flush().map_err(io)
}

/// Merges recordings into one file, their streams in order (a match's two controllers, an
/// evaluation's trials). Frames are copied as they are, re-numbered to their new stream; a
/// file cut short (its controller was killed) keeps its whole frames and gets an end frame
/// that says `cut`. Any other damage is an error.
pub fn merge(inputs: &[PathBuf], output: &Path) -> Result<(), TlogError> {
    let mut readers = Vec::new();
    let mut header = Header {
        writer: String::new(),
        streams: Vec::new(),
        layouts: layouts(),
        blobs: Vec::new(),
    };
    let mut blobs = Vec::new();
    for path in inputs {
        let r = TlogReader::open(path)?;
        r.check_layouts()?;
        header.writer = r.header.writer.clone();
        let base = header.blobs.len();
        for mut s in r.header.streams.clone() {
            for p in &mut s.policies {
                p.blob = p.blob.map(|b| b + base);
            }
            header.streams.push(s);
        }
        header.blobs.extend(r.header.blobs.iter().cloned());
        blobs.extend(r.blobs.iter().cloned());
        readers.push(r);
    }
    if header.streams.len() > u8::MAX as usize + 1 {
        return Err(TlogError::Header(format!(
            "{} streams (at most 256 per file)",
            header.streams.len()
        )));
    }
    let io = |source| TlogError::Io {
        path: output.to_path_buf(),
        source,
    };
    let mut out = std::io::BufWriter::new(std::fs::File::create(output).map_err(io)?);
    write_header(&mut out, &header, &blobs).map_err(io)?;
    let mut base = 0usize;
    for mut r in readers {
        let streams = r.header.streams.len();
        let mut ticks = vec![0u64; streams];
        let mut ended = vec![false; streams];
        loop {
            match r.next_frame() {
                Ok(Some(f)) => {
                    let s = f.stream as usize;
                    ended[s] |= f.kind == KIND_END;
                    ticks[s] += (f.kind == KIND_TICK) as u64;
                    write_frame(&mut out, f.kind, (base + s) as u8, &f.payload).map_err(io)?;
                }
                Ok(None) | Err(TlogError::Truncated { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        // A killed controller leaves its file cut short: keep what it wrote and say so.
        for s in (0..streams).filter(|s| !ended[*s]) {
            let end = StreamEnd {
                ticks: ticks[s],
                dropped: 0,
                cut: true,
            };
            let json = serde_json::to_vec(&end).map_err(|e| io(std::io::Error::other(e)))?;
            write_frame(&mut out, KIND_END, (base + s) as u8, &json).map_err(io)?;
        }
        base += streams;
    }
    out.flush().map_err(io)
}
