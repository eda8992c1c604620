//! Reading a recording, every error naming the byte it happened at.

use std::io::Read;
use std::path::{Path, PathBuf};

use super::record::{ClockStamps, TICK_PAYLOAD_SIZE, TICK_RECORD_SIZE, TickRecord, layouts};
use super::{
    FORMAT_VERSION, Header, KIND_END, KIND_EVENT, KIND_TICK, MAGIC, MAX_BLOB, MAX_END, MAX_HEADER,
    StreamEnd, TlogError,
};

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
