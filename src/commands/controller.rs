//! `tinker controller`: the controller process; the same entry point as `tinker-controller`.

use tinker_controller::app::{ControllerArgs, run_app};

use super::print_json;

pub fn run(args: ControllerArgs) -> anyhow::Result<()> {
    let report = run_app(&args)?;
    if args.json {
        print_json(&report)
    } else {
        eprintln!("{report:?}");
        Ok(())
    }
}
