//! Typed errors of the simulator crate. Every variant names the offending file or value.

use std::path::PathBuf;

/// Why a robot description could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    #[error("cannot read robot description {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("robot description {path} is not valid URDF: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("robot description {path}: joint {joint} references link {link}, which is not defined")]
    UnknownLink {
        path: PathBuf,
        joint: String,
        link: String,
    },
    #[error(
        "robot description {path}: link {link} is the child of {count} joints (a robot is a tree)"
    )]
    NotATree {
        path: PathBuf,
        link: String,
        count: usize,
    },
    #[error("robot description {path}: expected one root link, found {roots:?}")]
    Roots { path: PathBuf, roots: Vec<String> },
    #[error("robot description {path}: joint {joint} of the joint table is missing")]
    MissingJoint { path: PathBuf, joint: String },
    #[error("robot description {path}: joint {joint} is {found}, expected revolute")]
    NotRevolute {
        path: PathBuf,
        joint: String,
        found: String,
    },
    #[error(
        "robot description {path}: joint {joint} {field} is {found}, the joint table says {expected}"
    )]
    JointMismatch {
        path: PathBuf,
        joint: String,
        field: &'static str,
        found: f64,
        expected: f64,
    },
    #[error("robot description {path}: link {link} has an invalid inertial ({reason})")]
    BadInertial {
        path: PathBuf,
        link: String,
        reason: String,
    },
}

/// Why a simulator configuration was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    #[error("cannot read simulator config {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("simulator config {path} is not valid: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("simulator config: {field} = {value} is out of range ({reason})")]
    OutOfRange {
        field: &'static str,
        value: f64,
        reason: &'static str,
    },
}

/// Why a servo command was refused. The previous command stays in force.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    #[error("joint {joint}: {field} = {value} is not finite")]
    NotFinite {
        joint: &'static str,
        field: &'static str,
        value: f64,
    },
    #[error("joint {joint}: {field} = {value} is negative")]
    NegativeGain {
        joint: &'static str,
        field: &'static str,
        value: f64,
    },
}

/// Anything that stops a simulation from being built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("the robot could not be assembled as one multibody: {0}")]
    Assembly(String),
    #[error("bad scene: {0}")]
    Scene(String),
}
