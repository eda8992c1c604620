//! Rerun recordings (`.rrd`, cargo feature `rerun`): a `.tlog` drawn in 3-D and on timelines.
//!
//! What the controllers saw is enough to draw the match: each robot's torso orientation (IMU)
//! and height, its joint angles (through the URDF's kinematic tree onto its collision boxes),
//! and on the field its position and heading, which follow from where it saw the two goals (two
//! known points, seen in its heading frame); off the field the position is integrated from the
//! torso velocity. The ball is where robot 0 saw it. Timelines: `tick` and `sim_time`; per
//! robot the posture, active network and blend, and the latency hops from the clock stamps;
//! the score, from the match's goal events. While a robot walks, its plan (the point it is sent
//! to and the kick line from the ball), recomputed from what it saw with the controller's own
//! planner and the plan settings its stream header recorded.

use std::collections::HashMap;
use std::path::Path;

use anyhow::Context;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use rerun::RecordingStream;
use tinker_controller::plan;
use tinker_controller::tlog::{KIND_EVENT, KIND_TICK, TlogReader};
use tinker_shared::messages::{WirePolicy, state_flags};
use tinker_sim::soccer::perception::{from_heading_frame, heading, pose_from_goals};
use tinker_sim::{FieldSpec, GoalSide, RobotModel};

use crate::live_view::KICK_LINE_M;

/// What was converted.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct RrdSummary {
    pub streams: usize,
    pub ticks: u64,
}

/// One URDF joint as the drawing needs it.
struct Joint {
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    axis: Unit<Vector3<f64>>,
    /// Index into the wire's joint arrays.
    wire: usize,
}

/// A collision box of a link, in the link's frame.
struct LinkBox {
    link: String,
    centre: [f32; 3],
    half: [f32; 3],
}

fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn kinematics(model: &RobotModel) -> (String, Vec<Joint>, Vec<LinkBox>) {
    let urdf = model.urdf();
    let wire_of: HashMap<usize, usize> = (0..tinker_shared::NUM_JOINTS)
        .map(|i| (model.urdf_joint_index(i), i))
        .collect();
    let joints: Vec<Joint> = urdf
        .joints
        .iter()
        .enumerate()
        .filter_map(|(u, j)| {
            Some(Joint {
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                origin: pose(j.origin.xyz.0, j.origin.rpy.0),
                axis: Unit::new_normalize(Vector3::from(j.axis.xyz.0)),
                wire: *wire_of.get(&u)?,
            })
        })
        .collect();
    let root = urdf
        .links
        .iter()
        .map(|l| l.name.clone())
        .find(|l| joints.iter().all(|j| &j.child != l))
        .unwrap_or_else(|| "base_link".into());
    let boxes = urdf
        .links
        .iter()
        .flat_map(|l| {
            l.collision.iter().filter_map(move |c| match c.geometry {
                urdf_rs::Geometry::Box { size } => Some(LinkBox {
                    link: l.name.clone(),
                    centre: c.origin.xyz.0.map(|v| v as f32),
                    half: size.0.map(|v| (v / 2.0) as f32),
                }),
                _ => None,
            })
        })
        .collect();
    (root, joints, boxes)
}

/// Each link's pose in the world, from the torso's pose and the joint angles.
fn link_poses(
    root: &str,
    joints: &[Joint],
    base: Isometry3<f64>,
    q: &[f64; tinker_shared::NUM_JOINTS],
) -> Vec<(String, Isometry3<f64>)> {
    let mut out = vec![(root.to_string(), base)];
    let mut i = 0;
    while i < out.len() {
        let (link, at) = out[i].clone();
        for j in joints.iter().filter(|j| j.parent == link) {
            let turn = UnitQuaternion::from_axis_angle(&j.axis, q[j.wire]);
            out.push((
                j.child.clone(),
                at * j.origin * Isometry3::from_parts(Translation3::identity(), turn),
            ));
        }
        i += 1;
    }
    out
}

fn log_field(rec: &RecordingStream, field: &FieldSpec) -> anyhow::Result<()> {
    let (hx, hy) = ((field.length / 2.0) as f32, (field.width / 2.0) as f32);
    rec.log_static(
        "world/field",
        &rerun::LineStrips3D::new([[
            [-hx, -hy, 0.0],
            [hx, -hy, 0.0],
            [hx, hy, 0.0],
            [-hx, hy, 0.0],
            [-hx, -hy, 0.0],
        ]])
        .with_colors([rerun::Color::from_rgb(60, 160, 60)]),
    )?;
    rec.log_static(
        "world/centre_line",
        &rerun::LineStrips3D::new([[[0.0, -hy, 0.0], [0.0, hy, 0.0]]]),
    )?;
    let (d, w, h) = (
        field.goal_depth as f32,
        field.goal_width as f32,
        field.wall_height.max(0.3) as f32,
    );
    rec.log_static(
        "world/goals",
        &rerun::Boxes3D::from_centers_and_half_sizes(
            [[hx + d / 2.0, 0.0, h / 2.0], [-hx - d / 2.0, 0.0, h / 2.0]],
            [[d / 2.0, w / 2.0, h / 2.0]; 2],
        )
        .with_colors([
            rerun::Color::from_rgb(0, 200, 220),
            rerun::Color::from_rgb(220, 0, 200),
        ]),
    )?;
    Ok(())
}

/// Converts a `.tlog` into an `.rrd`; `field` is the soccer field, drawn (and used to place the
/// robots) once a state says it saw it.
pub fn convert(
    tlog: &Path,
    rrd: &Path,
    model: &RobotModel,
    field: &FieldSpec,
) -> anyhow::Result<RrdSummary> {
    let mut reader =
        TlogReader::open(tlog).with_context(|| format!("reading {}", tlog.display()))?;
    let rec = rerun::RecordingStreamBuilder::new("tinker")
        .save(rrd)
        .with_context(|| format!("creating {}", rrd.display()))?;
    let (root, joints, boxes) = kinematics(model);
    let mut field_drawn = false;
    let streams = reader.header.streams.clone();
    let robot_of: Vec<usize> = streams
        .iter()
        .map(|s| tinker_shared::services::match_robot_index(&s.robot))
        .collect();
    for (i, _) in streams.iter().enumerate() {
        for (k, b) in boxes.iter().enumerate() {
            rec.log_static(
                format!("world/robot{i}/{}/box{k}", b.link),
                &rerun::Boxes3D::from_centers_and_half_sizes([b.centre], [b.half])
                    .with_colors([rerun::Color::from_rgb(200, 200, 210)]),
            )?;
        }
    }
    let mut dead_reckoned = vec![[0.0f64; 2]; streams.len()];
    let mut last_time = vec![None::<f64>; streams.len()];
    let mut ticks = 0u64;
    while let Some(frame) = reader.next_frame()? {
        if frame.kind == KIND_EVENT {
            let event: serde_json::Value =
                serde_json::from_slice(&frame.payload).unwrap_or_default();
            if let Some(goals) = event["goals"].as_array() {
                let mut score = [0.0f64; 2];
                for g in goals {
                    let (Some(t), Some(by)) = (g["t"].as_f64(), g["by"].as_u64()) else {
                        continue;
                    };
                    score[(by as usize).min(1)] += 1.0;
                    rec.set_duration_secs("sim_time", t);
                    rec.log("match/score/robot0", &rerun::Scalars::new([score[0]]))?;
                    rec.log("match/score/robot1", &rerun::Scalars::new([score[1]]))?;
                }
            }
            continue;
        }
        if frame.kind != KIND_TICK {
            continue;
        }
        let t = frame.tick()?;
        ticks += 1;
        let s = frame.stream as usize;
        let time = t.state.robot_time_ns as f64 * 1e-9;
        rec.set_time_sequence("tick", t.tick as i64);
        rec.set_duration_secs("sim_time", time);
        let cmd = &t.command;
        let base = format!("robot{s}");
        rec.log(
            format!("{base}/posture"),
            &rerun::Scalars::new([cmd.posture as f64]),
        )?;
        rec.log(
            format!("{base}/active_network"),
            &rerun::Scalars::new([cmd.active_policy as f64]),
        )?;
        rec.log(format!("{base}/blend"), &rerun::Scalars::new([cmd.blend]))?;
        let sent = t.sent_command();
        let us = |ns: u64| ns as f64 / 1e3;
        if t.state().is_some() {
            rec.log(
                format!("{base}/latency/state_to_read_us"),
                &rerun::Scalars::new([us(sent
                    .state_read_time_ns
                    .saturating_sub(sent.state_publish_time_ns))]),
            )?;
            rec.log(
                format!("{base}/latency/state_to_command_us"),
                &rerun::Scalars::new([us(sent
                    .publish_time_ns
                    .saturating_sub(sent.state_publish_time_ns))]),
            )?;
        }
        rec.log(
            format!("{base}/latency/compute_us"),
            &rerun::Scalars::new([us(sent.compute_ns)]),
        )?;
        let Some(state) = t.state() else { continue };
        let [w, x, y, z] = state.imu_orientation;
        let attitude = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        let on_field = state.flags & state_flags::BALL_VALID != 0;
        if on_field && !field_drawn {
            log_field(&rec, field)?;
            field_drawn = true;
        }
        let (xy, yaw) = match on_field {
            true => pose_from_goals(
                field,
                GoalSide::attacked_by(robot_of[s]),
                state.target_goal,
                state.own_goal,
            ),
            false => {
                // Dead reckoning on the torso velocity (ground truth in the simulator).
                if let Some(prev) = last_time[s] {
                    let dt = (time - prev).clamp(0.0, 0.1);
                    dead_reckoned[s][0] += state.base_linear_velocity[0] * dt;
                    dead_reckoned[s][1] += state.base_linear_velocity[1] * dt;
                }
                (dead_reckoned[s], heading(state.imu_orientation))
            }
        };
        last_time[s] = Some(time);
        // Keep the IMU's roll and pitch; take the heading from the goals on the field.
        let (roll, pitch, _) = attitude.euler_angles();
        let attitude = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let torso =
            Isometry3::from_parts(Translation3::new(xy[0], xy[1], state.base_height), attitude);
        for (link, at) in link_poses(&root, &joints, torso, &state.joint_q) {
            let q = at.rotation.quaternion();
            rec.log(
                format!("world/robot{s}/{link}"),
                &rerun::Transform3D::from_translation_rotation(
                    [
                        at.translation.x as f32,
                        at.translation.y as f32,
                        at.translation.z as f32,
                    ],
                    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
                ),
            )?;
        }
        let to_world = |p: [f64; 2]| -> [f32; 3] {
            let w = from_heading_frame(yaw, p);
            [(xy[0] + w[0]) as f32, (xy[1] + w[1]) as f32, 0.01]
        };
        // The plan the robot's tick made from what it saw (the planner is pure: recomputed
        // here, not carried on the wire), while its walking network had the robot.
        let walking = cmd.active_policy == WirePolicy::Bskn as u32;
        let planned = streams[s]
            .tick_config
            .plan
            .as_ref()
            .filter(|_| on_field && walking)
            .and_then(|cfg| plan::Scene::of_state(state).map(|scene| plan::plan(&scene, cfg)));
        match planned {
            Some(p) => {
                let b = state.ball_position;
                let tip = [
                    b[0] + KICK_LINE_M * p.kick_dir[0],
                    b[1] + KICK_LINE_M * p.kick_dir[1],
                ];
                rec.log(
                    format!("world/robot{s}/plan/target"),
                    &rerun::Points3D::new([to_world(p.target)])
                        .with_radii([0.03])
                        .with_colors([rerun::Color::from_rgb(255, 255, 255)]),
                )?;
                rec.log(
                    format!("world/robot{s}/plan/kick_line"),
                    &rerun::LineStrips3D::new([[to_world(b), to_world(tip)]])
                        .with_colors([rerun::Color::from_rgb(255, 120, 0)]),
                )?;
            }
            None => rec.log(format!("world/robot{s}/plan"), &rerun::Clear::recursive())?,
        }
        if on_field && robot_of[s] == 0 {
            let [x, y, _] = to_world(state.ball_position);
            let r = field.ball_radius as f32;
            rec.log(
                "world/ball",
                &rerun::Points3D::new([[x, y, r]])
                    .with_radii([r])
                    .with_colors([rerun::Color::from_rgb(250, 200, 0)]),
            )?;
        }
    }
    rec.flush_blocking()
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", rrd.display()))?;
    Ok(RrdSummary {
        streams: streams.len(),
        ticks,
    })
}
