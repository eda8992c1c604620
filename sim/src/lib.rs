//! `tinker-sim`: the simulated Tinker hardware.
//!
//! The robot comes from `assets/tinker.urdf` ([`RobotModel`]), checked against the joint table,
//! and becomes a rapier multibody with PD servos that behave like the real motor drivers
//! ([`robot::servo`]), an IMU and encoders ([`robot::sensors`]) on flat ground ([`SimWorld`]). A
//! [`stand`] scenario measures whether the servos alone hold the crouch.
//!
//! Modules by concern: [`robot`] (the model, the multibody, servos, sensors, the hardware
//! trait's simulated side), [`soccer`] (field, referee, perception, fall counting, the match
//! hook), [`process`] (the simulator process on the wire: the loop, the command bridge, hop
//! timing, injected faults, the watchdog), [`world`] (robots and field in one rapier world).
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

pub mod config;
pub mod error;
pub mod process;
pub mod robot;
pub mod soccer;
pub mod stand;
pub mod world;

pub use config::SimConfig;
pub use error::{CommandError, ConfigError, ModelError, SimError};
pub use robot::Placement;
pub use robot::hardware::RobotHardware;
pub use robot::model::{ModelSummary, RobotModel};
pub use robot::sensors::{Exteroception, SensorReadings};
pub use robot::servo::{ServoCommand, ServoMode};
pub use soccer::field::{FieldSpec, GoalSide};
pub use world::{Scene, SimWorld};

/// Path of the shipped robot description, relative to the repository root.
pub const DEFAULT_URDF: &str = "assets/tinker.urdf";
