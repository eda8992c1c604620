//! A get-up start: an episode that begins with the robot lying, a frozen FRN in the fallen
//! slot getting it up, and the learner's part beginning at the runtime's hand-over — judged by
//! the controller's own posture state machine and rise rule, fed as the tick feeds it. Nothing
//! is rewarded or judged before the hand-over (it is the FRN's), and a get-up that has not come
//! within the recovery evaluation's 10 s ends the episode. The BSKN's and the walk's tasks
//! share it: in matches the walking network is handed most robots right after a get-up.

use tinker_controller::TickConfig;
use tinker_controller::getup::GetUp;
use tinker_controller::posture::{Posture, PostureFsm, RiseRule};

use crate::env::Outcome;

/// The runtime's tick with a walking network in the standing slot (`TickConfig::walking`), the
/// FRN run with `get_up` and handing over by `rise`: what a walking network's task and the
/// training opponent play under.
pub fn walking_tick(rise: RiseRule, get_up: GetUp) -> TickConfig {
    get_up.onto(TickConfig {
        rise,
        ..TickConfig::walking()
    })
}

/// Steps a get-up start waits for the FRN to hand the robot over before it gives up (the
/// recovery evaluation's 10 s).
pub const GETUP_LIMIT_STEPS: u32 = 1000;

/// The hand-over of one episode: waiting for it, or past it (a standing start is past it).
#[derive(Debug, Clone)]
pub struct HandOver {
    /// The posture state machine while the FRN has the robot (None once handed over).
    waiting: Option<PostureFsm>,
}

impl HandOver {
    /// A standing start: the learner has the robot from the first step.
    pub fn standing() -> Self {
        Self { waiting: None }
    }

    /// A lying start: the FRN has the robot until the posture FSM says standing.
    pub fn lying() -> Self {
        Self {
            waiting: Some(PostureFsm::new(Posture::Fallen)),
        }
    }

    /// After a step, `step` steps into the episode, the torso at orientation `q` and height
    /// `z`: `Err(outcome)` while the FRN still has the robot (continue, or fail once it has
    /// taken too long), `Ok(handed)` once the learner has it — `handed` is whether this step
    /// is the hand-over itself.
    pub fn waiting(
        &mut self,
        rise: &RiseRule,
        q: [f64; 4],
        z: f64,
        step: u32,
    ) -> Result<bool, Outcome> {
        let Some(fsm) = &mut self.waiting else {
            return Ok(false);
        };
        if fsm.update(rise.raw_fallen(fsm.state(), q, z)) {
            self.waiting = None;
            return Ok(true);
        }
        Err(if step >= GETUP_LIMIT_STEPS {
            Outcome::Failure
        } else {
            Outcome::Continue
        })
    }
}
