//! The iceoryx2 transports: rt-shell's links (the loop's own), with three ways of
//! waiting for the answer.

use std::fmt::Debug;
use std::time::Duration;

use iceoryx2::prelude::{ipc, CallbackProgression, WaitSetBuilder, ZeroCopySend};
use ipc_types::ShipState;
use rt_shell::ipc::{create_topic, node, IpcNode, Receiver, Sender, TopicLimits, TopicOwner};

use super::{Payload, Transport, ANSWER_TIMEOUT};

/// A sample that carries a sequence number.
pub trait Echo: Debug + ZeroCopySend + Copy + 'static {
    /// A sample carrying `seq`.
    fn with_seq(seq: u64) -> Self;
    /// Its sequence.
    fn seq(&self) -> u64;
}

impl Echo for ShipState {
    fn with_seq(seq: u64) -> Self {
        ShipState {
            sequence: seq,
            ..ShipState::default()
        }
    }
    fn seq(&self) -> u64 {
        self.sequence
    }
}

/// 1 KiB sample.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
pub struct Kib1 {
    seq: u64,
    bytes: [u8; 1016],
}

/// 64 KiB sample.
#[derive(Debug, Clone, Copy, ZeroCopySend)]
#[repr(C)]
pub struct Kib64 {
    seq: u64,
    bytes: [u8; 65528],
}

impl Echo for Kib1 {
    fn with_seq(seq: u64) -> Self {
        Kib1 {
            seq,
            bytes: [0; 1016],
        }
    }
    fn seq(&self) -> u64 {
        self.seq
    }
}

impl Echo for Kib64 {
    fn with_seq(seq: u64) -> Self {
        Kib64 {
            seq,
            bytes: [0; 65528],
        }
    }
    fn seq(&self) -> u64 {
        self.seq
    }
}

const PING: &str = "bench/ping";
const PONG: &str = "bench/pong";

/// The ping side's services (it creates them, so it owns them).
pub struct Services {
    /// The node.
    pub node: IpcNode,
    _owners: Vec<TopicOwner>,
}

/// Creates both services for payload `p` under `prefix`.
pub fn create(prefix: &str, p: Payload) -> Result<Services, String> {
    let node = node(prefix, "ping").map_err(|e| e.to_string())?;
    let limits = TopicLimits {
        max_publishers: 1,
        max_subscribers: 1,
        history: 0,
        subscriber_buffer: rt_shell::ipc::WATCHER_BUFFER,
    };
    let owners = match p {
        Payload::State => pair::<ShipState>(&node, limits),
        Payload::Kib1 => pair::<Kib1>(&node, limits),
        Payload::Kib64 => pair::<Kib64>(&node, limits),
    }
    .map_err(|e| e.to_string())?;
    Ok(Services {
        node,
        _owners: owners,
    })
}

fn pair<T: Echo>(n: &IpcNode, l: TopicLimits) -> Result<Vec<TopicOwner>, rt_shell::IpcError> {
    Ok(vec![
        create_topic::<T>(n, PING, l)?,
        create_topic::<T>(n, PONG, l)?,
    ])
}

/// Runs one side with the payload's type: `ping` true measures, false echoes.
pub fn run_side(
    node: &IpcNode,
    t: Transport,
    p: Payload,
    ping: bool,
    counts: (u64, u64),
) -> Result<Option<hdrhistogram::Histogram<u64>>, String> {
    match p {
        Payload::State => side::<ShipState>(node, t, ping, counts),
        Payload::Kib1 => side::<Kib1>(node, t, ping, counts),
        Payload::Kib64 => side::<Kib64>(node, t, ping, counts),
    }
}

fn side<T: Echo>(
    node: &IpcNode,
    t: Transport,
    ping: bool,
    (warmup, samples): (u64, u64),
) -> Result<Option<hdrhistogram::Histogram<u64>>, String> {
    let (out, inp) = if ping { (PING, PONG) } else { (PONG, PING) };
    let tx = Sender::<T>::open(node, out).map_err(|e| e.to_string())?;
    let rx = Receiver::<T>::open(node, inp).map_err(|e| e.to_string())?;
    let send = |seq: u64| {
        tx.send(T::with_seq(seq));
    };
    let run = |receive: &mut dyn FnMut() -> Option<u64>| {
        if ping {
            super::ping_loop(warmup, samples, send, receive).map(Some)
        } else {
            println!("ready");
            super::pong_loop(send, receive);
            Ok(None)
        }
    };
    match t {
        Transport::IoxPoll => run(&mut || poll(&rx)),
        Transport::IoxEvent => run(&mut || event(&rx)),
        Transport::IoxWaitset => {
            let ws = WaitSetBuilder::new()
                .create::<ipc::Service>()
                .map_err(|e| format!("creating a WaitSet: {e:?}"))?;
            let _guard = rx.attach_to(&ws).map_err(|e| e.to_string())?;
            run(&mut || waitset(&rx, &ws))
        }
        other => Err(format!("{} is not an iceoryx2 transport", other.name())),
    }
}

fn take<T: Echo>(rx: &Receiver<T>) -> Option<u64> {
    let mut got = None;
    rx.drain(|s| got = Some(s.seq()));
    got
}

fn poll<T: Echo>(rx: &Receiver<T>) -> Option<u64> {
    let until = rt_shell::monotonic_ns() + ANSWER_TIMEOUT.as_nanos() as u64;
    loop {
        if let Some(s) = take(rx) {
            return Some(s);
        }
        if rt_shell::monotonic_ns() > until {
            return None;
        }
        std::hint::spin_loop();
    }
}

fn event<T: Echo>(rx: &Receiver<T>) -> Option<u64> {
    let until = rt_shell::monotonic_ns() + ANSWER_TIMEOUT.as_nanos() as u64;
    loop {
        if let Some(s) = take(rx) {
            return Some(s);
        }
        let now = rt_shell::monotonic_ns();
        if now > until {
            return None;
        }
        rx.wait(Duration::from_nanos(until - now));
    }
}

fn waitset<T: Echo>(
    rx: &Receiver<T>,
    ws: &iceoryx2::waitset::WaitSet<ipc::Service>,
) -> Option<u64> {
    let until = rt_shell::monotonic_ns() + ANSWER_TIMEOUT.as_nanos() as u64;
    loop {
        if let Some(s) = take(rx) {
            return Some(s);
        }
        let now = rt_shell::monotonic_ns();
        if now > until {
            return None;
        }
        let _ = ws.wait_and_process_once_with_timeout(
            |_| CallbackProgression::Stop,
            Duration::from_nanos(until - now),
        );
        rx.clear_notifications();
    }
}
