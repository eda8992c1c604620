//! Tinker as a rapier multibody: insertion from the validated URDF, the handles that find its
//! joints again, spawning in a pose with the soles on the ground, and reading joint state.
//!
//! Reduced coordinates (multibody) are the only joint model measured to hold the robot at
//! dt = 10 ms (docs/sources.md §5); impulse joints sag and fall. The loader maps each URDF axis onto the
//! joint's `AngX`, so a joint coordinate equals the URDF joint value, axis sign included.

pub mod hardware;
pub mod lying;
pub mod model;
pub mod sensors;
pub mod servo;

use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
use tinker_shared::{JOINTS, NUM_JOINTS};

use crate::config::SimConfig;
use crate::error::SimError;
use crate::robot::model::RobotModel;

/// Collision group of robot links.
pub const ROBOT_GROUP: Group = Group::GROUP_2;
/// Collision group of the ground and other scenery.
pub const SCENE_GROUP: Group = Group::GROUP_1;

/// Where the robot's parts are in the physics sets.
#[derive(Debug, Clone)]
pub struct RobotHandles {
    /// The torso (`base_link`), root of the multibody.
    pub base: RigidBodyHandle,
    /// Every link body, URDF order.
    pub links: Vec<RigidBodyHandle>,
    /// The child body of each actuated joint, joint-table order.
    pub joint_child: [RigidBodyHandle; NUM_JOINTS],
    /// The parent body of each actuated joint, joint-table order.
    pub joint_parent: [RigidBodyHandle; NUM_JOINTS],
    /// Multibody handle of each actuated joint, joint-table order.
    pub joints: [MultibodyJointHandle; NUM_JOINTS],
    /// Link index within the multibody, joint-table order.
    pub link_ids: [usize; NUM_JOINTS],
    /// Index of each joint's DoF in the generalized coordinates (0..6 are the free base).
    pub dof: [usize; NUM_JOINTS],
    /// Colliders of the two feet (the soles).
    pub feet: Vec<ColliderHandle>,
}

/// Inserts the robot into the sets, with motors, armature and collision groups configured.
pub fn insert_robot(
    model: &RobotModel,
    config: &SimConfig,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
    multibody_joints: &mut MultibodyJointSet,
) -> Result<RobotHandles, SimError> {
    let friction = config.contact.friction as Real;
    let options = UrdfLoaderOptions {
        // The URDF's inertials are the only mass: colliders carry none.
        collider_blueprint: ColliderBuilder::default()
            .density(0.0)
            .friction(friction)
            .restitution(config.contact.restitution as Real)
            // Links collide with the scene (and other robots' links), never with each other.
            .collision_groups(InteractionGroups::new(
                ROBOT_GROUP,
                SCENE_GROUP | ROBOT_GROUP,
                InteractionTestMode::And,
            )),
        rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
        apply_imported_mass_props: true,
        enable_joint_collisions: false,
        squeeze_empty_fixed_links: false,
        ..UrdfLoaderOptions::default()
    };
    let mesh_dir = model
        .path()
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let urdf = UrdfRobot::from_robot(model.urdf(), options, &mesh_dir);
    let link_index: Vec<usize> = urdf.links.iter().map(|l| l.urdf_link_index).collect();
    let joint_index: Vec<usize> = urdf.joints.iter().map(|j| j.urdf_joint_index).collect();
    let handles = urdf.insert_using_multibody_joints(
        bodies,
        colliders,
        multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );

    let robot = model.urdf();
    let base_name = "base_link";
    let base_pos = link_index
        .iter()
        .position(|&i| robot.links[i].name == base_name)
        .ok_or_else(|| SimError::Assembly(format!("no link named {base_name}")))?;
    let links: Vec<RigidBodyHandle> = handles.links.iter().map(|l| l.body).collect();

    let mut joints = [MultibodyJointHandle::invalid(); NUM_JOINTS];
    let mut joint_child = [RigidBodyHandle::invalid(); NUM_JOINTS];
    let mut joint_parent = [RigidBodyHandle::invalid(); NUM_JOINTS];
    let mut link_ids = [0usize; NUM_JOINTS];
    let mut dof = [0usize; NUM_JOINTS];
    let mut feet = Vec::new();
    for (i, spec) in JOINTS.iter().enumerate() {
        let want = model.urdf_joint_index(i);
        let k = joint_index
            .iter()
            .position(|&j| j == want)
            .ok_or_else(|| SimError::Assembly(format!("joint {} was not built", spec.name)))?;
        let h = &handles.joints[k];
        let handle = h
            .joint
            .ok_or_else(|| SimError::Assembly(format!("joint {} closes a loop", spec.name)))?;
        let (mb, link_id) = multibody_joints
            .get_mut(handle)
            .ok_or_else(|| SimError::Assembly(format!("joint {} has no multibody", spec.name)))?;
        let link = mb
            .link_mut(link_id)
            .ok_or_else(|| SimError::Assembly(format!("joint {} has no link", spec.name)))?;
        let data = &mut link.joint.data;
        data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
        data.set_motor_max_force(JointAxis::AngX, spec.effort as Real);
        let assembly = link.assembly_id();
        mb.armature_mut()[assembly] = config.physics.armature as Real;
        joints[i] = handle;
        joint_child[i] = h.link2;
        joint_parent[i] = h.link1;
        link_ids[i] = link_id;
        dof[i] = assembly;
        if spec.kind == tinker_shared::JointKind::Ankle {
            let child_link = links
                .iter()
                .position(|&b| b == h.link2)
                .ok_or_else(|| SimError::Assembly(format!("foot of {} not found", spec.name)))?;
            feet.extend(handles.links[child_link].colliders.iter().map(|c| c.handle));
        }
    }
    let (mb, _) = multibody_joints
        .get(joints[0])
        .ok_or_else(|| SimError::Assembly("robot multibody vanished".into()))?;
    if mb.num_links() != robot.links.len() {
        return Err(SimError::Assembly(format!(
            "the multibody has {} links, the URDF {}: the robot is not one tree",
            mb.num_links(),
            robot.links.len()
        )));
    }
    if feet.is_empty() {
        return Err(SimError::Assembly(
            "the feet have no collision shape".into(),
        ));
    }
    Ok(RobotHandles {
        base: links[base_pos],
        links,
        joint_child,
        joint_parent,
        joints,
        link_ids,
        dof,
        feet,
    })
}

/// Where and how the robot is put down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Joint positions, joint-table order, rad.
    pub joints: [f64; NUM_JOINTS],
    /// Torso origin over the ground, m.
    pub xy: [f64; 2],
    /// Heading about world z, rad.
    pub yaw: f64,
    /// Torso roll and pitch, rad (0 = upright; ±π/2 lies the robot on a side / its back or front).
    pub roll: f64,
    pub pitch: f64,
    /// Gap between the lowest sole point and the ground, m.
    pub clearance: f64,
}

impl Default for Placement {
    /// The nominal crouch at the origin, facing +x, soles on the ground.
    fn default() -> Self {
        Self {
            joints: tinker_shared::joints::nominal_pose(),
            xy: [0.0, 0.0],
            yaw: 0.0,
            roll: 0.0,
            pitch: 0.0,
            clearance: 0.0,
        }
    }
}

/// Puts the robot at rest in `placement`: torso upright, soles level with the ground (plus the
/// clearance), all velocities and forces zero.
pub fn place_robot(
    robot: &RobotHandles,
    bodies: &mut RigidBodySet,
    colliders: &ColliderSet,
    multibody_joints: &mut MultibodyJointSet,
    placement: &Placement,
) {
    let Placement {
        joints: q,
        xy,
        yaw,
        roll,
        pitch,
        clearance,
    } = *placement;
    let (mb, _) = multibody_joints
        .get_mut(robot.joints[0])
        .expect("robot handles come from insert_robot");
    // Joint coordinates: displacements are relative, so subtract the current value.
    let mut disp = vec![0.0; mb.ndofs()];
    for i in 0..NUM_JOINTS {
        let link = mb.link(robot.link_ids[i]).expect("link ids are valid");
        let current = link.joint.coords()[3];
        disp[robot.dof[i]] = q[i] as Real - current;
    }
    mb.apply_displacements(&disp);
    mb.generalized_velocity_mut().fill(0.0);

    let set_root = |bodies: &mut RigidBodySet, z: Real| {
        let pose = Pose::from_parts(
            Vector::new(xy[0] as Real, xy[1] as Real, z),
            Rotation::from_rotation_z(yaw as Real)
                * Rotation::from_rotation_y(pitch as Real)
                * Rotation::from_rotation_x(roll as Real),
        );
        let base = &mut bodies[robot.base];
        base.set_position(pose, true);
        base.set_linvel(Vector::ZERO, true);
        base.set_angvel(Vector::ZERO, true);
    };
    set_root(bodies, 1.0);
    mb.forward_kinematics(bodies, true);
    mb.update_rigid_bodies(bodies, true);

    // Lowest point of the robot in this pose (the soles when upright, the torso or a limb when
    // lying), then lift/lower the whole robot onto the ground.
    let min_z = robot_bounds(robot, bodies, colliders).mins.z;
    set_root(bodies, 1.0 - min_z + clearance as Real);
    mb.forward_kinematics(bodies, true);
    mb.update_rigid_bodies(bodies, true);
    for &h in &robot.links {
        let b = &mut bodies[h];
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
        b.reset_forces(true);
        b.reset_torques(true);
    }
}

/// The world-axis box around every collider of the robot where its bodies are now.
pub fn robot_bounds(robot: &RobotHandles, bodies: &RigidBodySet, colliders: &ColliderSet) -> Aabb {
    let mut bounds = Aabb::new_invalid();
    for &b in &robot.links {
        for &h in bodies[b].colliders() {
            let c = &colliders[h];
            let local = c.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
            let world = bodies[b].position() * local;
            bounds.merge(&c.shape().compute_aabb(&world));
        }
    }
    bounds
}

/// How far inside the current position a speculative stop is placed, rad: just enough for rapier
/// to see the position as "beyond" the stop, small enough that the push-back bias is negligible.
const SPECULATIVE_STOP_GAP: f64 = 1e-5;

/// The joint limits to hand rapier for the next step.
///
/// rapier activates a multibody joint limit only once the joint is already past it, so a joint
/// moving at dq sails up to dq·dt beyond its stop before being pushed back (measured: up to
/// 0.12 rad with random targets at dt = 10 ms). When the joint's velocity would carry it across a
/// limit during this step, the stop is placed at the current position instead: the constraint
/// removes the velocity toward the limit — an inelastic hard stop, as a mechanical end stop is.
/// What remains is the motion gained *within* the step (effort-limited acceleration of light
/// links, ground impacts): measured up to 0.04 rad at 2 substeps, 0.007 rad at 8.
pub fn speculative_limits(spec: &tinker_shared::JointSpec, q: f64, dq: f64, dt: f64) -> [f64; 2] {
    let mut limits = [spec.lower, spec.upper];
    let predicted = q + dq * dt;
    if dq > 0.0 && predicted > spec.upper && q <= spec.upper {
        limits[1] = (q - SPECULATIVE_STOP_GAP).max(spec.lower);
    }
    if dq < 0.0 && predicted < spec.lower && q >= spec.lower {
        limits[0] = (q + SPECULATIVE_STOP_GAP).min(spec.upper);
    }
    limits
}

/// Joint positions and velocities, joint-table order.
pub fn read_joints(
    robot: &RobotHandles,
    multibody_joints: &MultibodyJointSet,
    q: &mut [f64; NUM_JOINTS],
    dq: &mut [f64; NUM_JOINTS],
) {
    let (mb, _) = multibody_joints
        .get(robot.joints[0])
        .expect("robot handles come from insert_robot");
    for i in 0..NUM_JOINTS {
        let link = mb.link(robot.link_ids[i]).expect("link ids are valid");
        q[i] = link.joint.coords()[3] as f64;
        dq[i] = mb.joint_velocity(link)[0] as f64;
    }
}

/// Total mass of the robot as rapier sees it, kg (valid after the first step).
pub fn robot_mass(robot: &RobotHandles, bodies: &RigidBodySet) -> f64 {
    robot.links.iter().map(|&h| bodies[h].mass() as f64).sum()
}
