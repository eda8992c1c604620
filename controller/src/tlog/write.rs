//! Writing a recording: the header, frames, events, and merging parts into one file.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::read::TlogReader;
use super::record::layouts;
use super::{
    FORMAT_VERSION, Header, KIND_END, KIND_EVENT, KIND_TICK, MAGIC, MAX_END, StreamEnd, TlogError,
};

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

/// Writes one frame whose payload is `value` as JSON (end frames, events).
pub fn write_json_frame(
    out: &mut impl Write,
    kind: u8,
    stream: u8,
    value: &impl serde::Serialize,
) -> std::io::Result<()> {
    let json = serde_json::to_vec(value).map_err(std::io::Error::other)?;
    write_frame(out, kind, stream, &json)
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
            write_json_frame(&mut out, KIND_END, (base + s) as u8, &end).map_err(io)?;
        }
        base += streams;
    }
    out.flush().map_err(io)
}
