//! `tinker bench latency`: every hop of the real loop (sim in real time + controller, as two
//! processes), and same-run ping-pong baselines, with full tail percentiles; nothing dropped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, ensure};
use hdrhistogram::Histogram;
use serde::Serialize;
use tinker_controller::app::DEFAULT_BSKN;
use tinker_sim::process::hops::Percentiles;

use super::pingpong::{self, Transport};
use crate::load::CpuLoad;
use crate::machine::Machine;
use crate::run::{self, RunOptions, Supervised};

/// What to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct LatencyOptions {
    /// Seconds of the real loop (100 ticks per second).
    pub seconds: f64,
    /// SCHED_FIFO + mlockall + CPU affinity (sim on CPU 0, controller on CPU 1).
    pub rt: bool,
    /// Controller sleeps to 0.5 ms before each deadline, then spins.
    pub spin: bool,
    /// A CPU-load generator (one busy thread per core) during all measurements.
    pub load: bool,
    /// Round trips per polling baseline (blocking ones get a quarter).
    pub round_trips: u64,
    pub no_baselines: bool,
    /// The controller ticks this BSKN (loaded and checked here, before the loop starts)
    /// instead of the zero residual, so `compute_us` is the cost of the real network.
    pub bskn: Option<PathBuf>,
    /// Write the latency CDF of every hop and baseline to this PNG.
    pub plot: Option<PathBuf>,
    /// Append a markdown table of the results to this file.
    pub markdown: Option<PathBuf>,
}

/// The machine, with the real-time settings the controller obtained.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyMachine {
    #[serde(flatten)]
    pub machine: Machine,
    /// None: the controller left no report.
    pub realtime_obtained: Option<Vec<String>>,
}

/// Every hop of the loop and every baseline, in µs.
#[derive(Debug, Clone, Serialize)]
pub struct LatencyReport {
    pub seconds: f64,
    pub rt: bool,
    pub spin: bool,
    pub load: bool,
    /// The BSKN the controller ticked (None: the zero residual).
    pub bskn: Option<String>,
    pub ticks: Option<u64>,
    pub missed_ticks: Option<u64>,
    pub hops: BTreeMap<String, Percentiles>,
    pub baselines: BTreeMap<String, Percentiles>,
    /// Each baseline against iceoryx2 busy-poll (None: a baseline was not run).
    pub ratios: BTreeMap<String, Option<f64>>,
    pub machine: LatencyMachine,
}

/// Rebuilds a histogram from the sim's (value ns, count) pairs.
fn histogram_from_pairs(pairs: &[[u64; 2]]) -> Histogram<u64> {
    let mut h = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    for [v, c] in pairs {
        let _ = h.record_n((*v).max(1), *c);
    }
    h
}

/// Runs the loop, then the baselines; writes the plot and the table if asked.
pub fn run(args: LatencyOptions) -> anyhow::Result<LatencyReport> {
    ensure!(
        args.seconds.is_finite() && args.seconds >= 1.0 && args.seconds <= 3600.0,
        "--seconds must be in [1, 3600], got {}",
        args.seconds
    );
    ensure!(
        args.round_trips >= 100,
        "--round-trips must be at least 100"
    );
    let load = args.load.then(CpuLoad::start);

    // 1. The real loop.
    let robot = format!("bench{}", std::process::id());
    let run_args = RunOptions {
        seconds: args.seconds,
        robot,
        rt: args.rt,
        spin: args.spin,
        quiet: true,
        ..RunOptions::default()
    };
    // The sim busy-polls for 2 ms after each publish (the answer is due ~0.5 ms later), so command
    // arrival is timed to the µs; it naps the rest of the period.
    let mut extra_sim: Vec<String> = vec![
        "--spin-window-us".into(),
        "2000".into(),
        "--hop-samples".into(),
    ];
    let mut extra_ctl: Vec<String> = Vec::new();
    if let Some(path) = &args.bskn {
        crate::options::required_policy(&Some(path.clone()), DEFAULT_BSKN, "bskn")?;
        extra_ctl.extend(["--bskn".into(), path.display().to_string()]);
    }
    if args.rt {
        extra_sim.extend(["--rt".into(), "--cpu".into(), "0".into()]);
        extra_ctl.extend(["--cpu".into(), "1".into()]);
    }
    eprintln!(
        "latency: running the loop for {} s (real time)…",
        args.seconds
    );
    let Supervised {
        sim_report,
        controller_report,
        ..
    } = run::supervise(&run_args, &extra_sim, &extra_ctl)?;
    let sim_report = sim_report.context("the simulator produced no report")?;
    let hop_hists: BTreeMap<String, Histogram<u64>> = sim_report
        .hop_samples
        .unwrap_or_default()
        .iter()
        .map(|(k, v)| (k.clone(), histogram_from_pairs(v)))
        .collect();

    // 2. Baselines, same run.
    let mut baselines: BTreeMap<&'static str, Histogram<u64>> = BTreeMap::new();
    if !args.no_baselines {
        for t in Transport::ALL {
            let count = if matches!(
                t,
                Transport::Iceoryx2Event | Transport::UdpBlock | Transport::UdsBlock
            ) {
                (args.round_trips / 4).max(100)
            } else {
                args.round_trips
            };
            eprintln!("latency: baseline {} ({count} round trips)…", t.key());
            let h = pingpong::round_trips(t, count, 1000)
                .with_context(|| format!("baseline {}", t.key()))?;
            baselines.insert(t.key(), h);
        }
    }
    drop(load);

    let hops: BTreeMap<String, Percentiles> = hop_hists
        .iter()
        .map(|(k, h)| (k.clone(), Percentiles::of(h)))
        .collect();
    let base: BTreeMap<String, Percentiles> = baselines
        .iter()
        .map(|(k, h)| (k.to_string(), Percentiles::of(h)))
        .collect();
    let ratio = |a: &str, b: &str, q: fn(&Percentiles) -> f64| match (base.get(a), base.get(b)) {
        (Some(x), Some(y)) if q(x) > 0.0 => Some(q(y) / q(x)),
        _ => None,
    };
    let ratios: BTreeMap<String, Option<f64>> = [
        (
            "udp_poll_over_iceoryx2_poll_p99",
            ratio("iceoryx2_poll", "udp_poll", |h| h.p99),
        ),
        (
            "udp_block_over_iceoryx2_poll_p50",
            ratio("iceoryx2_poll", "udp_block", |h| h.p50),
        ),
        (
            "uds_poll_over_iceoryx2_poll_p99",
            ratio("iceoryx2_poll", "uds_poll", |h| h.p99),
        ),
        (
            "uds_block_over_iceoryx2_poll_p50",
            ratio("iceoryx2_poll", "uds_block", |h| h.p50),
        ),
        (
            "iceoryx2_event_over_iceoryx2_poll_p50",
            ratio("iceoryx2_poll", "iceoryx2_event", |h| h.p50),
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let report = LatencyReport {
        seconds: args.seconds,
        rt: args.rt,
        spin: args.spin,
        load: args.load,
        bskn: args.bskn.as_ref().map(|p| p.display().to_string()),
        ticks: controller_report.as_ref().map(|c| c.ticks),
        missed_ticks: controller_report.as_ref().map(|c| c.missed_ticks),
        hops,
        baselines: base,
        ratios,
        machine: LatencyMachine {
            machine: Machine::this(),
            realtime_obtained: controller_report.map(|c| c.realtime),
        },
    };

    if let Some(path) = &args.plot {
        let mut curves: Vec<(String, &Histogram<u64>)> = hop_hists
            .iter()
            .map(|(k, h)| (format!("hop {k}"), h))
            .collect();
        curves.extend(
            baselines
                .iter()
                .map(|(k, h)| (format!("baseline {k} (round trip)"), h)),
        );
        plot_cdf(path, &curves, &args)?;
        eprintln!("latency: plot written to {}", path.display());
    }
    if let Some(path) = &args.markdown {
        append_markdown(path, &report, &args)?;
        eprintln!("latency: table appended to {}", path.display());
    }
    Ok(report)
}

fn plot_cdf(
    path: &Path,
    curves: &[(String, &Histogram<u64>)],
    args: &LatencyOptions,
) -> anyhow::Result<()> {
    use plotters::prelude::*;
    let root = crate::plot::figure(path)?;
    let min_us = curves
        .iter()
        .filter(|(_, h)| !h.is_empty())
        .map(|(_, h)| h.min().max(100) as f64 / 1e3)
        .fold(f64::INFINITY, f64::min)
        .max(0.05);
    let max_us = curves
        .iter()
        .map(|(_, h)| h.max() as f64 / 1e3)
        .fold(1.0, f64::max)
        * 1.5;
    let title = format!(
        "Latency CDF: loop hops ({} s real time{}{}{}) and same-run ping-pong baselines",
        args.seconds,
        if args.rt { ", rt" } else { "" },
        if args.spin { ", spin" } else { "" },
        if args.load { ", under load" } else { "" }
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((min_us..max_us).log_scale(), 0.0f64..1.0)?;
    chart
        .configure_mesh()
        .x_desc("latency (µs, log scale)")
        .y_desc("fraction of samples ≤ x")
        .label_style(("sans-serif", 18))
        .draw()?;
    for (i, (name, h)) in curves.iter().enumerate() {
        if h.is_empty() {
            continue;
        }
        let color = Palette99::pick(i).to_rgba();
        let total = h.len() as f64;
        let mut cum = 0u64;
        let points: Vec<(f64, f64)> = h
            .iter_recorded()
            .map(|v| {
                cum += v.count_at_value();
                (
                    (v.value_iterated_to() as f64 / 1e3).max(min_us),
                    cum as f64 / total,
                )
            })
            .collect();
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))?
            .label(name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
    }
    crate::plot::legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    root.present()?;
    Ok(())
}

fn append_markdown(
    path: &PathBuf,
    report: &LatencyReport,
    args: &LatencyOptions,
) -> anyhow::Result<()> {
    use std::fmt::Write;
    let m = &report.machine;
    let or_unknown = |v: Option<u64>| v.map_or("unknown".to_string(), |v| v.to_string());
    let mut s = String::new();
    writeln!(
        s,
        "\n### `tinker bench latency --seconds {}{}{}{}{}`\n",
        args.seconds,
        if args.rt { " --rt" } else { "" },
        if args.spin { " --spin" } else { "" },
        if args.load { " --load" } else { "" },
        match &args.bskn {
            Some(p) => format!(" --bskn {}", p.display()),
            None => String::new(),
        }
    )?;
    writeln!(
        s,
        "Machine: {} ({} cores{}), kernel {} ({}), clocksource {}; RT obtained: {}. Ticks {}, missed ticks {}.\n",
        m.machine.cpu,
        m.machine.cores,
        if m.machine.virtualised {
            ", virtualised"
        } else {
            ""
        },
        m.machine.kernel,
        m.machine.kernel_version,
        m.machine.clocksource,
        match &m.realtime_obtained {
            Some(r) if !r.is_empty() => format!("{r:?}"),
            _ => "none requested".to_string(),
        },
        or_unknown(report.ticks),
        or_unknown(report.missed_ticks)
    )?;
    writeln!(
        s,
        "| what (µs) | p50 | p90 | p99 | p99.9 | max | count |\n|---|---|---|---|---|---|---|"
    )?;
    for (group, label) in [(&report.hops, "hop"), (&report.baselines, "round trip")] {
        for (k, h) in group {
            writeln!(
                s,
                "| {label} {k} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
                h.p50, h.p90, h.p99, h.p999, h.max, h.count
            )?;
        }
    }
    let f = |k: &str| {
        report
            .ratios
            .get(k)
            .copied()
            .flatten()
            .map_or("n/a".into(), |v| format!("{v:.1}×"))
    };
    writeln!(
        s,
        "\nRatios against iceoryx2 busy-poll: UDP poll p99 {}, UDP blocking p50 {}, UDS poll p99 {}, UDS blocking p50 {}, iceoryx2 event p50 {}.",
        f("udp_poll_over_iceoryx2_poll_p99"),
        f("udp_block_over_iceoryx2_poll_p50"),
        f("uds_poll_over_iceoryx2_poll_p99"),
        f("uds_block_over_iceoryx2_poll_p50"),
        f("iceoryx2_event_over_iceoryx2_poll_p50")
    )?;
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    std::io::Write::write_all(&mut file, s.as_bytes())?;
    Ok(())
}
