//! A training curve's picture, drawn from its CSV: the reward per step and one more column
//! (the FRN's assist force, the BSKN's goal rate) over env steps — the paper's Fig. 5 and 6.

use std::path::Path;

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
