//! The order thread: takes each period's rudder order from the loop through a
//! lock-free ring and sends it as HTC/ROR sentences, and each change of a
//! pilot's alarm as an ALR sentence, so the loop itself makes no socket call.
//! It looks for orders every [`POLL`]: an order leaves at most that long after
//! the loop has it.

use std::io::Write;
use std::net::{TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use sensor_bridge::alert::alr;
use sensor_bridge::order::sentences;
use sensor_bridge::{BridgeConfig, Output};

/// What the loop hands the order thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Outgoing {
    /// A rudder order (deg, starboard positive).
    Order(f64),
    /// An alarm's new state: its `ALR` number, active, acknowledged.
    Alert(u16, bool, bool),
}

/// UTC time of day now (s), for an ALR's time of the change.
fn utc_time_of_day_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() % 86_400.0)
}

fn alert_sentence(talker: &str, number: u16, active: bool, acknowledged: bool) -> String {
    let text = pilot::alarm::AlarmId::from_alr(number).map_or("ALARM", |a| a.alr().1);
    alr(
        talker,
        utc_time_of_day_s(),
        number,
        active,
        acknowledged,
        text,
    )
}

/// How often the thread looks for a new order.
pub(super) const POLL: Duration = Duration::from_micros(500);

/// The running order output.
pub(super) struct OutputThread {
    /// Set to stop the thread (after it has sent what is queued).
    pub stop: Arc<AtomicBool>,
    /// Orders sent.
    pub sent: Arc<AtomicU64>,
    /// Orders that could not be sent.
    pub failed: Arc<AtomicU64>,
    /// The thread.
    pub handle: JoinHandle<()>,
}

enum Link {
    Udp(UdpSocket, String),
    Tcp(Option<TcpStream>, String),
}

impl Link {
    fn send(&mut self, text: &str) -> std::io::Result<()> {
        match self {
            Link::Udp(s, to) => s.send_to(text.as_bytes(), to.as_str()).map(|_| ()),
            Link::Tcp(stream, to) => {
                if stream.is_none() {
                    *stream = Some(TcpStream::connect(to.as_str())?);
                }
                let r = stream
                    .as_mut()
                    .map_or(Ok(()), |s| s.write_all(text.as_bytes()));
                if r.is_err() {
                    // Reconnect on the next order.
                    *stream = None;
                }
                r
            }
        }
    }
}

/// Starts the output, or `None` when orders go nowhere.
pub(super) fn start(
    cfg: &BridgeConfig,
    mut rx: rtrb::Consumer<Outgoing>,
) -> std::io::Result<Option<OutputThread>> {
    let mut link = match &cfg.output {
        Output::None => return Ok(None),
        Output::Udp(to) => Link::Udp(UdpSocket::bind("0.0.0.0:0")?, to.clone()),
        Output::Tcp(to) => Link::Tcp(None, to.clone()),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let (sent, failed) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let (talker, which) = (cfg.talker.clone(), cfg.order_sentences.clone());
    let (s, ok, bad) = (stop.clone(), sent.clone(), failed.clone());
    let handle = std::thread::Builder::new()
        .name("bridge-orders".into())
        .spawn(move || {
            let mut warned = false;
            loop {
                let done = s.load(Ordering::Relaxed);
                while let Ok(out) = rx.pop() {
                    let (text, order) = match out {
                        Outgoing::Order(deg) => (sentences(deg, &talker, &which), true),
                        Outgoing::Alert(n, active, ack) => {
                            (alert_sentence(&talker, n, active, ack), false)
                        }
                    };
                    // Only orders are counted: the supervisor judges by them
                    // whether the steering system is reached.
                    match (link.send(&text), order) {
                        (Ok(()), true) => {
                            ok.fetch_add(1, Ordering::Relaxed);
                        }
                        (Err(e), _) => {
                            if !warned {
                                let what = if order { "rudder orders" } else { "alarms" };
                                eprintln!("plant-proc bridge: cannot send {what}: {e}");
                                warned = true;
                            }
                            if order {
                                bad.fetch_add(1, Ordering::Relaxed);
                            }
                        }
                        (Ok(()), false) => {}
                    }
                }
                if done {
                    return;
                }
                std::thread::sleep(POLL);
            }
        })?;
    Ok(Some(OutputThread {
        stop,
        sent,
        failed,
        handle,
    }))
}
