//! The iceoryx2 services joining robot and controller, opened the same way by both sides.
//!
//! QoS, stated once here: publish-subscribe over `ipc` shared memory; **one publisher per
//! service** (a second controller cannot inject commands, a second simulator cannot inject
//! states); subscriber queues of [`SUBSCRIBER_BUFFER`] with safe overflow (newest wins, and the
//! reader counts what was displaced from seq gaps); no history (late joiners handshake instead).
//! At start-up every process removes the stale resources of dead nodes (a SIGKILLed peer leaves
//! them behind) before opening anything.

use crate::services::{
    MAX_COMMAND_SUBSCRIBERS, MAX_STATE_SUBSCRIBERS, SUBSCRIBER_BUFFER, command_service,
    state_service, validate_robot_id,
};
use crate::{JointCommand, LAYOUT_VERSION, RobotState};
use iceoryx2::node::{Node, NodeBuilder};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;

/// The iceoryx2 service flavour: inter-process shared memory.
pub type Ipc = ipc::Service;

/// Transport failures, with what was being opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TransportError {
    #[error("invalid robot id: {0}")]
    RobotId(String),
    #[error("cannot create the iceoryx2 node {name}: {message}")]
    Node { name: String, message: String },
    #[error(
        "service {service} was created by a process with a different message layout \
         (this build speaks layout v{LAYOUT_VERSION}); stop the other process or rebuild it"
    )]
    LayoutMismatch { service: String },
    #[error("cannot open service {service}: {message}")]
    Service { service: String, message: String },
    /// The shared-memory file system is missing, read-only or (nearly) full; the message says
    /// what to do.
    #[error("{problem}")]
    SharedMemory { problem: String },
    #[error(
        "another process already publishes on {service}: only one publisher is allowed \
         (is a second {role} running?)"
    )]
    SecondPublisher { service: String, role: &'static str },
    #[error("cannot create a {port} port on {service}: {message}")]
    Port {
        service: String,
        port: &'static str,
        message: String,
    },
    #[error("sending on {service} failed: {message}")]
    Send { service: String, message: String },
    #[error("receiving on {service} failed: {message}")]
    Receive { service: String, message: String },
}

/// Creates a node named `name` and removes the resources of dead nodes. Signal handling is left
/// to the process (it decides how to stop cleanly).
pub fn open_node(name: &str) -> Result<(Node<Ipc>, u64), TransportError> {
    // iceoryx2 warns on stderr that it runs without a config file; the defaults are what we want.
    set_log_level(LogLevel::Error);
    if let Some(problem) = shared_memory_problem(SHM_DIR, &format!("node {name}")) {
        return Err(TransportError::SharedMemory { problem });
    }
    let node_name: NodeName = name.try_into().map_err(|e| TransportError::Node {
        name: name.to_string(),
        message: format!("{e:?}"),
    })?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| TransportError::Node {
            name: name.to_string(),
            message: format!("{e:?}"),
        })?;
    let cleaned = node.try_cleanup_dead_nodes();
    Ok((node, cleaned.cleanups))
}

fn open_service<T>(
    node: &Node<Ipc>,
    name: &str,
    max_subscribers: usize,
) -> Result<PortFactory<Ipc, T, ()>, TransportError>
where
    T: std::fmt::Debug + ZeroCopySend + 'static,
{
    let service_name: ServiceName = name.try_into().map_err(|e| TransportError::Service {
        service: name.to_string(),
        message: format!("{e:?}"),
    })?;
    node.service_builder(&service_name)
        .publish_subscribe::<T>()
        .max_publishers(1)
        .max_subscribers(max_subscribers)
        .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| {
            let text = format!("{e:?}");
            if text.contains("IncompatibleTypes") {
                TransportError::LayoutMismatch {
                    service: name.to_string(),
                }
            } else if let Some(problem) = shared_memory_problem(SHM_DIR, &format!("service {name}"))
            {
                TransportError::SharedMemory { problem }
            } else {
                TransportError::Service {
                    service: name.to_string(),
                    message: text,
                }
            }
        })
}

/// Where iceoryx2 keeps its shared memory.
const SHM_DIR: &str = "/dev/shm";

/// Below this much free space in the shared-memory directory a process refuses to start: its
/// services' files are created sparse and a write past the file system's end is a SIGBUS
/// (seen: a 16 kB /dev/shm killed the simulator so; one robot's services fit in 128 kB).
const SHM_MIN_FREE_BYTES: u64 = 1 << 20;

/// What is wrong with the shared-memory directory `dir` for `what` (a node or service), in
/// words that say what to do — or None if it looks usable.
pub fn shared_memory_problem(dir: &str, what: &str) -> Option<String> {
    let Ok(c_dir) = std::ffi::CString::new(dir) else {
        return Some(format!("{dir} is not a usable path for {what}"));
    };
    // SAFETY: statvfs(3) writes into the zeroed struct we own; the path is a valid C string.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c_dir.as_ptr(), &mut st) } != 0 {
        return Some(format!(
            "there is no {dir} for {what}: iceoryx2 needs a shared-memory file system there \
             (mount one: `mount -t tmpfs -o size=64m tmpfs {dir}`)"
        ));
    }
    // SAFETY: access(2) on a valid C string.
    if st.f_flag & libc::ST_RDONLY != 0 || unsafe { libc::access(c_dir.as_ptr(), libc::W_OK) } != 0
    {
        return Some(format!(
            "{dir} is not writable for {what}: iceoryx2 keeps its shared memory there \
             (check its mount and permissions: `ls -ld {dir}`)"
        ));
    }
    let free = st.f_bavail as u64 * st.f_frsize as u64;
    (free < SHM_MIN_FREE_BYTES).then(|| {
        format!(
            "no space left in {dir} for {what} ({} kB free, at least {} kB needed): remove \
             stale files there or enlarge it (`df -h {dir}`)",
            free / 1024,
            SHM_MIN_FREE_BYTES / 1024
        )
    })
}

fn publisher<T: std::fmt::Debug + ZeroCopySend + 'static>(
    factory: &PortFactory<Ipc, T, ()>,
    service: &str,
    role: &'static str,
) -> Result<Publisher<Ipc, T, ()>, TransportError> {
    factory.publisher_builder().create().map_err(|e| {
        let text = format!("{e:?}");
        if text.contains("ExceedsMaxSupportedPublishers") {
            TransportError::SecondPublisher {
                service: service.to_string(),
                role,
            }
        } else if let Some(problem) = shared_memory_problem(SHM_DIR, &format!("service {service}"))
        {
            TransportError::SharedMemory { problem }
        } else {
            TransportError::Port {
                service: service.to_string(),
                port: "publisher",
                message: text,
            }
        }
    })
}

fn subscriber<T: std::fmt::Debug + ZeroCopySend + 'static>(
    factory: &PortFactory<Ipc, T, ()>,
    service: &str,
) -> Result<Subscriber<Ipc, T, ()>, TransportError> {
    factory
        .subscriber_builder()
        .create()
        .map_err(|e| TransportError::Port {
            service: service.to_string(),
            port: "subscriber",
            message: format!("{e:?}"),
        })
}

/// Seq bookkeeping of a subscriber: how many samples were displaced (newest-wins) or arrived out
/// of order, so nothing disappears uncounted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeqTracker {
    last: u64,
    pub received: u64,
    /// Samples skipped between two received ones (overwritten in the queue or never sent).
    pub gaps: u64,
    /// Samples whose seq was not above the previous one.
    pub repeats: u64,
}

impl SeqTracker {
    pub fn observe(&mut self, seq: u64) {
        self.received += 1;
        if seq > self.last {
            if self.last != 0 {
                self.gaps += seq - self.last - 1;
            }
            self.last = seq;
        } else {
            self.repeats += 1;
        }
    }
}

/// Drains a subscriber, keeping only the newest sample (copied out: 0.5 KB).
fn newest<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    sub: &Subscriber<Ipc, T, ()>,
    service: &str,
    seq_of: impl Fn(&T) -> u64,
    tracker: &mut SeqTracker,
) -> Result<Option<T>, TransportError> {
    let mut out = None;
    loop {
        match sub.receive() {
            Ok(Some(sample)) => {
                let value: T = *sample;
                tracker.observe(seq_of(&value));
                out = Some(value);
            }
            Ok(None) => return Ok(out),
            Err(e) => {
                return Err(TransportError::Receive {
                    service: service.to_string(),
                    message: format!("{e:?}"),
                });
            }
        }
    }
}

fn send<T: std::fmt::Debug + ZeroCopySend + Copy + 'static>(
    publisher: &Publisher<Ipc, T, ()>,
    service: &str,
    value: T,
) -> Result<(), TransportError> {
    let err = |e: String| TransportError::Send {
        service: service.to_string(),
        message: e,
    };
    let sample = publisher.loan_uninit().map_err(|e| err(format!("{e:?}")))?;
    sample
        .write_payload(value)
        .send()
        .map_err(|e| err(format!("{e:?}")))?;
    Ok(())
}

/// A node with both services of one robot opened, the common first step of every end.
struct RobotServices {
    node: Node<Ipc>,
    state_name: String,
    command_name: String,
    states: PortFactory<Ipc, RobotState, ()>,
    commands: PortFactory<Ipc, JointCommand, ()>,
    cleaned: u64,
}

impl RobotServices {
    fn open(robot_id: &str, node_name: &str) -> Result<Self, TransportError> {
        validate_robot_id(robot_id).map_err(TransportError::RobotId)?;
        let (node, cleaned) = open_node(node_name)?;
        let state_name = state_service(robot_id);
        let command_name = command_service(robot_id);
        let states = open_service::<RobotState>(&node, &state_name, MAX_STATE_SUBSCRIBERS)?;
        let commands = open_service::<JointCommand>(&node, &command_name, MAX_COMMAND_SUBSCRIBERS)?;
        Ok(Self {
            node,
            state_name,
            command_name,
            states,
            commands,
            cleaned,
        })
    }
}

/// The controller's end: reads states, publishes commands.
pub struct ControllerPorts {
    _node: Node<Ipc>,
    state_name: String,
    command_name: String,
    states: Subscriber<Ipc, RobotState, ()>,
    commands: Publisher<Ipc, JointCommand, ()>,
    pub state_seq: SeqTracker,
    /// Dead nodes cleaned up at start.
    pub cleaned_dead_nodes: u64,
}

impl ControllerPorts {
    pub fn open(robot_id: &str, node_name: &str) -> Result<Self, TransportError> {
        let s = RobotServices::open(robot_id, node_name)?;
        let states = subscriber(&s.states, &s.state_name)?;
        let commands = publisher(&s.commands, &s.command_name, "controller")?;
        Ok(Self {
            _node: s.node,
            state_name: s.state_name,
            command_name: s.command_name,
            states,
            commands,
            state_seq: SeqTracker::default(),
            cleaned_dead_nodes: s.cleaned,
        })
    }

    /// The newest state that arrived since the last call, if any.
    pub fn newest_state(&mut self) -> Result<Option<RobotState>, TransportError> {
        newest(
            &self.states,
            &self.state_name,
            |s| s.seq,
            &mut self.state_seq,
        )
    }

    pub fn send_command(&mut self, cmd: &JointCommand) -> Result<(), TransportError> {
        send(&self.commands, &self.command_name, *cmd)
    }
}

/// The robot's end (simulator or hardware bridge): publishes states, reads commands.
pub struct RobotPorts {
    _node: Node<Ipc>,
    state_name: String,
    command_name: String,
    states: Publisher<Ipc, RobotState, ()>,
    commands: Subscriber<Ipc, JointCommand, ()>,
    pub command_seq: SeqTracker,
    pub cleaned_dead_nodes: u64,
}

impl RobotPorts {
    pub fn open(robot_id: &str, node_name: &str) -> Result<Self, TransportError> {
        let s = RobotServices::open(robot_id, node_name)?;
        let states = publisher(&s.states, &s.state_name, "simulator or robot bridge")?;
        let commands = subscriber(&s.commands, &s.command_name)?;
        Ok(Self {
            _node: s.node,
            state_name: s.state_name,
            command_name: s.command_name,
            states,
            commands,
            command_seq: SeqTracker::default(),
            cleaned_dead_nodes: s.cleaned,
        })
    }

    pub fn send_state(&mut self, state: &RobotState) -> Result<(), TransportError> {
        send(&self.states, &self.state_name, *state)
    }

    /// The newest command that arrived since the last call, if any.
    pub fn newest_command(&mut self) -> Result<Option<JointCommand>, TransportError> {
        newest(
            &self.commands,
            &self.command_name,
            |c| c.seq,
            &mut self.command_seq,
        )
    }
}

/// A passive observer of both services (status lines, recorders): never publishes.
pub struct MonitorPorts {
    _node: Node<Ipc>,
    state_name: String,
    command_name: String,
    states: Subscriber<Ipc, RobotState, ()>,
    commands: Subscriber<Ipc, JointCommand, ()>,
    state_service: PortFactory<Ipc, RobotState, ()>,
    pub state_seq: SeqTracker,
    pub command_seq: SeqTracker,
}

impl MonitorPorts {
    pub fn open(robot_id: &str, node_name: &str) -> Result<Self, TransportError> {
        let s = RobotServices::open(robot_id, node_name)?;
        let states = subscriber(&s.states, &s.state_name)?;
        let commands = subscriber(&s.commands, &s.command_name)?;
        Ok(Self {
            _node: s.node,
            state_name: s.state_name,
            command_name: s.command_name,
            states,
            commands,
            state_service: s.states,
            state_seq: SeqTracker::default(),
            command_seq: SeqTracker::default(),
        })
    }

    /// Subscribers of the robot's states besides this monitor: a controller that has come up
    /// (its subscriber exists once it is ready to read).
    pub fn other_state_readers(&self) -> usize {
        use iceoryx2::service::port_factory::PortFactory as _;
        self.state_service
            .dynamic_config()
            .number_of_subscribers()
            .saturating_sub(1)
    }

    /// Calls `f` for every state received since the last call.
    pub fn drain_states(&mut self, f: impl FnMut(&RobotState)) -> Result<(), TransportError> {
        drain(
            &self.states,
            &self.state_name,
            |s| s.seq,
            &mut self.state_seq,
            f,
        )
    }

    /// Calls `f` for every command received since the last call.
    pub fn drain_commands(&mut self, f: impl FnMut(&JointCommand)) -> Result<(), TransportError> {
        drain(
            &self.commands,
            &self.command_name,
            |c| c.seq,
            &mut self.command_seq,
            f,
        )
    }
}

/// Every sample received since the last call, in order, through `f`.
fn drain<T: std::fmt::Debug + ZeroCopySend + 'static>(
    subscriber: &Subscriber<Ipc, T, ()>,
    service: &str,
    seq_of: impl Fn(&T) -> u64,
    seq: &mut SeqTracker,
    mut f: impl FnMut(&T),
) -> Result<(), TransportError> {
    loop {
        match subscriber.receive() {
            Ok(Some(sample)) => {
                seq.observe(seq_of(&sample));
                f(&sample);
            }
            Ok(None) => return Ok(()),
            Err(e) => {
                return Err(TransportError::Receive {
                    service: service.to_string(),
                    message: format!("{e:?}"),
                });
            }
        }
    }
}

/// Names of the iceoryx2 services of robot `robot_id` that exist on this machine now.
pub fn services_of(robot_id: &str) -> Vec<String> {
    let prefix = format!("tinker/{robot_id}/");
    let mut found = Vec::new();
    let _ = <Ipc as iceoryx2::service::Service>::list(Config::global_config(), |details| {
        let name = details.static_details.name().to_string();
        if name.starts_with(&prefix) {
            found.push(name);
        }
        CallbackProgression::Continue
    });
    found
}

/// How many files iceoryx2 holds on this machine now: shared-memory segments in `/dev/shm`
/// (its file prefix) and entries under its root directory (service and node records). A
/// process that leaks services or nodes makes these grow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IpcFiles {
    pub shm: u64,
    pub root: u64,
}

impl IpcFiles {
    pub fn now() -> Self {
        let global = &Config::global_config().global;
        let prefix = global.prefix.to_string();
        let shm = std::fs::read_dir(SHM_DIR)
            .map(|d| {
                d.flatten()
                    .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
                    .count() as u64
            })
            .unwrap_or(0);
        Self {
            shm,
            root: count_files(std::path::Path::new(&global.root_path().to_string())),
        }
    }
}

fn count_files(dir: &std::path::Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|e| match e.file_type() {
            Ok(t) if t.is_dir() => count_files(&e.path()),
            _ => 1,
        })
        .sum()
}

/// The node name of this process in `role` ("controller", "sim"): named after its pid, so a
/// supervisor can tell its children's nodes from others' ([`is_node_of`]).
pub fn process_node_name(role: &str) -> String {
    format!("tinker-{role}-{}", std::process::id())
}

/// Whether a node named `name` belongs to process `pid` ([`process_node_name`]'s convention).
pub fn is_node_of(name: &str, pid: u32) -> bool {
    name.strip_suffix(&pid.to_string())
        .is_some_and(|rest| rest.ends_with('-'))
}

/// Names of every iceoryx2 node on this machine, alive or dead (a node whose details cannot be
/// read is listed as an empty name).
pub fn node_names() -> Vec<String> {
    list_node_names(false)
}

/// Names of the iceoryx2 nodes on this machine whose process died without cleaning up.
pub fn dead_node_names() -> Vec<String> {
    list_node_names(true)
}

fn list_node_names(dead_only: bool) -> Vec<String> {
    use iceoryx2::node::{NodeState, NodeView};
    let mut names = Vec::new();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        let (dead, details) = match &state {
            NodeState::Alive(view) => (false, view.details().as_ref()),
            NodeState::Dead(view) => (true, view.details().as_ref()),
            _ => (false, None),
        };
        if dead || !dead_only {
            names.push(details.map(|d| d.name().to_string()).unwrap_or_default());
        }
        CallbackProgression::Continue
    });
    names
}

/// Removes resources left by dead nodes (e.g. a SIGKILLed process). Returns how many were cleaned.
pub fn cleanup_dead_nodes(node_name: &str) -> Result<u64, TransportError> {
    let (_node, cleaned) = open_node(node_name)?;
    Ok(cleaned)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_node_belongs_to_the_process_it_is_named_after() {
        let me = std::process::id();
        assert!(is_node_of(&process_node_name("sim"), me));
        assert!(is_node_of("tinker-controller-123", 123));
        assert!(!is_node_of("tinker-controller-1123", 123));
        assert!(!is_node_of("tinker-controller123", 123));
        assert!(!is_node_of("", 123));
    }

    #[test]
    fn a_missing_shared_memory_directory_is_named_with_what_to_do() {
        let problem = shared_memory_problem("/nonexistent/shm", "node n").unwrap();
        assert!(
            problem.contains("there is no /nonexistent/shm"),
            "{problem}"
        );
        assert!(problem.contains("mount"), "{problem}");
        assert!(problem.contains("node n"), "{problem}");
    }

    #[test]
    fn seq_tracker_counts_gaps_and_repeats() {
        let mut t = SeqTracker::default();
        for s in [1, 2, 5, 5, 6] {
            t.observe(s);
        }
        assert_eq!(t.received, 5);
        assert_eq!(t.gaps, 2);
        assert_eq!(t.repeats, 1);
    }
}
