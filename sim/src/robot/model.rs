//! The robot description: `assets/tinker.urdf` parsed with urdf-rs and checked against the joint
//! table of `tinker-shared` before anything is built from it.
//!
//! The checks run here, not in rapier: rapier3d-urdf indexes links by name without asking, so a
//! joint naming a missing link would panic deep inside the loader. Loading either returns a model
//! whose joints are exactly the table's (names, type, limits, effort, velocity) or an error naming
//! the file and the problem.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;
use tinker_shared::{JOINTS, NUM_JOINTS};
use urdf_rs::{JointType, Robot};

use crate::error::ModelError;

/// Tolerance when comparing URDF figures with the joint table (the URDF prints decimals).
const TABLE_TOLERANCE: f64 = 1e-9;

/// A validated robot description.
#[derive(Debug, Clone)]
pub struct RobotModel {
    path: PathBuf,
    robot: Robot,
    /// For each joint of the table (wire order), its index in `robot.joints`.
    urdf_joint_index: [usize; NUM_JOINTS],
}

/// What `tinker model --json` prints.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ModelSummary {
    pub robot: String,
    pub links: usize,
    pub total_mass_kg: f64,
    pub joints: Vec<JointSummary>,
}

/// One joint as the URDF states it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct JointSummary {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    pub effort: f64,
    pub velocity: f64,
}

impl RobotModel {
    /// Reads and validates a URDF file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref().to_path_buf();
        let text = std::fs::read_to_string(&path).map_err(|source| ModelError::Read {
            path: path.clone(),
            source,
        })?;
        Self::from_urdf_str(&text, path)
    }

    /// Parses and validates URDF text; `path` is only used in messages and to resolve meshes.
    pub fn from_urdf_str(text: &str, path: impl Into<PathBuf>) -> Result<Self, ModelError> {
        let path = path.into();
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
            path: path.clone(),
            message: e.to_string(),
        })?;
        let urdf_joint_index = validate(&robot, &path)?;
        Ok(Self {
            path,
            robot,
            urdf_joint_index,
        })
    }

    /// The file this model came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The parsed URDF.
    pub fn urdf(&self) -> &Robot {
        &self.robot
    }

    /// Index into `urdf().joints` of the table's joint `i`.
    pub fn urdf_joint_index(&self, i: usize) -> usize {
        self.urdf_joint_index[i]
    }

    /// Total mass of all links, kg.
    pub fn total_mass(&self) -> f64 {
        self.robot.links.iter().map(|l| l.inertial.mass.value).sum()
    }

    /// The figures `tinker model` prints, joints in wire order.
    pub fn summary(&self) -> ModelSummary {
        let joints = self
            .urdf_joint_index
            .iter()
            .map(|&k| {
                let j = &self.robot.joints[k];
                JointSummary {
                    name: j.name.clone(),
                    lower: j.limit.lower,
                    upper: j.limit.upper,
                    effort: j.limit.effort,
                    velocity: j.limit.velocity,
                }
            })
            .collect();
        ModelSummary {
            robot: self.robot.name.clone(),
            links: self.robot.links.len(),
            total_mass_kg: self.total_mass(),
            joints,
        }
    }
}

fn validate(robot: &Robot, path: &Path) -> Result<[usize; NUM_JOINTS], ModelError> {
    let path = path.to_path_buf();
    for link in &robot.links {
        let m = link.inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(ModelError::BadInertial {
                path,
                link: link.name.clone(),
                reason: format!("mass {m}"),
            });
        }
        let i = &link.inertial.inertia;
        if ![i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz]
            .iter()
            .all(|v| v.is_finite())
            || i.ixx < 0.0
            || i.iyy < 0.0
            || i.izz < 0.0
        {
            return Err(ModelError::BadInertial {
                path,
                link: link.name.clone(),
                reason: "inertia tensor is not finite or has a negative diagonal".into(),
            });
        }
    }

    // Tree structure: every joint names existing links, each link has at most one parent joint,
    // exactly one link has none.
    let mut parents: HashMap<&str, usize> = robot
        .links
        .iter()
        .map(|l| (l.name.as_str(), 0usize))
        .collect();
    for joint in &robot.joints {
        for link in [&joint.parent.link, &joint.child.link] {
            if !parents.contains_key(link.as_str()) {
                return Err(ModelError::UnknownLink {
                    path,
                    joint: joint.name.clone(),
                    link: link.clone(),
                });
            }
        }
        *parents
            .get_mut(joint.child.link.as_str())
            .expect("checked above") += 1;
    }
    if let Some((link, &count)) = parents.iter().find(|(_, c)| **c > 1) {
        return Err(ModelError::NotATree {
            path,
            link: link.to_string(),
            count,
        });
    }
    let mut roots: Vec<String> = parents
        .iter()
        .filter(|(_, c)| **c == 0)
        .map(|(l, _)| l.to_string())
        .collect();
    if roots.len() != 1 {
        roots.sort();
        return Err(ModelError::Roots { path, roots });
    }

    // The joint table.
    let mut index = [0usize; NUM_JOINTS];
    for (slot, spec) in index.iter_mut().zip(JOINTS.iter()) {
        let k = robot
            .joints
            .iter()
            .position(|j| j.name == spec.name)
            .ok_or_else(|| ModelError::MissingJoint {
                path: path.clone(),
                joint: spec.name.to_string(),
            })?;
        let joint = &robot.joints[k];
        if !matches!(joint.joint_type, JointType::Revolute) {
            return Err(ModelError::NotRevolute {
                path,
                joint: spec.name.to_string(),
                found: format!("{:?}", joint.joint_type).to_lowercase(),
            });
        }
        let checks = [
            ("lower", joint.limit.lower, spec.lower),
            ("upper", joint.limit.upper, spec.upper),
            ("effort", joint.limit.effort, spec.effort),
            ("velocity", joint.limit.velocity, spec.velocity),
        ];
        for (field, found, expected) in checks {
            if (found - expected).abs().is_nan() || (found - expected).abs() > TABLE_TOLERANCE {
                return Err(ModelError::JointMismatch {
                    path,
                    joint: spec.name.to_string(),
                    field,
                    found,
                    expected,
                });
            }
        }
        *slot = k;
    }
    Ok(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = r#"<robot name="r">
      <link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="J_L0" type="revolute"><parent link="a"/><child link="nope"/><limit lower="-0.7" upper="0.7" effort="12" velocity="20"/></joint>
    </robot>"#;

    #[test]
    fn unknown_link_is_named() {
        let err = RobotModel::from_urdf_str(TINY, "tiny.urdf").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, ModelError::UnknownLink { .. }), "{msg}");
        assert!(msg.contains("tiny.urdf") && msg.contains("nope"), "{msg}");
    }

    #[test]
    fn missing_table_joint_is_named() {
        let text = TINY.replace("nope", "b");
        let err = RobotModel::from_urdf_str(&text, "tiny.urdf").unwrap_err();
        assert!(
            matches!(&err, ModelError::MissingJoint { joint, .. } if joint == "J_L1"),
            "{err}"
        );
    }
}
