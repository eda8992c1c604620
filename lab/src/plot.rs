//! The PNG figures the commands write, drawn one way: the same font (shipped, so a machine without
//! fonts draws the same picture), the same size and the same palette.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;

/// Width and height of every figure, px.
const SIZE: (u32, u32) = (1400, 900);

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the shipped font as "sans-serif" once per process.
fn register_font() -> anyhow::Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    anyhow::ensure!(ok, "cannot register the plot font");
    Ok(())
}

/// A blank figure of the house size at `path`, font registered.
pub fn figure(
    path: &Path,
) -> anyhow::Result<DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>> {
    register_font()?;
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    Ok(root)
}

/// The legend every figure uses: boxed, translucent, the shipped font.
pub fn legend<'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, CT>,
    position: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

/// A histogram of `values` with a Gaussian-kernel density curve (Silverman bandwidth) scaled to
/// the counts, and the mean marked — the paper's recovery-time figure.
pub fn histogram(path: &Path, title: &str, x_desc: &str, values: &[f64]) -> anyhow::Result<()> {
    let root = figure(path)?;
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n.max(1) as f64;
    let max = values.iter().cloned().fold(0.0f64, f64::max);
    let x_max = (max * 1.15).max(0.5);
    let bins = 20usize;
    let width = x_max / bins as f64;
    let mut counts = vec![0u32; bins];
    for v in values {
        counts[((v / width) as usize).min(bins - 1)] += 1;
    }
    let y_max = (counts.iter().copied().max().unwrap_or(1) as f64 * 1.25).max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("trials")
        .label_style(("sans-serif", 18))
        .draw()?;
    let bar = Palette99::pick(0).mix(0.6);
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = i as f64 * width;
            Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], bar.filled())
        }))?
        .label(format!("{n} trials"))
        .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], bar.filled()));
    if n >= 2 {
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let h = (1.06 * var.sqrt() * (n as f64).powf(-0.2)).max(width / 4.0);
        // Expected trials per bin: n · width · (1 / (n h √2π)) Σ exp(…).
        let scale = width / (h * (2.0 * std::f64::consts::PI).sqrt());
        let density = (0..=400).map(|i| {
            let x = x_max * i as f64 / 400.0;
            let d: f64 = values
                .iter()
                .map(|v| (-0.5 * ((x - v) / h).powi(2)).exp())
                .sum();
            (x, d * scale)
        });
        let line = Palette99::pick(1).to_rgba();
        chart
            .draw_series(LineSeries::new(density, line.stroke_width(3)))?
            .label("density (Gaussian kernel)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], line.stroke_width(3))
            });
    }
    if n >= 1 {
        let red = RED.stroke_width(3);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(mean, 0.0), (mean, y_max)],
                10,
                6,
                red,
            ))?
            .label(format!("mean {mean:.3}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red));
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    root.present()?;
    Ok(())
}

/// A moving average over ±10 iterations, the line to read.
fn moving_average(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    (0..points.len())
        .map(|i| {
            let w = &points[i.saturating_sub(10)..(i + 11).min(points.len())];
            (
                points[i].0,
                w.iter().map(|p| p.1).sum::<f64>() / w.len() as f64,
            )
        })
        .collect()
}

/// A training curve: a reward (`y_desc`) against environment steps, and a second quantity
/// (the assist force, the goal rate) on the right axis — the paper's Fig. 5 and 6. Both are
/// drawn as moving averages, the reward over its raw line.
pub fn training_curve(
    path: &Path,
    title: &str,
    y_desc: &str,
    points: &[(f64, f64)],
    secondary: Option<(&str, &[(f64, f64)])>,
) -> anyhow::Result<()> {
    let label = format!("{y_desc} (moving average of 21 iterations)");
    training_curves(path, title, y_desc, &[(label.as_str(), points)], secondary)
}

/// Several runs' rewards on one training figure (each a moving average over its raw line, in
/// its own colour), with an optional second quantity on the right axis.
pub fn training_curves(
    path: &Path,
    title: &str,
    y_desc: &str,
    runs: &[(&str, &[(f64, f64)])],
    secondary: Option<(&str, &[(f64, f64)])>,
) -> anyhow::Result<()> {
    let root = figure(path)?;
    let all = || runs.iter().flat_map(|(_, p)| p.iter());
    let x_max = all().map(|p| p.0).fold(1.0, f64::max);
    let (y_min, y_max) = all()
        .map(|p| p.1)
        .filter(|y| y.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
    let (y_min, y_max) = if y_min.is_finite() {
        let pad = ((y_max - y_min) * 0.05).max(0.05);
        (y_min - pad, y_max + pad)
    } else {
        (0.0, 1.0)
    };
    let s_max = secondary
        .map(|(_, s)| s.iter().map(|p| p.1).fold(1.0, f64::max) * 1.1)
        .unwrap_or(1.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .right_y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, y_min..y_max)?
        .set_secondary_coord(0.0..x_max, 0.0..s_max);
    chart
        .configure_mesh()
        .x_desc("environment steps")
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{:.1}M", x / 1e6))
        .label_style(("sans-serif", 18))
        .draw()?;
    // The first run in the single-curve figure's colour; the secondary quantity's is pick(1).
    const RUNS: [RGBColor; 5] = [
        RGBColor(230, 25, 75),
        RGBColor(30, 90, 220),
        RGBColor(0, 150, 60),
        RGBColor(150, 60, 180),
        RGBColor(230, 130, 0),
    ];
    for (i, (label, points)) in runs.iter().enumerate() {
        let colour = if runs.len() == 1 {
            Palette99::pick(0).to_rgba()
        } else {
            RUNS[i % RUNS.len()].to_rgba()
        };
        let raw = colour.mix(0.25);
        chart.draw_series(LineSeries::new(points.iter().copied(), raw.stroke_width(1)))?;
        let line = colour.to_rgba();
        chart
            .draw_series(LineSeries::new(
                moving_average(points),
                line.stroke_width(3),
            ))?
            .label(label.to_string())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], line.stroke_width(3))
            });
    }
    if let Some((name, s)) = secondary {
        chart
            .configure_secondary_axes()
            .y_desc(name)
            .label_style(("sans-serif", 18))
            .draw()?;
        let c = Palette99::pick(1).to_rgba();
        // Smoothed like the reward: a per-iteration rate over a handful of episodes is noise.
        chart
            .draw_secondary_series(LineSeries::new(moving_average(s), c.stroke_width(3)))?
            .label(format!("{name} (moving average of 21 iterations)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3)));
    }
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}

/// How a corner trial ended, for its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialEnd {
    Goal,
    /// A shot but no goal.
    Shot,
    OwnGoal,
    Miss,
}

impl TrialEnd {
    fn colour(self) -> RGBColor {
        match self {
            TrialEnd::Goal => RGBColor(0, 150, 60),
            TrialEnd::Shot => RGBColor(30, 90, 220),
            TrialEnd::OwnGoal => RGBColor(150, 60, 180),
            TrialEnd::Miss => RGBColor(220, 40, 40),
        }
    }

    fn label(self) -> &'static str {
        match self {
            TrialEnd::Goal => "goal",
            TrialEnd::Shot => "shot, no goal",
            TrialEnd::OwnGoal => "own goal",
            TrialEnd::Miss => "no shot",
        }
    }
}

/// One trial's ground paths, m, sampled through the trial.
#[derive(Debug, Clone, Default)]
pub struct TrialPaths {
    pub robot: Vec<(f64, f64)>,
    pub ball: Vec<(f64, f64)>,
    /// The planned target the BSKN was shown in place of the ball (`tinker_controller::plan`),
    /// when it was not the ball itself.
    pub targets: Vec<(f64, f64)>,
}

/// The corner scenario drawn as the paper's figure: a top-down panel per corner with the field,
/// both goals (the attacked one east, thick), and every trial's ball path (solid) and robot path
/// (thin), coloured by how the trial ended; a dot where each started; small grey crosses where
/// the planned approach had the robot walk instead of at the ball.
pub fn corner_paths(
    path: &Path,
    field: &tinker_sim::FieldSpec,
    title: &str,
    panels: &[(&str, Vec<(TrialEnd, TrialPaths)>)],
) -> anyhow::Result<()> {
    let root = figure(path)?;
    let (head, body) = root.split_vertically(50);
    head.draw(&Text::new(title, (20, 14), ("sans-serif", 24).into_font()))?;
    let cols = 2;
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    let (hx, hy) = (field.length / 2.0, field.width / 2.0);
    let margin = field.goal_depth + 0.1;
    for (area, (name, trials)) in areas.iter().zip(panels) {
        let counts = |e: TrialEnd| trials.iter().filter(|(t, _)| *t == e).count();
        let caption = format!(
            "{name}: {} trials, {} goals, {} shots without, {} no shot, {} own goals",
            trials.len(),
            counts(TrialEnd::Goal),
            counts(TrialEnd::Shot),
            counts(TrialEnd::Miss),
            counts(TrialEnd::OwnGoal)
        );
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(36)
            .build_cartesian_2d(-hx - margin..hx + margin, -hy - 0.15..hy + 0.15)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x, m")
            .label_style(("sans-serif", 13))
            .draw()?;
        let outline = vec![(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)];
        chart.draw_series(LineSeries::new(outline, BLACK.stroke_width(2)))?;
        let g = field.goal_width / 2.0;
        for (sign, width) in [(1.0, 4), (-1.0, 1)] {
            let x = sign * hx;
            let xb = sign * (hx + field.goal_depth);
            let goal = vec![(x, g), (xb, g), (xb, -g), (x, -g)];
            chart.draw_series(LineSeries::new(goal, BLACK.stroke_width(width)))?;
        }
        for (end, paths) in trials {
            let c = end.colour();
            chart.draw_series(LineSeries::new(
                paths.robot.iter().copied(),
                c.mix(0.45).stroke_width(1),
            ))?;
            // Segment by segment: a thick polyline's mitred joins spike at the ball's
            // back-and-forth against a wall.
            for w in paths.ball.windows(2) {
                chart.draw_series(LineSeries::new(w.iter().copied(), c.stroke_width(3)))?;
            }
            chart.draw_series(
                paths
                    .targets
                    .iter()
                    .map(|p| Cross::new(*p, 3, RGBColor(90, 90, 90).stroke_width(1))),
            )?;
            for start in [paths.robot.first(), paths.ball.first()]
                .into_iter()
                .flatten()
            {
                chart.draw_series(std::iter::once(Circle::new(*start, 4, c.filled())))?;
            }
        }
    }
    // The key, once, in the title bar's right end.
    let mut x = SIZE.0 as i32 - 600;
    for e in [
        TrialEnd::Goal,
        TrialEnd::Shot,
        TrialEnd::Miss,
        TrialEnd::OwnGoal,
    ] {
        head.draw(&Rectangle::new(
            [(x, 30), (x + 22, 40)],
            e.colour().filled(),
        ))?;
        head.draw(&Text::new(
            e.label(),
            (x + 28, 26),
            ("sans-serif", 16).into_font(),
        ))?;
        x += 145;
    }
    root.present()?;
    Ok(())
}
