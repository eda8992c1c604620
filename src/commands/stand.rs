//! `tinker stand`: the servos hold the nominal crouch in the simulator, in-process, no controller.

use tinker_sim::{SimWorld, stand};

use super::{SimOptions, print_json};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    sim: SimOptions,
    /// Simulated seconds to stand.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    tinker_lab::options::check_seconds(args.seconds)?;
    let model = args.sim.load_model()?;
    let config = args.sim.load_config()?;
    let mut world = SimWorld::new(&model, &config)?;
    let report = stand::run_stand(&mut world, args.seconds);
    if args.json {
        return print_json(&report);
    }
    println!(
        "stood {:.1} s: {}; max tilt {:.2}°, torso height {:.3}..{:.3} m, drift {:.1} mm",
        report.seconds,
        match report.fell_at_s {
            Some(t) => format!("FELL at {t:.2} s"),
            None => "did not fall".to_string(),
        },
        report.max_tilt_deg,
        report.min_base_height_m,
        report.max_base_height_m,
        report.drift_m * 1000.0
    );
    println!(
        "physics: {} steps, {:.0} steps/s, {:.0}x real time",
        report.physics_steps, report.physics_steps_per_s, report.real_time_factor
    );
    Ok(())
}
