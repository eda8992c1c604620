//! `--record` for commands that start several controllers (a match's two, an evaluation's or a
//! fault drill's many): each controller records its own part next to the output, and when the
//! command ends the parts are merged into the one `.tlog` the user asked for, a stream per
//! controller run in the order they started.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

use anyhow::Context;
use tinker_controller::tlog;

/// A recording being made of parts.
#[derive(Debug)]
pub struct Recording {
    output: PathBuf,
    parts: PathBuf,
    next: AtomicU32,
}

impl Recording {
    /// Parts go to `<output>.parts/`, removed once merged.
    pub fn new(output: &Path) -> anyhow::Result<Self> {
        let mut parts = output.as_os_str().to_owned();
        parts.push(".parts");
        let parts = PathBuf::from(parts);
        if parts.exists() {
            std::fs::remove_dir_all(&parts)
                .with_context(|| format!("removing the old {}", parts.display()))?;
        }
        std::fs::create_dir_all(&parts).with_context(|| format!("creating {}", parts.display()))?;
        Ok(Self {
            output: output.to_path_buf(),
            parts,
            next: AtomicU32::new(0),
        })
    }

    /// The file the next controller records to (pass as its `--record`).
    pub fn part(&self) -> PathBuf {
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        self.parts.join(format!("{n:05}.tlog"))
    }

    /// The controller flags that record the next part.
    pub fn flags(&self) -> [String; 2] {
        ["--record".into(), self.part().display().to_string()]
    }

    /// Merges the parts written (in order) into the output and removes them; returns the
    /// number of streams.
    pub fn finish(self) -> anyhow::Result<usize> {
        let mut parts: Vec<PathBuf> = std::fs::read_dir(&self.parts)
            .with_context(|| format!("reading {}", self.parts.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "tlog"))
            .collect();
        parts.sort();
        tlog::merge(&parts, &self.output)
            .with_context(|| format!("merging the recording into {}", self.output.display()))?;
        std::fs::remove_dir_all(&self.parts)
            .with_context(|| format!("removing {}", self.parts.display()))?;
        Ok(parts.len())
    }
}
