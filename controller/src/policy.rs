//! The policy slot: the observation in (58 or 68 values read, by the network's layout), 10
//! actions out, no allocation.

use crate::observation::{OBS_DIM, ObservationLayout};
use tinker_shared::NUM_JOINTS;

/// A control policy. `act` runs inside the real-time tick: it must not allocate, lock or block.
pub trait Policy: Send {
    /// A short name for logs and telemetry.
    fn name(&self) -> &str;
    /// Writes the raw action (nominally in [−1, 1]; the tick clips) for this observation.
    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]);
    /// The observation it reads (the tick shows a [`ObservationLayout::Base`] BSKN the plan by
    /// its target in place of the ball, a [`ObservationLayout::Planned`] one by the plan block).
    fn layout(&self) -> ObservationLayout {
        ObservationLayout::Base
    }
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
