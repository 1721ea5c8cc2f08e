//! Round trips between two processes, one harness for every transport: the ping
//! side stamps, sends sequence k, waits for k to come back and records the round
//! trip; the pong side sends back what it receives. Warm-up round trips are not
//! recorded; every other one is, timeouts included (they end the series).

pub mod iox;
pub mod sockets;

use std::time::Duration;

use hdrhistogram::Histogram;

/// The sequence that tells the pong side to stop.
pub const STOP: u64 = u64::MAX;

/// How long the ping side waits for one answer before giving up on the series.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

/// A transport between the two processes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Transport {
    /// iceoryx2 publish/subscribe, the receiver polling without sleeping.
    IoxPoll,
    /// iceoryx2 woken by its event service, waiting on the listener's socket with
    /// `ppoll` (as rt-shell does).
    IoxEvent,
    /// iceoryx2 woken by its event service through a WaitSet.
    IoxWaitset,
    /// Unix domain datagram sockets, blocking receive.
    Uds,
    /// Unix domain datagram sockets, non-blocking receive polled.
    UdsPoll,
    /// UDP on loopback, blocking receive.
    Udp,
    /// UDP on loopback, non-blocking receive polled.
    UdpPoll,
}

impl Transport {
    /// Every transport.
    pub const ALL: [Transport; 7] = [
        Transport::IoxPoll,
        Transport::IoxEvent,
        Transport::IoxWaitset,
        Transport::Uds,
        Transport::UdsPoll,
        Transport::Udp,
        Transport::UdpPoll,
    ];

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Transport::IoxPoll => "iox-poll",
            Transport::IoxEvent => "iox-event",
            Transport::IoxWaitset => "iox-waitset",
            Transport::Uds => "uds",
            Transport::UdsPoll => "uds-poll",
            Transport::Udp => "udp",
            Transport::UdpPoll => "udp-poll",
        }
    }
}

/// What is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Payload {
    /// The loop's ship-state sample.
    State,
    /// 1 KiB.
    #[value(name = "1k")]
    Kib1,
    /// 64 KiB.
    #[value(name = "64k")]
    Kib64,
}

impl Payload {
    /// Every payload.
    pub const ALL: [Payload; 3] = [Payload::State, Payload::Kib1, Payload::Kib64];

    /// The name on the command line and in file names.
    pub fn name(self) -> &'static str {
        match self {
            Payload::State => "state",
            Payload::Kib1 => "1k",
            Payload::Kib64 => "64k",
        }
    }

    /// Its size in bytes.
    pub fn bytes(self) -> usize {
        match self {
            Payload::State => std::mem::size_of::<ipc_types::ShipState>(),
            Payload::Kib1 => 1024,
            Payload::Kib64 => 65536,
        }
    }
}

/// Why a transport cannot carry a payload, if it cannot.
pub fn unsupported(t: Transport, p: Payload) -> Option<&'static str> {
    let udp = matches!(t, Transport::Udp | Transport::UdpPoll);
    (udp && p.bytes() > 65_507).then_some("a UDP datagram carries at most 65,507 bytes")
}

/// The ping side's loop: `warmup` unrecorded round trips, then `samples` recorded.
pub fn ping_loop(
    warmup: u64,
    samples: u64,
    mut send: impl FnMut(u64),
    mut receive: impl FnMut() -> Option<u64>,
) -> Result<Histogram<u64>, String> {
    let mut h = helm_report::hgrm::histogram();
    for k in 0..warmup + samples {
        let t0 = rt_shell::monotonic_ns();
        send(k);
        loop {
            match receive() {
                Some(seq) if seq == k => break,
                Some(_) => continue,
                None => {
                    return Err(format!(
                        "no answer to round trip {k} within {ANSWER_TIMEOUT:?}"
                    ))
                }
            }
        }
        let rtt = rt_shell::monotonic_ns() - t0;
        if k >= warmup {
            h.saturating_record(rtt.max(1));
        }
    }
    send(STOP);
    Ok(h)
}

/// The pong side's loop: send back every sequence until [`STOP`].
pub fn pong_loop(mut send: impl FnMut(u64), mut receive: impl FnMut() -> Option<u64>) {
    loop {
        match receive() {
            Some(STOP) => return,
            Some(seq) => send(seq),
            None => return,
        }
    }
}
