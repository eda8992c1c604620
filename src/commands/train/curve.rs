//! A training curve's picture, drawn from its CSV: the reward per step and one more column
//! (the FRN's assist force, the BSKN's goal rate) over env steps — the paper's Fig. 5 and 6 —
//! or several runs' rewards side by side.

use std::path::{Path, PathBuf};

use anyhow::Context;
use tinker_train::run::curve::CurveKind;

/// How a network's curve is drawn.
struct Style {
    title: &'static str,
    runs_title: &'static str,
    y_desc: &'static str,
    /// The column drawn on the right axis, and its label.
    secondary: (usize, &'static str),
}

fn style(kind: CurveKind) -> Style {
    match kind {
        CurveKind::Frn => Style {
            title: "FRN training: mean reward per policy action and assist force",
            runs_title: "FRN training runs",
            y_desc: "mean reward per action",
            secondary: (8, "assist force (N)"),
        },
        CurveKind::Bskn => Style {
            title: "BSKN training: mean reward per step and goal rate",
            runs_title: "BSKN training runs",
            y_desc: "mean reward per step",
            secondary: (7, "share of episodes scoring"),
        },
        CurveKind::Walk => Style {
            title: "Commanded walk training: mean reward per step and fall rate",
            runs_title: "Commanded walk training runs",
            y_desc: "mean reward per step",
            secondary: (7, "share of episodes ending in a fall"),
        },
    }
}

type Points = Vec<(f64, f64)>;

/// Env steps (column 1) against the reward (column 4) and, if asked, against one more column,
/// from every row of `csv` that has them all.
fn read_curve(csv: &Path, secondary: Option<usize>) -> anyhow::Result<(Points, Points)> {
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("reading {}", csv.display()))?;
    let mut reward = Vec::new();
    let mut other = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        let (Some(steps), Some(r)) = (num(1), num(4)) else {
            continue;
        };
        match secondary.map(num) {
            None => reward.push((steps, r)),
            Some(Some(y)) => {
                reward.push((steps, r));
                other.push((steps, y));
            }
            Some(None) => {}
        }
    }
    Ok((reward, other))
}

/// Draws the curve of `kind` in `csv` into `png`.
pub fn plot_curve(kind: CurveKind, csv: &Path, png: &Path) -> anyhow::Result<()> {
    let s = style(kind);
    let (column, label) = s.secondary;
    let (reward, secondary) = read_curve(csv, Some(column))?;
    tinker_lab::plot::training_curve(png, s.title, s.y_desc, &reward, Some((label, &secondary)))
        .with_context(|| format!("writing {}", png.display()))
}

/// The reward curves of several runs of one network on one figure, each labelled by its file's
/// folder and name (a before/after comparison, seeds side by side).
pub fn plot_runs(kind: CurveKind, csvs: &[PathBuf], png: &Path) -> anyhow::Result<()> {
    let mut runs = Vec::new();
    for csv in csvs {
        let (points, _) = read_curve(csv, None)?;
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
    let s = style(kind);
    let runs: Vec<(&str, &[(f64, f64)])> = runs
        .iter()
        .map(|(n, p)| (n.as_str(), p.as_slice()))
        .collect();
    tinker_lab::plot::training_curves(png, s.runs_title, s.y_desc, &runs, None)
        .with_context(|| format!("writing {}", png.display()))
}
