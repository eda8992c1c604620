//! `tinker model`: the robot's figures as the simulator loads them.

use super::{SimOptions, print_json};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    sim: SimOptions,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let model = args.sim.load_model()?;
    let summary = model.summary();
    if args.json {
        return print_json(&summary);
    }
    println!(
        "{}: {} links, {} joints, {:.4} kg  ({})",
        summary.robot,
        summary.links,
        summary.joints.len(),
        summary.total_mass_kg,
        model.path().display()
    );
    println!(
        "{:<12} {:>8} {:>8} {:>8} {:>9}",
        "joint", "lower", "upper", "effort", "velocity"
    );
    for j in &summary.joints {
        println!(
            "{:<12} {:>8.3} {:>8.3} {:>8.1} {:>9.1}",
            j.name, j.lower, j.upper, j.effort, j.velocity
        );
    }
    Ok(())
}
