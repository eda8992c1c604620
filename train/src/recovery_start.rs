//! The fall-recovery episodes' kinds of start — knocked down from standing, or lying on a side,
//! the front or the back — the unit the assist curriculum counts and the recorded starts are
//! sorted into. Its own module so the task, the curriculum and the recorded starts all depend
//! on it and not on each other.

/// How an episode starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Start {
    KnockDown,
    /// Lying, rotated about body x (a side) or y (front or back), sign of the rotation.
    LyingRoll(i8),
    LyingPitch(i8),
}

impl Start {
    /// Every start, in the curriculum's order.
    pub const ALL: [Start; 5] = [
        Start::KnockDown,
        Start::LyingRoll(1),
        Start::LyingRoll(-1),
        Start::LyingPitch(1),
        Start::LyingPitch(-1),
    ];

    /// The start of the mirror image (`tinker_controller::mirror`): lying on the other side;
    /// a knock-down, the front and the back are their own images.
    pub fn image(self) -> Start {
        match self {
            Start::LyingRoll(s) => Start::LyingRoll(-s),
            other => other,
        }
    }

    pub fn index(self) -> usize {
        match self {
            Start::KnockDown => 0,
            Start::LyingRoll(s) if s > 0 => 1,
            Start::LyingRoll(_) => 2,
            Start::LyingPitch(s) if s > 0 => 3,
            Start::LyingPitch(_) => 4,
        }
    }
}
