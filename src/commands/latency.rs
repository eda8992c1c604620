//! `tinker bench latency`: every hop of the real loop (sim in real time + controller, as two
//! processes), and same-run ping-pong baselines, with full tail percentiles; nothing dropped.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, ensure};
use hdrhistogram::Histogram;
use serde_json::{Value, json};
use tinker_sim::hops::Percentiles;

use super::pingpong::{self, Transport};
use super::run::{self, Supervised};
use super::{SimOptions, print_json};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Seconds of the real loop (100 ticks per second).
    #[arg(long, default_value_t = 20.0)]
    seconds: f64,
    /// SCHED_FIFO + mlockall + CPU affinity (sim on CPU 0, controller on CPU 1).
    #[arg(long)]
    rt: bool,
    /// Controller sleeps to 0.5 ms before each deadline, then spins.
    #[arg(long)]
    spin: bool,
    /// Run a CPU-load generator (one busy thread per core) during all measurements.
    #[arg(long)]
    load: bool,
    /// Round trips per polling baseline (blocking ones get a quarter).
    #[arg(long, default_value_t = 20_000)]
    round_trips: u64,
    /// Skip the baselines.
    #[arg(long)]
    no_baselines: bool,
    /// Write the latency CDF of every hop and baseline to this PNG.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Append a markdown table of the results to this file (e.g. BENCHMARKS.md).
    #[arg(long)]
    markdown: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

fn read_file(path: &str) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .trim()
        .to_string()
}

/// The machine a benchmark ran on: CPU model, cores, kernel, virtualisation, clock source.
pub(crate) fn machine() -> Value {
    let cpuinfo = read_file("/proc/cpuinfo");
    let model = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .unwrap_or("unknown")
        .trim()
        .to_string();
    let hypervisor = cpuinfo.contains(" hypervisor");
    json!({
        "cpu": model,
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0),
        "kernel": read_file("/proc/sys/kernel/osrelease"),
        "kernel_version": read_file("/proc/sys/kernel/version"),
        "virtualised": hypervisor,
        "clocksource": read_file("/sys/devices/system/clocksource/clocksource0/current_clocksource"),
    })
}

struct Load {
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
}

impl Load {
    fn start() -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let n = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(2);
        let threads = (0..n)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 0u64;
                    while !stop.load(Ordering::Relaxed) {
                        for i in 0..10_000u64 {
                            x = x.wrapping_mul(6364136223846793005).wrapping_add(i);
                        }
                        std::hint::black_box(x);
                    }
                })
            })
            .collect();
        Self { stop, threads }
    }

    fn stop(self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads {
            let _ = t.join();
        }
    }
}

/// Rebuilds a histogram from the sim's (value ns, count) pairs.
fn histogram_from_pairs(pairs: &Value) -> Histogram<u64> {
    let mut h = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    if let Some(list) = pairs.as_array() {
        for p in list {
            if let (Some(v), Some(c)) = (p[0].as_u64(), p[1].as_u64()) {
                let _ = h.record_n(v.max(1), c);
            }
        }
    }
    h
}

pub fn run(args: Args) -> anyhow::Result<()> {
    ensure!(
        args.seconds.is_finite() && args.seconds >= 1.0 && args.seconds <= 3600.0,
        "--seconds must be in [1, 3600], got {}",
        args.seconds
    );
    ensure!(
        args.round_trips >= 100,
        "--round-trips must be at least 100"
    );
    let load = args.load.then(Load::start);

    // 1. The real loop.
    let robot = format!("bench{}", std::process::id());
    let mut run_args = run::Args::default_run();
    run_args.sim = SimOptions {
        urdf: None,
        config: None,
    };
    run_args.seconds = args.seconds;
    run_args.robot = robot;
    run_args.rt = args.rt;
    run_args.spin = args.spin;
    run_args.quiet = true;
    // The sim busy-polls for 2 ms after each publish (the answer is due ~0.5 ms later), so command
    // arrival is timed to the µs; it naps the rest of the period.
    let mut extra_sim: Vec<String> = vec![
        "--spin-window-us".into(),
        "2000".into(),
        "--hop-samples".into(),
    ];
    let mut extra_ctl: Vec<String> = Vec::new();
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
    ensure!(!sim_report.is_null(), "the simulator produced no report");
    let samples = &sim_report["hop_samples"];
    let mut hop_hists: BTreeMap<String, Histogram<u64>> = BTreeMap::new();
    if let Some(obj) = samples.as_object() {
        for (k, v) in obj {
            hop_hists.insert(k.clone(), histogram_from_pairs(v));
        }
    }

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
    if let Some(l) = load {
        l.stop();
    }

    let hops: BTreeMap<&String, Percentiles> = hop_hists
        .iter()
        .map(|(k, h)| (k, Percentiles::of(h)))
        .collect();
    let base: BTreeMap<&str, Percentiles> = baselines
        .iter()
        .map(|(k, h)| (*k, Percentiles::of(h)))
        .collect();
    let ratio = |a: &str, b: &str, q: fn(&Percentiles) -> f64| -> Value {
        match (base.get(a), base.get(b)) {
            (Some(x), Some(y)) if q(x) > 0.0 => json!(q(y) / q(x)),
            _ => Value::Null,
        }
    };
    let ratios = json!({
        "udp_poll_over_iceoryx2_poll_p99": ratio("iceoryx2_poll", "udp_poll", |h| h.p99),
        "udp_block_over_iceoryx2_poll_p50": ratio("iceoryx2_poll", "udp_block", |h| h.p50),
        "uds_poll_over_iceoryx2_poll_p99": ratio("iceoryx2_poll", "uds_poll", |h| h.p99),
        "uds_block_over_iceoryx2_poll_p50": ratio("iceoryx2_poll", "uds_block", |h| h.p50),
        "iceoryx2_event_over_iceoryx2_poll_p50": ratio("iceoryx2_poll", "iceoryx2_event", |h| h.p50),
    });
    let realtime = controller_report
        .get("realtime")
        .cloned()
        .unwrap_or(Value::Null);
    let mut machine = machine();
    machine["realtime_obtained"] = realtime;
    let report = json!({
        "seconds": args.seconds,
        "rt": args.rt,
        "spin": args.spin,
        "load": args.load,
        "ticks": controller_report.get("ticks"),
        "missed_ticks": controller_report.get("missed_ticks"),
        "hops": hops,
        "baselines": base,
        "ratios": ratios,
        "machine": machine,
    });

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
    if args.json {
        print_json(&report)
    } else {
        println!("{}", serde_json::to_string_pretty(&report)?);
        Ok(())
    }
}

fn plot_cdf(path: &Path, curves: &[(String, &Histogram<u64>)], args: &Args) -> anyhow::Result<()> {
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

fn append_markdown(path: &PathBuf, report: &Value, args: &Args) -> anyhow::Result<()> {
    use std::fmt::Write;
    let m = &report["machine"];
    let mut s = String::new();
    writeln!(
        s,
        "\n### `tinker bench latency --seconds {}{}{}{}`\n",
        args.seconds,
        if args.rt { " --rt" } else { "" },
        if args.spin { " --spin" } else { "" },
        if args.load { " --load" } else { "" }
    )?;
    writeln!(
        s,
        "Machine: {} ({} cores{}), kernel {} ({}), clocksource {}; RT obtained: {}. Ticks {}, missed ticks {}.\n",
        m["cpu"].as_str().unwrap_or("?"),
        m["cores"],
        if m["virtualised"] == true {
            ", virtualised"
        } else {
            ""
        },
        m["kernel"].as_str().unwrap_or("?"),
        m["kernel_version"].as_str().unwrap_or("?"),
        m["clocksource"].as_str().unwrap_or("?"),
        if m["realtime_obtained"]
            .as_array()
            .is_some_and(|a| !a.is_empty())
        {
            m["realtime_obtained"].to_string()
        } else {
            "none requested".to_string()
        },
        report["ticks"],
        report["missed_ticks"]
    )?;
    writeln!(
        s,
        "| what (µs) | p50 | p90 | p99 | p99.9 | max | count |\n|---|---|---|---|---|---|---|"
    )?;
    for (group, label) in [("hops", "hop"), ("baselines", "round trip")] {
        if let Some(obj) = report[group].as_object() {
            for (k, h) in obj {
                let f = |key: &str| {
                    h[key]
                        .as_f64()
                        .map(|v| format!("{v:.1}"))
                        .unwrap_or_default()
                };
                writeln!(
                    s,
                    "| {label} {k} | {} | {} | {} | {} | {} | {} |",
                    f("p50"),
                    f("p90"),
                    f("p99"),
                    f("p999"),
                    f("max"),
                    h["count"]
                )?;
            }
        }
    }
    let r = &report["ratios"];
    let f = |k: &str| {
        r[k].as_f64()
            .map(|v| format!("{v:.1}×"))
            .unwrap_or("n/a".into())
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
