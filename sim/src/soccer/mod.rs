//! Soccer around the simulated robots: the field with its ball and goals, the referee, what a
//! robot perceives of them, fall counting, and the hook that runs a match in the process loop.

pub mod falls;
pub mod field;
pub mod match_hook;
pub mod perception;
pub mod referee;
