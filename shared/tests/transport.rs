//! The transport refuses what it must: a peer speaking another message layout.

use iceoryx2::prelude::*;
use tinker_shared::RobotState;
use tinker_shared::services::state_service;
use tinker_shared::transport::{ControllerPorts, RobotPorts, TransportError};

/// A different message layout, as an older or newer build would have.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[type_name("tinker::RobotState/v0")]
struct OldRobotState {
    seq: u64,
    q: [f64; 12],
}

#[test]
fn a_peer_with_another_layout_is_refused_clearly() {
    let id = format!("layout{}", std::process::id());
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let name: ServiceName = state_service(&id).as_str().try_into().unwrap();
    let _old = node
        .service_builder(&name)
        .publish_subscribe::<OldRobotState>()
        .open_or_create()
        .unwrap();
    let err = match ControllerPorts::open(&id, "layout-test") {
        Err(e) => e,
        Ok(_) => panic!("a controller must not connect to a service of another layout"),
    };
    assert!(
        matches!(err, TransportError::LayoutMismatch { .. }),
        "{err}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains(&state_service(&id)) && msg.contains("different message layout"),
        "{msg}"
    );
}

#[test]
fn robot_and_controller_ports_exchange_a_state() {
    let id = format!("loop{}", std::process::id());
    let mut robot = RobotPorts::open(&id, "loop-robot").unwrap();
    let mut controller = ControllerPorts::open(&id, "loop-controller").unwrap();
    let mut s = RobotState::zeroed();
    for seq in [1, 2, 3, 7] {
        s.seq = seq;
        robot.send_state(&s).unwrap();
    }
    let newest = controller.newest_state().unwrap().expect("a state arrived");
    assert_eq!(newest.seq, 7);
    assert_eq!(controller.state_seq.received, 4);
    assert_eq!(
        controller.state_seq.gaps, 3,
        "seq 4..6 never arrived and are counted"
    );
    assert!(controller.newest_state().unwrap().is_none());
}
