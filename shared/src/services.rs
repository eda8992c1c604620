//! Service names and QoS figures both sides must agree on.

/// Longest robot id accepted (it becomes part of a shared-memory file name).
pub const MAX_ROBOT_ID_LEN: usize = 32;

/// The state service of robot `id`: `tinker/<id>/state`. The layout version is *not* in the name
/// but in the payload type name (`tinker::RobotState/v1`): a process built with another layout
/// opens the same service and is refused by iceoryx2's type check, with a clear error, instead of
/// silently waiting on a service nobody serves.
pub fn state_service(id: &str) -> String {
    format!("tinker/{id}/state")
}

/// The command service of robot `id`: `tinker/<id>/command`.
pub fn command_service(id: &str) -> String {
    format!("tinker/{id}/command")
}

/// Default robot id.
pub const DEFAULT_ROBOT_ID: &str = "tinker";

/// Capacity of each subscriber's queue. With safe overflow the newest sample displaces the oldest
/// (newest wins); readers detect the displaced ones from seq gaps and count them.
pub const SUBSCRIBER_BUFFER: usize = 4;
/// Subscribers allowed on the state service (controller, recorder, monitor, benchmark).
pub const MAX_STATE_SUBSCRIBERS: usize = 8;
/// Subscribers allowed on the command service (robot, recorder, monitor).
pub const MAX_COMMAND_SUBSCRIBERS: usize = 4;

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

/// The two robot ids of a match under base id `robot`: `<robot>-0`, `<robot>-1`.
pub fn match_robot_ids(robot: &str) -> [String; 2] {
    [format!("{robot}-0"), format!("{robot}-1")]
}

/// A robot's index in a match from its id ([`match_robot_ids`]: ending in -0 or -1); any other
/// id is robot 0, the one a single-robot scene has.
pub fn match_robot_index(id: &str) -> usize {
    usize::from(id.ends_with("-1"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_ids() {
        assert_eq!(state_service("t1"), "tinker/t1/state");
        assert_eq!(command_service("t1"), "tinker/t1/command");
        assert!(validate_robot_id("tinker-1").is_ok());
        assert!(validate_robot_id("").is_err());
        assert!(validate_robot_id("a/b").is_err());
        assert!(validate_robot_id(&"x".repeat(33)).is_err());
    }
}
