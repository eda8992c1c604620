//! A trained policy as the training environments run it — the opponent's networks, the FRN
//! that gets a BSKN episode's robot up, the BSKN an FRN episode hands over to: the runtime's
//! MLP with the trainer's vectorised tanh (`dense::fast_tanh`, within 3e-7 of libm's) in its
//! hidden layers, as the policy under training runs. Evaluations and the runtime run the
//! network with libm's tanh ([`tinker_controller::mlp::MlpPolicy`]).

use tinker_controller::mlp::Mlp;
use tinker_controller::observation::{OBS_DIM, ObservationLayout};
use tinker_controller::policy::Policy;
use tinker_shared::NUM_JOINTS;

use crate::dense::fast_tanh;

/// A frozen policy in a training environment.
#[derive(Debug, Clone)]
pub struct FrozenPolicy {
    name: String,
    mlp: Mlp,
}

impl FrozenPolicy {
    pub fn new(name: impl Into<String>, mlp: Mlp) -> Self {
        Self {
            name: name.into(),
            mlp,
        }
    }
}

impl Policy for FrozenPolicy {
    fn name(&self) -> &str {
        &self.name
    }

    fn act(&mut self, observation: &[f32; OBS_DIM], action: &mut [f32; NUM_JOINTS]) {
        self.mlp.forward_with(observation, action, fast_tanh);
    }

    fn layout(&self) -> ObservationLayout {
        self.mlp.layout()
    }
}
