//! The order thread: takes each period's rudder order from the loop through a
//! lock-free ring and sends it as HTC/ROR sentences, so the loop itself makes no
//! socket call. It looks for orders every [`POLL`]: an order leaves at most that
//! long after the loop has it.

use std::io::Write;
use std::net::{TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use sensor_bridge::order::sentences;
use sensor_bridge::{BridgeConfig, Output};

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
    mut rx: rtrb::Consumer<f64>,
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
                while let Ok(deg) = rx.pop() {
                    match link.send(&sentences(deg, &talker, &which)) {
                        Ok(()) => ok.fetch_add(1, Ordering::Relaxed),
                        Err(e) => {
                            if !warned {
                                eprintln!("plant-proc bridge: cannot send rudder orders: {e}");
                                warned = true;
                            }
                            bad.fetch_add(1, Ordering::Relaxed)
                        }
                    };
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
