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

/// Converts a recording into a Rerun `.rrd` (needs the `rerun` feature).
pub fn to_rrd(tlog: &Path, rrd: &Path, sim: &crate::SimFiles) -> anyhow::Result<()> {
    #[cfg(feature = "rerun")]
    {
        let model = sim.load_model()?;
        let summary = crate::rrd::convert(tlog, rrd, &model, &tinker_sim::FieldSpec::default())?;
        eprintln!(
            "wrote {} ({} streams, {} ticks): open it with `rerun {}`",
            rrd.display(),
            summary.streams,
            summary.ticks,
            rrd.display()
        );
        Ok(())
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (tlog, sim);
        anyhow::bail!(
            "cannot write {}: this tinker was built without Rerun; build it with \
             `cargo build --release --features rerun`",
            rrd.display()
        )
    }
}

/// Where a run asked for `--rrd` (and maybe `--record`) records: the `--record` file, else a
/// scratch `.tlog` beside the `.rrd`, removed after the conversion (the bool).
pub fn tlog_for(record: &Option<PathBuf>, rrd: &Option<PathBuf>) -> Option<(PathBuf, bool)> {
    match (record, rrd) {
        (Some(r), _) => Some((r.clone(), false)),
        (None, Some(rrd)) => Some((rrd.with_extension("rrd.tlog"), true)),
        (None, None) => None,
    }
}

/// After a run: the `.rrd`, if asked for, and the scratch recording removed.
pub fn finish_rrd(
    tlog: Option<(PathBuf, bool)>,
    rrd: &Option<PathBuf>,
    sim: &crate::SimFiles,
) -> anyhow::Result<()> {
    if let (Some((tlog, scratch)), Some(rrd)) = (tlog, rrd) {
        let result = to_rrd(&tlog, rrd, sim);
        if scratch {
            std::fs::remove_file(&tlog).ok();
        }
        result?;
    }
    Ok(())
}
