//! Service names and QoS figures both sides must agree on.

use crate::messages::LAYOUT_VERSION;

/// Longest robot id accepted (it becomes part of a shared-memory file name).
pub const MAX_ROBOT_ID_LEN: usize = 32;

/// The state service of robot `id`: `tinker/v<layout>/<id>/state`. The layout version is in the
/// name so that a stale service of an older build is never opened by mistake.
pub fn state_service(id: &str) -> String {
    format!("tinker/v{LAYOUT_VERSION}/{id}/state")
}

/// The command service of robot `id`: `tinker/v<layout>/<id>/command`.
pub fn command_service(id: &str) -> String {
    format!("tinker/v{LAYOUT_VERSION}/{id}/command")
}

/// Checks a robot id: 1–32 characters of `[A-Za-z0-9_-]`.
pub fn validate_robot_id(id: &str) -> Result<(), String> {
    if id.is_empty() || id.len() > MAX_ROBOT_ID_LEN {
        return Err(format!(
            "robot id {id:?} must be 1 to {MAX_ROBOT_ID_LEN} characters"
        ));
    }
    if let Some(c) = id
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        return Err(format!(
            "robot id {id:?} contains {c:?}; use letters, digits, '_' or '-'"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_ids() {
        assert_eq!(
            state_service("t1"),
            format!("tinker/v{LAYOUT_VERSION}/t1/state")
        );
        assert!(validate_robot_id("tinker-1").is_ok());
        assert!(validate_robot_id("").is_err());
        assert!(validate_robot_id("a/b").is_err());
        assert!(validate_robot_id(&"x".repeat(33)).is_err());
    }
}
