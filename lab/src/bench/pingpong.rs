//! Same-run baselines: a ping-pong between this process and a peer process (`tinker bench peer`)
//! with the message sizes of `RobotState` (ping) and `JointCommand` (pong), over iceoryx2 and
//! over the sockets a user would otherwise pick (UDP, as DDS-style stacks use, and Unix datagram
//! sockets), each busy-polling and blocking.

use std::net::UdpSocket;
use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use hdrhistogram::Histogram;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use tinker_shared::clock::monotonic_ns;
use tinker_shared::{JointCommand, RobotState};

const PING: usize = std::mem::size_of::<RobotState>();
const PONG: usize = std::mem::size_of::<JointCommand>();
/// The seq of the peer's hello.
const HELLO: u64 = u64::MAX;
/// Give up on a silent peer after this long.
const PEER_TIMEOUT: Duration = Duration::from_secs(20);

/// The transports compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transport {
    Iceoryx2Poll,
    Iceoryx2Event,
    UdpPoll,
    UdpBlock,
    UdsPoll,
    UdsBlock,
}

impl Transport {
    pub const ALL: [Transport; 6] = [
        Transport::Iceoryx2Poll,
        Transport::Iceoryx2Event,
        Transport::UdpPoll,
        Transport::UdpBlock,
        Transport::UdsPoll,
        Transport::UdsBlock,
    ];

    /// The key in the report.
    pub fn key(self) -> &'static str {
        match self {
            Transport::Iceoryx2Poll => "iceoryx2_poll",
            Transport::Iceoryx2Event => "iceoryx2_event",
            Transport::UdpPoll => "udp_poll",
            Transport::UdpBlock => "udp_block",
            Transport::UdsPoll => "uds_poll",
            Transport::UdsBlock => "uds_block",
        }
    }

    /// Its name on the peer's command line.
    pub fn arg(self) -> &'static str {
        match self {
            Transport::Iceoryx2Poll => "iceoryx2-poll",
            Transport::Iceoryx2Event => "iceoryx2-event",
            Transport::UdpPoll => "udp-poll",
            Transport::UdpBlock => "udp-block",
            Transport::UdsPoll => "uds-poll",
            Transport::UdsBlock => "uds-block",
        }
    }

    /// The transport of this command-line name.
    pub fn from_arg(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.arg() == name)
    }

    fn blocking(self) -> bool {
        matches!(
            self,
            Transport::Iceoryx2Event | Transport::UdpBlock | Transport::UdsBlock
        )
    }
}

/// One message end: send a buffer with a seq, receive one (poll or block).
trait Wire {
    fn send(&mut self, seq: u64) -> anyhow::Result<()>;
    /// Waits for the next message; returns its seq, or None after `timeout`.
    fn recv(&mut self, timeout: Duration) -> anyhow::Result<Option<u64>>;
}

fn seq_of(buf: &[u8]) -> u64 {
    u64::from_le_bytes(buf[..8].try_into().expect("8 bytes"))
}

// ---- sockets -------------------------------------------------------------------------------

/// The two socket kinds have the same connected-datagram calls.
trait DatagramSocket {
    fn send_bytes(&self, buf: &[u8]) -> std::io::Result<usize>;
    fn recv_bytes(&self, buf: &mut [u8]) -> std::io::Result<usize>;
}

impl DatagramSocket for UdpSocket {
    fn send_bytes(&self, buf: &[u8]) -> std::io::Result<usize> {
        self.send(buf)
    }
    fn recv_bytes(&self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.recv(buf)
    }
}

impl DatagramSocket for UnixDatagram {
    fn send_bytes(&self, buf: &[u8]) -> std::io::Result<usize> {
        self.send(buf)
    }
    fn recv_bytes(&self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.recv(buf)
    }
}

/// A connected datagram socket as a ping-pong end; `poll` = non-blocking reads in a spin.
struct Datagram<S> {
    socket: S,
    out: Vec<u8>,
    inp: Vec<u8>,
    poll: bool,
}

impl<S: DatagramSocket> Wire for Datagram<S> {
    fn send(&mut self, seq: u64) -> anyhow::Result<()> {
        self.out[..8].copy_from_slice(&seq.to_le_bytes());
        self.socket.send_bytes(&self.out)?;
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> anyhow::Result<Option<u64>> {
        let start = Instant::now();
        loop {
            match self.socket.recv_bytes(&mut self.inp) {
                Ok(n) if n >= 8 => return Ok(Some(seq_of(&self.inp))),
                Ok(_) => continue,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    if start.elapsed() > timeout {
                        return Ok(None);
                    }
                    if self.poll {
                        std::hint::spin_loop();
                    }
                }
                Err(e) => return Err(e.into()),
            }
        }
    }
}

// ---- iceoryx2 --------------------------------------------------------------------------------

type Ipc = ipc::Service;

/// The initiator publishes pings (RobotState) and reads pongs (JointCommand); the peer the
/// reverse. Optional event services wake a blocked reader.
enum IoxEnd {
    Initiator {
        publisher: Publisher<Ipc, RobotState, ()>,
        subscriber: Subscriber<Ipc, JointCommand, ()>,
    },
    Peer {
        publisher: Publisher<Ipc, JointCommand, ()>,
        subscriber: Subscriber<Ipc, RobotState, ()>,
    },
}

struct Iox {
    _node: Node<Ipc>,
    end: IoxEnd,
    wake: Option<(Notifier<Ipc>, Listener<Ipc>)>,
}

fn iox_name(tag: &str, what: &str) -> anyhow::Result<ServiceName> {
    format!("tinker-bench/{tag}/{what}")
        .as_str()
        .try_into()
        .map_err(|e| anyhow::anyhow!("service name: {e:?}"))
}

impl Iox {
    fn open(tag: &str, initiator: bool, events: bool) -> anyhow::Result<Self> {
        set_log_level(LogLevel::Error);
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Ipc>()
            .map_err(|e| anyhow::anyhow!("iceoryx2 node: {e:?}"))?;
        let ping = node
            .service_builder(&iox_name(tag, "ping")?)
            .publish_subscribe::<RobotState>()
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| anyhow::anyhow!("ping service: {e:?}"))?;
        let pong = node
            .service_builder(&iox_name(tag, "pong")?)
            .publish_subscribe::<JointCommand>()
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(true)
            .open_or_create()
            .map_err(|e| anyhow::anyhow!("pong service: {e:?}"))?;
        let err = |e: &dyn std::fmt::Debug| anyhow::anyhow!("iceoryx2 port: {e:?}");
        let end = if initiator {
            IoxEnd::Initiator {
                publisher: ping.publisher_builder().create().map_err(|e| err(&e))?,
                subscriber: pong.subscriber_builder().create().map_err(|e| err(&e))?,
            }
        } else {
            IoxEnd::Peer {
                publisher: pong.publisher_builder().create().map_err(|e| err(&e))?,
                subscriber: ping.subscriber_builder().create().map_err(|e| err(&e))?,
            }
        };
        let wake = if events {
            let (out_name, in_name) = if initiator {
                ("ping-ev", "pong-ev")
            } else {
                ("pong-ev", "ping-ev")
            };
            let out = node
                .service_builder(&iox_name(tag, out_name)?)
                .event()
                .open_or_create()
                .map_err(|e| err(&e))?;
            let inp = node
                .service_builder(&iox_name(tag, in_name)?)
                .event()
                .open_or_create()
                .map_err(|e| err(&e))?;
            Some((
                out.notifier_builder().create().map_err(|e| err(&e))?,
                inp.listener_builder().create().map_err(|e| err(&e))?,
            ))
        } else {
            None
        };
        Ok(Self {
            _node: node,
            end,
            wake,
        })
    }

    fn try_recv(&mut self) -> anyhow::Result<Option<u64>> {
        let err = |e: &dyn std::fmt::Debug| anyhow::anyhow!("iceoryx2 receive: {e:?}");
        Ok(match &self.end {
            IoxEnd::Initiator { subscriber, .. } => {
                subscriber.receive().map_err(|e| err(&e))?.map(|s| s.seq)
            }
            IoxEnd::Peer { subscriber, .. } => {
                subscriber.receive().map_err(|e| err(&e))?.map(|s| s.seq)
            }
        })
    }
}

impl Wire for Iox {
    fn send(&mut self, seq: u64) -> anyhow::Result<()> {
        let err = |e: &dyn std::fmt::Debug| anyhow::anyhow!("iceoryx2 send: {e:?}");
        match &self.end {
            IoxEnd::Initiator { publisher, .. } => {
                let mut msg = RobotState::zeroed();
                msg.seq = seq;
                publisher
                    .loan_uninit()
                    .map_err(|e| err(&e))?
                    .write_payload(msg)
                    .send()
                    .map_err(|e| err(&e))?;
            }
            IoxEnd::Peer { publisher, .. } => {
                let mut msg = JointCommand::zeroed();
                msg.seq = seq;
                publisher
                    .loan_uninit()
                    .map_err(|e| err(&e))?
                    .write_payload(msg)
                    .send()
                    .map_err(|e| err(&e))?;
            }
        }
        if let Some((notifier, _)) = &self.wake {
            notifier.notify().map_err(|e| err(&e))?;
        }
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> anyhow::Result<Option<u64>> {
        let start = Instant::now();
        loop {
            if let Some(seq) = self.try_recv()? {
                return Ok(Some(seq));
            }
            if start.elapsed() > timeout {
                return Ok(None);
            }
            match &self.wake {
                Some((_, listener)) => {
                    listener
                        .timed_wait(|_| {}, Duration::from_millis(10))
                        .map_err(|e| anyhow::anyhow!("iceoryx2 wait: {e:?}"))?;
                }
                None => std::hint::spin_loop(),
            }
        }
    }
}

// ---- the two ends ------------------------------------------------------------------------------

fn uds_paths(tag: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir();
    (
        dir.join(format!("tinker-bench-{tag}-a.sock")),
        dir.join(format!("tinker-bench-{tag}-b.sock")),
    )
}

/// The peer: echoes every ping with a pong of the same seq until told to stop (seq 0) or the
/// initiator goes silent. `addr` is the initiator's UDP port (UDP only).
pub fn peer(transport: Transport, tag: &str, addr: Option<u16>) -> anyhow::Result<()> {
    let poll = !transport.blocking();
    let mut wire: Box<dyn Wire> = match transport {
        Transport::Iceoryx2Poll | Transport::Iceoryx2Event => Box::new(Iox::open(
            tag,
            false,
            transport == Transport::Iceoryx2Event,
        )?),
        Transport::UdpPoll | Transport::UdpBlock => {
            let socket = UdpSocket::bind("127.0.0.1:0")?;
            socket.connect((
                "127.0.0.1",
                addr.context("UDP peer needs the initiator's port")?,
            ))?;
            set_mode_udp(&socket, poll)?;
            Box::new(Datagram {
                socket,
                out: vec![0; PONG],
                inp: vec![0; PING + 64],
                poll,
            })
        }
        Transport::UdsPoll | Transport::UdsBlock => {
            let (a, b) = uds_paths(tag);
            let _ = std::fs::remove_file(&b);
            let socket = UnixDatagram::bind(&b)?;
            socket.connect(&a)?;
            set_mode_uds(&socket, poll)?;
            Box::new(Datagram {
                socket,
                out: vec![0; PONG],
                inp: vec![0; PING + 64],
                poll,
            })
        }
    };
    // Say hello until the first ping arrives: the UDP initiator learns our address from it.
    let result = (|| -> anyhow::Result<()> {
        let start = Instant::now();
        let first = loop {
            wire.send(HELLO)?;
            if let Some(seq) = wire.recv(Duration::from_millis(10))? {
                break seq;
            }
            if start.elapsed() > PEER_TIMEOUT {
                bail!("initiator never pinged");
            }
        };
        if first == 0 {
            return Ok(());
        }
        wire.send(first)?;
        loop {
            match wire.recv(PEER_TIMEOUT)? {
                None => bail!("initiator went silent"),
                Some(0) => return Ok(()),
                Some(seq) => wire.send(seq)?,
            }
        }
    })();
    if matches!(transport, Transport::UdsPoll | Transport::UdsBlock) {
        let _ = std::fs::remove_file(uds_paths(tag).1);
    }
    result
}

fn set_mode_udp(s: &UdpSocket, poll: bool) -> std::io::Result<()> {
    if poll {
        s.set_nonblocking(true)
    } else {
        s.set_read_timeout(Some(Duration::from_millis(10)))
    }
}

fn set_mode_uds(s: &UnixDatagram, poll: bool) -> std::io::Result<()> {
    if poll {
        s.set_nonblocking(true)
    } else {
        s.set_read_timeout(Some(Duration::from_millis(10)))
    }
}

fn spawn_peer(transport: Transport, tag: &str, port: Option<u16>) -> anyhow::Result<Child> {
    let exe = std::env::current_exe()?;
    let mut cmd = Command::new(exe);
    cmd.args([
        "bench",
        "peer",
        "--transport",
        transport.arg(),
        "--tag",
        tag,
    ]);
    if let Some(p) = port {
        cmd.args(["--port", &p.to_string()]);
    }
    cmd.stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    Ok(cmd.spawn()?)
}

/// Runs `count` measured round trips (after `warmup`) against a fresh peer process.
pub fn round_trips(
    transport: Transport,
    count: u64,
    warmup: u64,
) -> anyhow::Result<Histogram<u64>> {
    let tag = format!("{}-{}", std::process::id(), transport.key());
    let poll = !transport.blocking();
    let (mut wire, mut child): (Box<dyn Wire>, Child) = match transport {
        Transport::Iceoryx2Poll | Transport::Iceoryx2Event => {
            let wire = Iox::open(&tag, true, transport == Transport::Iceoryx2Event)?;
            (Box::new(wire), spawn_peer(transport, &tag, None)?)
        }
        Transport::UdpPoll | Transport::UdpBlock => {
            let socket = UdpSocket::bind("127.0.0.1:0")?;
            let port = socket.local_addr()?.port();
            let child = spawn_peer(transport, &tag, Some(port))?;
            // The peer says hello first; its address comes with it.
            socket.set_read_timeout(Some(Duration::from_secs(10)))?;
            let mut buf = vec![0u8; PONG + 64];
            let (_, from) = socket
                .recv_from(&mut buf)
                .context("waiting for the UDP peer's hello")?;
            socket.connect(from)?;
            set_mode_udp(&socket, poll)?;
            (
                Box::new(Datagram {
                    socket,
                    out: vec![0; PING],
                    inp: buf,
                    poll,
                }),
                child,
            )
        }
        Transport::UdsPoll | Transport::UdsBlock => {
            let (a, b) = uds_paths(&tag);
            let _ = std::fs::remove_file(&a);
            let socket = UnixDatagram::bind(&a)?;
            let child = spawn_peer(transport, &tag, None)?;
            // Wait for the peer's socket to exist, then connect to it.
            let start = Instant::now();
            while !b.exists() {
                if start.elapsed() > Duration::from_secs(10) {
                    bail!("the UDS peer did not bind {}", b.display());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            socket.connect(&b)?;
            set_mode_uds(&socket, poll)?;
            (
                Box::new(Datagram {
                    socket,
                    out: vec![0; PING],
                    inp: vec![0; PONG + 64],
                    poll,
                }),
                child,
            )
        }
    };
    let result = measure(wire.as_mut(), count, warmup);
    // Tell the peer to stop (seq 0), then reap it.
    let _ = wire.send(0);
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        if child.try_wait()?.is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break;
        }
        let _ = wire.send(0);
        std::thread::sleep(Duration::from_millis(5));
    }
    if matches!(transport, Transport::UdsPoll | Transport::UdsBlock) {
        let _ = std::fs::remove_file(uds_paths(&tag).0);
    }
    result
}

fn measure(wire: &mut dyn Wire, count: u64, warmup: u64) -> anyhow::Result<Histogram<u64>> {
    // Handshake: ping seq 1 until the peer answers.
    let start = Instant::now();
    loop {
        wire.send(1)?;
        if let Some(1) = wire.recv(Duration::from_millis(20))? {
            break;
        }
        if start.elapsed() > Duration::from_secs(10) {
            bail!("the ping-pong peer never answered");
        }
    }
    let mut h = Histogram::<u64>::new_with_bounds(1, 60_000_000_000, 3).expect("valid bounds");
    for i in 0..warmup + count {
        let seq = i + 2;
        let t = monotonic_ns();
        wire.send(seq)?;
        loop {
            match wire.recv(PEER_TIMEOUT)? {
                Some(s) if s == seq => break,
                Some(_) => continue, // a late handshake echo
                None => bail!("the ping-pong peer went silent at round trip {i}"),
            }
        }
        let rtt = monotonic_ns() - t;
        if i >= warmup {
            h.record(rtt.max(1)).expect("within bounds");
        }
    }
    Ok(h)
}
