//! `tinker-sim`: the simulated Tinker hardware.
//!
//! The robot comes from `assets/tinker.urdf` ([`RobotModel`]), checked against the joint table,
//! and becomes a rapier multibody with PD servos that behave like the real motor drivers
//! ([`servo`]), an IMU and encoders ([`sensors`]) on flat ground ([`SimWorld`]). A
//! [`stand`] scenario measures whether the servos alone hold the crouch.
//!
//! ```no_run
//! use tinker_sim::{RobotModel, SimConfig, SimWorld};
//! let model = RobotModel::load("assets/tinker.urdf")?;
//! let mut world = SimWorld::new(&model, &SimConfig::default())?;
//! world.push([0.0, 3.0, 0.0]); // 3 N·s sideways on the torso
//! for _ in 0..100 {
//!     world.step();
//! }
//! println!("torso height {:.3} m", world.readings().truth.base_position[2]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bridge;
pub mod config;
pub mod error;
pub mod falls;
pub mod faults;
pub mod field;
pub mod hardware;
pub mod hops;
pub mod model;
pub mod perception;
pub mod process;
pub mod referee;
pub mod robot;
pub mod sensors;
pub mod servo;
pub mod soccer;
pub mod stand;
pub mod watchdog;
pub mod world;

pub use config::SimConfig;
pub use error::{CommandError, ConfigError, ModelError, SimError};
pub use field::{FieldSpec, GoalSide};
pub use hardware::RobotHardware;
pub use model::{ModelSummary, RobotModel};
pub use robot::Placement;
pub use sensors::Exteroception;
pub use sensors::SensorReadings;
pub use servo::{ServoCommand, ServoMode};
pub use world::{Scene, SimWorld};

/// Path of the shipped robot description, relative to the repository root.
pub const DEFAULT_URDF: &str = "assets/tinker.urdf";
