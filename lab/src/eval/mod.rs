//! The policies measured as they will run on the robot: fall recovery through the real
//! two-process runtime, the corner scenario over the runtime's tick.

pub mod corners;
pub mod matches;
pub mod own_goals;
pub mod recovery;
