//! A commanded walk's play, traced: one robot on the soccer field (no opponent), the ball and the
//! robot where given, the runtime's tick (plan, law, the walking network in the BSKN's slot,
//! the shipped FRN), and every quarter second the plan's phase, the command and what the robot
//! did (its speed in its heading frame and its yaw rate, averaged over the quarter second).
//!
//! `cargo run --release -p tinker-train --example walk_trace -- WALK.onnx BALL_X BALL_Y ROBOT_X
//! ROBOT_Y ROBOT_YAW_DEG [SECONDS] [--command FORWARD,LATERAL,TURN]` (`--command`: that command
//! throughout, in place of the law's: how well the network follows one).

use tinker_controller::TickConfig;
use tinker_controller::app::{DEFAULT_FRN, shipped_asset};
use tinker_controller::onnx::load_policy;
use tinker_controller::plan::Phase;
use tinker_controller::walk_command::WalkCommand;
use tinker_controller::{Controller, Policy};
use tinker_sim::soccer::perception::{heading, to_heading_frame};
use tinker_sim::{FieldSpec, Placement, RobotModel, Scene, SimConfig, SimWorld};
use tinker_train::env::{control, step_world};

fn main() -> Result<(), String> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: walk_trace WALK.onnx BALL_X BALL_Y ROBOT_X ROBOT_Y ROBOT_YAW_DEG [SECONDS] \
                 [--command FORWARD,LATERAL,TURN]";
    let command = match args.iter().position(|a| a == "--command") {
        Some(i) => {
            let value = args.get(i + 1).ok_or(usage)?.clone();
            args.drain(i..i + 2);
            let parts: Vec<f64> = value
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("--command {value}: three numbers\n{usage}"))?;
            let [forward, lateral, turn] = parts[..] else {
                return Err(format!("--command {value}: three numbers\n{usage}"));
            };
            Some(WalkCommand {
                forward,
                lateral,
                turn,
            })
        }
        None => None,
    };
    let num = |i: usize| -> Result<f64, String> {
        args.get(i)
            .ok_or(usage)?
            .parse::<f64>()
            .map_err(|_| format!("argument {}: not a number\n{usage}", i + 1))
    };
    let path = args.first().ok_or(usage)?;
    let (ball, robot, yaw) = ([num(1)?, num(2)?], [num(3)?, num(4)?], num(5)?.to_radians());
    let seconds = if args.len() > 6 { num(6)? } else { 20.0 };
    let load = |p: &std::path::Path| -> Result<Box<dyn Policy>, String> {
        Ok(load_policy(p).map_err(|e| e.to_string())?.0)
    };
    let walk = load(std::path::Path::new(path))?;
    let frn = load(&shipped_asset(DEFAULT_FRN))?;
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/tinker.urdf");
    let model = RobotModel::load(&urdf).map_err(|e| e.to_string())?;
    let field = FieldSpec::default();
    let scene = Scene {
        robots: vec![Placement::default()],
        field: Some(field),
    };
    let mut world =
        SimWorld::build(&model, &SimConfig::default(), &scene).map_err(|e| e.to_string())?;
    world.place(&Placement {
        xy: robot,
        yaw,
        ..Placement::default()
    });
    world.place_ball(ball, [0.0, 0.0]);
    let mut controller = Controller::new(TickConfig::walking(), walk, frn);
    controller.set_walk_command(command);
    println!(
        "t_s   x      y      yaw°  ball_x ball_y phase     cmd_fwd cmd_lat cmd_turn  v_fwd  v_lat  yaw_rate"
    );
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for tick in 1..=(seconds * 100.0) as u64 {
        control(&mut controller, &mut world, tick);
        step_world(&mut world);
        let r = world.readings();
        let yaw = heading(r.imu.orientation);
        let v = r.truth.base_linear_velocity;
        let vh = to_heading_frame(yaw, [v[0], v[1]]);
        for (s, x) in sum
            .iter_mut()
            .zip([vh[0], vh[1], r.truth.base_angular_velocity[2]])
        {
            *s += x;
        }
        n += 1.0;
        if tick % 25 == 0 {
            let [x, y, _] = r.truth.base_position;
            let b = world
                .ball()
                .map_or([f64::NAN; 2], |b| [b.position[0], b.position[1]]);
            let phase = match controller.last_plan().map(|p| p.phase) {
                Some(Phase::Kick) => "kick",
                Some(Phase::Approach) => "approach",
                Some(Phase::GoAround) => "go-around",
                Some(Phase::GiveWay) => "give-way",
                None => "-",
            };
            let c = controller.last_walk_command().unwrap_or_default();
            println!(
                "{:5.2} {x:6.2} {y:6.2} {:6.0} {:6.2} {:6.2} {phase:9} {:7.2} {:7.2} {:8.2} {:6.2} {:6.2} {:8.2}",
                tick as f64 / 100.0,
                yaw.to_degrees(),
                b[0],
                b[1],
                c.forward,
                c.lateral,
                c.turn,
                sum[0] / n,
                sum[1] / n,
                sum[2] / n,
            );
            (sum, n) = ([0.0; 3], 0.0);
        }
    }
    Ok(())
}
