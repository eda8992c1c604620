//! The policy slot: 58 observations in, 10 actions out, no allocation.

use crate::observation::OBS_DIM;
use tinker_shared::NUM_JOINTS;

/// A control policy. `act` runs inside the real-time tick: it must not allocate, lock or block.
pub trait Policy: Send {
    /// A short name for logs and telemetry.
    fn name(&self) -> &str;
    /// Writes the raw action (nominally in [−1, 1]; the tick clips) for this observation.
    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]);
    /// Called when the policy becomes active again, to clear any internal state.
    fn reset(&mut self) {}
}

/// The zero residual: the robot runs the pure oscillator. Lets everything run before training.
#[derive(Debug, Clone, Default)]
pub struct ZeroPolicy;

impl Policy for ZeroPolicy {
    fn name(&self) -> &str {
        "zero"
    }

    fn act(&mut self, _observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        action.fill(0.0);
    }
}
