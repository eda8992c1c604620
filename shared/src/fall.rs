//! The raw fall rule: how far the torso is from upright, and when the robot counts as fallen.
//!
//! The paper's rule is "fallen when tilt > 25° or the torso is too low". Tilt is the angle between
//! the torso's up axis and world up, computed from the orientation quaternion alone, so the same
//! function works on the IMU of the real robot and on ground truth in the simulator. Both sides
//! of the wire use it: the controller's posture state machine debounces it, the simulator counts
//! falls by it.

/// Tilt above which the robot counts as fallen, degrees (the paper's 25°).
pub const FALL_TILT_DEG: f64 = 25.0;

/// Base-origin height below which the robot counts as fallen, metres above the ground.
///
/// Measured in this simulator (docs/sources.md §6): standing 0.30–0.32 m, the oscillator's mean
/// 0.29–0.32 m, lying on back, front or side 0.150–0.154 m. 0.22 m sits between with a margin of
/// ~7 cm either way; tilt usually catches a fall first, the height mainly detects lying.
pub const FALL_HEIGHT_M: f64 = 0.22;

/// Angle between the torso up axis and world up, radians, from a unit quaternion `[w, x, y, z]`
/// (body → world). The world-frame z component of the body z axis is `1 − 2(x² + y²)`.
pub fn tilt_rad(q_wxyz: [f64; 4]) -> f64 {
    let [w, x, y, z] = q_wxyz;
    let n2 = w * w + x * x + y * y + z * z;
    if !(n2.is_finite() && n2 > 0.0) {
        return f64::NAN;
    }
    let up_z = 1.0 - 2.0 * (x * x + y * y) / n2;
    up_z.clamp(-1.0, 1.0).acos()
}

/// Tilt in degrees.
pub fn tilt_deg(q_wxyz: [f64; 4]) -> f64 {
    tilt_rad(q_wxyz).to_degrees()
}

/// The raw (not debounced) fallen test: tilt > 25° or base height below [`FALL_HEIGHT_M`].
/// A non-finite input counts as fallen: the safe reading of a broken sensor.
pub fn is_fallen_raw(q_wxyz: [f64; 4], base_height_m: f64) -> bool {
    let tilt = tilt_deg(q_wxyz);
    !(tilt.is_finite() && base_height_m.is_finite())
        || tilt > FALL_TILT_DEG
        || base_height_m < FALL_HEIGHT_M
}
