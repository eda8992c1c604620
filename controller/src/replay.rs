//! Replay: the recorded inputs through a freshly built tick, compared byte for byte with the
//! recorded outputs. The tick is a pure step over (state, clock, internal state) → command, so
//! the same inputs on the same configuration and networks must give the same bytes; any
//! difference is a bug (or a build whose arithmetic differs), and the first one is named down
//! to the field.

use std::path::Path;

use serde::Serialize;
use tinker_shared::layout::JOINT_COMMAND;

use crate::ZeroPolicy;
use crate::onnx::{PolicyError, load_policy_bytes};
use crate::policy::Policy;
use crate::tick::{Controller, TickInput};
use crate::tlog::{KIND_END, KIND_EVENT, KIND_TICK, StreamHeader, TlogError, TlogReader};

/// Why a replay could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    #[error(transparent)]
    Tlog(#[from] TlogError),
    #[error("stream {stream}: policy {slot}: {source}")]
    Policy {
        stream: usize,
        slot: String,
        source: PolicyError,
    },
    #[error("stream {stream}: {what}")]
    Stream { stream: usize, what: String },
}

/// The first difference found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mismatch {
    pub stream: usize,
    pub tick: u64,
    /// The command field that differs first.
    pub field: String,
    pub byte_offset: usize,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplayReport {
    pub ticks: u64,
    pub commands_compared: u64,
    pub mismatches: u64,
    pub streams: usize,
    /// Records the recorder dropped (ring full): such a stream cannot be replayed exactly
    /// past the gap, and is reported rather than compared.
    pub dropped_records: u64,
    /// Streams whose controller was killed before it finished writing (compared up to the cut).
    pub cut_streams: usize,
    /// CRC-32 of every tick frame's content (the record without its wall-clock stamps), in
    /// file order: two lockstep recordings of one scene have the same digest.
    pub content_crc32: String,
    pub first_mismatch: Option<Mismatch>,
}

/// Builds a stream's controller as it ran: configuration, session and the embedded networks.
pub fn controller_for(
    stream: usize,
    header: &StreamHeader,
    blobs: &[Vec<u8>],
) -> Result<Controller, ReplayError> {
    let slot = |name: &str| -> Result<Box<dyn Policy>, ReplayError> {
        let Some(p) = header.policies.iter().find(|p| p.slot == name) else {
            return Ok(Box::new(ZeroPolicy));
        };
        let Some(blob) = p.blob else {
            return Ok(Box::new(ZeroPolicy));
        };
        let bytes = blobs.get(blob).ok_or_else(|| ReplayError::Stream {
            stream,
            what: format!("policy {name} names blob {blob}, which the file does not have"),
        })?;
        let origin = p.path.clone().unwrap_or_else(|| name.into());
        load_policy_bytes(&origin, bytes)
            .map(|(policy, _)| policy)
            .map_err(|source| ReplayError::Policy {
                stream,
                slot: name.into(),
                source,
            })
    };
    let mut controller = Controller::new(header.tick_config.clone(), slot("bskn")?, slot("frn")?);
    let built = controller.observation_layout().version();
    if built != header.observation {
        return Err(ReplayError::Stream {
            stream,
            what: format!(
                "recorded with observation layout version {}; this build reads the recorded BSKN with version {built}, so its ticks cannot be replayed",
                header.observation
            ),
        });
    }
    controller.set_session(header.session);
    Ok(controller)
}

/// Replays a recording file.
pub fn replay_file(path: &Path) -> Result<ReplayReport, ReplayError> {
    let mut reader = TlogReader::open(path)?;
    reader.check_layouts()?;
    let mut controllers = reader
        .header
        .streams
        .iter()
        .enumerate()
        .map(|(i, s)| controller_for(i, s, &reader.blobs))
        .collect::<Result<Vec<_>, _>>()?;
    let mut report = ReplayReport {
        ticks: 0,
        commands_compared: 0,
        mismatches: 0,
        streams: controllers.len(),
        dropped_records: 0,
        cut_streams: 0,
        content_crc32: String::new(),
        first_mismatch: None,
    };
    let mut digest = crc32fast::Hasher::new();
    let mut ended = vec![false; controllers.len()];
    while let Some(frame) = reader.next_frame()? {
        let stream = frame.stream as usize;
        if ended[stream] && frame.kind != KIND_EVENT {
            return Err(ReplayError::Stream {
                stream,
                what: format!("a frame at byte {} after the stream's end", frame.offset),
            });
        }
        match frame.kind {
            KIND_TICK => {
                digest.update(frame.tick_content()?);
                let record = frame.tick()?;
                report.ticks += 1;
                let produced = controllers[stream].tick(&TickInput {
                    state: record.state(),
                    now_ns: record.now_ns,
                    tick: record.tick,
                    missed_ticks: record.missed_ticks,
                });
                report.commands_compared += 1;
                let (a, b) = (
                    bytemuck::bytes_of(&produced),
                    bytemuck::bytes_of(&record.command),
                );
                if let Some(at) = a.iter().zip(b).position(|(x, y)| x != y) {
                    report.mismatches += 1;
                    report.first_mismatch.get_or_insert(Mismatch {
                        stream,
                        tick: record.tick,
                        field: JOINT_COMMAND
                            .field_at(at)
                            .map_or("?".into(), |f| f.name.to_string()),
                        byte_offset: at,
                    });
                }
            }
            KIND_EVENT => {}
            KIND_END => {
                let end = frame.end()?;
                ended[stream] = true;
                report.dropped_records += end.dropped;
                report.cut_streams += end.cut as usize;
            }
            kind => {
                return Err(TlogError::Corrupt {
                    offset: frame.offset,
                    what: format!("unknown frame kind {kind}"),
                }
                .into());
            }
        }
    }
    report.content_crc32 = format!("{:08x}", digest.finalize());
    if let Some(stream) = ended.iter().position(|e| !e) {
        return Err(ReplayError::Stream {
            stream,
            what: "the recording ends without the stream's end frame (the writer was killed, \
                   or the file is truncated)"
                .into(),
        });
    }
    Ok(report)
}
