//! A training curve's picture, drawn from its CSV: the reward per step and one more column
//! (the FRN's assist force, the BSKN's goal rate) over env steps — the paper's Fig. 5 and 6.

use std::path::{Path, PathBuf};

use anyhow::Context;
use tinker_train::run::curve::CurveKind;

/// Draws the curve of `kind` in `csv` into `png`.
pub fn plot_curve(kind: CurveKind, csv: &Path, png: &Path) -> anyhow::Result<()> {
    match kind {
        CurveKind::Frn => plot_csv(
            csv,
            png,
            "FRN training: mean reward per policy action and assist force",
            "mean reward per action",
            (8, "assist force (N)"),
        ),
        CurveKind::Bskn => plot_csv(
            csv,
            png,
            "BSKN training: mean reward per step and goal rate",
            "mean reward per step",
            (7, "share of episodes scoring"),
        ),
    }
}

/// A training curve PNG from its CSV: the reward (column 4) and one secondary column (index,
/// label) over env steps (column 1).
fn plot_csv(
    csv: &Path,
    png: &Path,
    title: &str,
    y_desc: &str,
    (column, label): (usize, &str),
) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut reward = Vec::new();
    let mut secondary = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        if let (Some(steps), Some(r), Some(y)) = (num(1), num(4), num(column)) {
            reward.push((steps, r));
            secondary.push((steps, y));
        }
    }
    crate::plot::training_curve(png, title, y_desc, &reward, Some((label, &secondary)))
        .with_context(|| format!("writing {}", png.display()))
}

/// The reward curves of several runs of one network on one figure, each labelled by its file's
/// folder and name (a before/after comparison, seeds side by side).
pub fn plot_runs(kind: CurveKind, csvs: &[PathBuf], png: &Path) -> anyhow::Result<()> {
    let mut runs = Vec::new();
    for csv in csvs {
        let text =
            std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
        let points: Vec<(f64, f64)> = text
            .lines()
            .skip(1)
            .filter_map(|line| {
                let f: Vec<&str> = line.split(',').collect();
                let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
                Some((num(1)?, num(4)?))
            })
            .collect();
        // The folder and the file: runs of one recipe often differ only in their folder.
        let stem = csv.file_stem().map(|s| s.to_string_lossy().into_owned());
        let folder = csv
            .parent()
            .and_then(|p| p.file_name())
            .map(|s| s.to_string_lossy().into_owned());
        let name = match (folder, stem) {
            (Some(d), Some(f)) => format!("{d}/{f}"),
            (_, f) => f.unwrap_or_default(),
        };
        runs.push((name, points));
    }
    let (title, y_desc) = match kind {
        CurveKind::Frn => ("FRN training runs", "mean reward per action"),
        CurveKind::Bskn => ("BSKN training runs", "mean reward per step"),
    };
    let runs: Vec<(&str, &[(f64, f64)])> = runs
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    crate::plot::training_curves(png, title, y_desc, &runs, None)
        .with_context(|| format!("writing {}", png.display()))
}
