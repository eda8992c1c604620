//! Recording off the real-time path: the tick hands each [`TickRecord`] to a wait-free
//! single-producer ring (`rtrb`: no lock, no allocation, no system call on push) and a writer
//! thread drains it to the `.tlog` file. When the disk falls behind and the ring is full, the
//! record is dropped and counted — the tick never waits for the disk — and the count is written
//! in the stream's end frame, so a replay knows the file is incomplete.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use crate::tlog::{
    self, Header, KIND_END, KIND_TICK, StreamEnd, StreamHeader, TickRecord, TlogError,
};

/// Ring capacity: 10 s of ticks at 100 Hz (~1.1 MB), ample for a writer that wakes every 5 ms.
pub const RING_TICKS: usize = 1000;
/// How long the writer sleeps when the ring is empty.
const WRITER_NAP: Duration = Duration::from_millis(5);

/// The real-time side: push one record per tick.
pub struct Recorder {
    ring: rtrb::Producer<TickRecord>,
    dropped: u64,
    done: Arc<AtomicBool>,
    /// The writer thread; it hands back its count and its (flushed) file when done.
    writer: Option<JoinHandle<Result<(u64, File), TlogError>>>,
    path: PathBuf,
}

impl Recorder {
    /// Creates the file, writes its header (one stream; policies as blobs) and starts the writer.
    pub fn create(
        path: &Path,
        stream: StreamHeader,
        blobs: Vec<Vec<u8>>,
    ) -> Result<Self, TlogError> {
        let io = |source| TlogError::Io {
            path: path.to_path_buf(),
            source,
        };
        let header = Header {
            writer: format!("tinker-controller {}", env!("CARGO_PKG_VERSION")),
            streams: vec![stream],
            layouts: tlog::layouts(),
            blobs: blobs
                .iter()
                .enumerate()
                .map(|(i, b)| tlog::BlobRecord {
                    name: format!("policy-{i}.onnx"),
                    len: b.len() as u64,
                })
                .collect(),
        };
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        tlog::write_header(&mut out, &header, &blobs).map_err(io)?;
        let (ring, mut drain) = rtrb::RingBuffer::<TickRecord>::new(RING_TICKS);
        let done = Arc::new(AtomicBool::new(false));
        let finished = Arc::clone(&done);
        let file = path.to_path_buf();
        let writer = std::thread::Builder::new()
            .name("tlog-writer".into())
            .spawn(move || -> Result<(u64, File), TlogError> {
                let io = |source| TlogError::Io {
                    path: file.clone(),
                    source,
                };
                let mut written = 0u64;
                loop {
                    // Read the flag before draining: what was pushed before it was set is
                    // drained in this pass.
                    let last = finished.load(Ordering::Acquire);
                    while let Ok(record) = drain.pop() {
                        tlog::write_frame(&mut out, KIND_TICK, 0, &record.payload()).map_err(io)?;
                        written += 1;
                    }
                    if last {
                        let file = out.into_inner().map_err(|e| io(e.into_error()))?;
                        return Ok((written, file));
                    }
                    std::thread::sleep(WRITER_NAP);
                }
            })
            .map_err(io)?;
        Ok(Self {
            ring,
            dropped: 0,
            done,
            writer: Some(writer),
            path: path.to_path_buf(),
        })
    }

    /// Hands one record to the writer; if the ring is full it is dropped and counted.
    pub fn push(&mut self, record: TickRecord) {
        if self.ring.push(record).is_err() {
            self.dropped += 1;
        }
    }

    /// Records dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Drains the ring, writes the end frame and closes the file.
    pub fn finish(mut self) -> Result<StreamEnd, TlogError> {
        self.done.store(true, Ordering::Release);
        let (written, mut out) = match self.writer.take().map(JoinHandle::join) {
            Some(Ok(r)) => r?,
            Some(Err(_)) | None => {
                return Err(TlogError::Corrupt {
                    offset: 0,
                    what: format!("the writer thread of {} panicked", self.path.display()),
                });
            }
        };
        let end = StreamEnd {
            ticks: written,
            dropped: self.dropped,
            cut: false,
        };
        tlog::write_json_frame(&mut out, KIND_END, 0, &end).map_err(|source| TlogError::Io {
            path: self.path.clone(),
            source,
        })?;
        Ok(end)
    }
}

impl Drop for Recorder {
    /// A recorder dropped without `finish` (an error path) still stops its writer.
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}
