//! The loaded model's figures, and what happens with a broken robot description.

mod common;

use tinker_shared::JOINTS;
use tinker_sim::{ModelError, RobotModel};

#[test]
fn loaded_figures_equal_the_urdf() {
    let model = common::model();
    let s = model.summary();
    assert_eq!(s.links, 11);
    assert_eq!(s.joints.len(), 10);
    assert!(
        (s.total_mass_kg - 9.877).abs() < 0.01,
        "mass {}",
        s.total_mass_kg
    );

    // Independently of the loader: read the file with urdf-rs and compare joint by joint.
    let raw = urdf_rs::read_file(common::URDF).unwrap();
    assert_eq!(raw.links.len(), s.links);
    let raw_mass: f64 = raw.links.iter().map(|l| l.inertial.mass.value).sum();
    assert_eq!(raw_mass, s.total_mass_kg);
    for (j, spec) in s.joints.iter().zip(JOINTS.iter()) {
        assert_eq!(j.name, spec.name);
        let r = raw.joints.iter().find(|r| r.name == j.name).unwrap();
        assert_eq!(
            (j.lower, j.upper),
            (r.limit.lower, r.limit.upper),
            "{}",
            j.name
        );
        assert_eq!(
            (j.effort, j.velocity),
            (r.limit.effort, r.limit.velocity),
            "{}",
            j.name
        );
        let expected_effort = match spec.kind {
            tinker_shared::JointKind::HipYaw | tinker_shared::JointKind::Ankle => 12.0,
            _ => 20.0,
        };
        assert_eq!(j.effort, expected_effort, "{}", j.name);
        assert_eq!(j.velocity, 20.0, "{}", j.name);
    }
}

#[test]
fn physics_engine_sees_the_urdf_mass() {
    let mut world = common::world();
    world.step(); // rapier computes world mass properties during the first step
    let m = world.robot_mass();
    assert!((m - 9.8772).abs() < 1e-3, "rapier mass {m}");
}

#[test]
fn missing_file_names_the_file() {
    let err = RobotModel::load("/nonexistent/tinker.urdf").unwrap_err();
    assert!(matches!(err, ModelError::Read { .. }));
    assert!(
        err.to_string().contains("/nonexistent/tinker.urdf"),
        "{err}"
    );
}

#[test]
fn malformed_xml_names_the_file_and_problem() {
    let path = common::scratch("malformed.urdf");
    let good = std::fs::read_to_string(common::URDF).unwrap();
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    let err = RobotModel::load(&path).unwrap_err();
    assert!(matches!(err, ModelError::Parse { .. }), "{err}");
    assert!(err.to_string().contains("malformed.urdf"), "{err}");
}

#[test]
fn wrong_limit_or_missing_joint_is_reported() {
    let good = std::fs::read_to_string(common::URDF).unwrap();
    let path = common::scratch("wrong_effort.urdf");
    let text = good.replacen(
        r#"lower="-2.35" upper="0" effort="20""#,
        r#"lower="-2.35" upper="0" effort="200""#,
        1,
    );
    assert_ne!(text, good, "the edit must hit the left knee");
    std::fs::write(&path, text).unwrap();
    let err = RobotModel::load(&path).unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(&err, ModelError::JointMismatch { joint, field: "effort", .. } if joint == "J_L3"),
        "{msg}"
    );
    assert!(
        msg.contains("wrong_effort.urdf") && msg.contains("200"),
        "{msg}"
    );

    let text = good.replace(r#"name="J_R3""#, r#"name="J_R3_renamed""#);
    let err = RobotModel::from_urdf_str(&text, "renamed.urdf").unwrap_err();
    assert!(
        matches!(&err, ModelError::MissingJoint { joint, .. } if joint == "J_R3"),
        "{err}"
    );
}
