//! The zenoh side of the telemetry: a session set up from endpoints, and the
//! ship's outbox, a bounded queue in front of it so that a network that is gone
//! or slow costs dropped messages (counted), never a stalled tap.

use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context;
use zenoh::config::EndPoint;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// How a session meets the network.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LinkArgs {
    /// An endpoint to listen on, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long = "listen", value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// An endpoint to connect to: the other side, or a zenoh router
    /// (repeatable); retried until it answers, and again after a loss.
    #[arg(long = "connect", value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Find peers by UDP multicast too (off: only the endpoints given).
    #[arg(long)]
    pub multicast_scouting: bool,
    /// Milliseconds without a word from the other side before its link is
    /// counted lost (zenoh's lease; 4 keep-alives are sent in each).
    #[arg(long, default_value_t = LEASE_MS)]
    pub lease_ms: u64,
    /// Longest wait between two attempts to connect again (ms).
    #[arg(long, default_value_t = RETRY_MAX_MS)]
    pub retry_max_ms: u64,
}

/// The lease when none is given (ms): long enough for a loaded link, short
/// enough for a shore view to call a cut cable within seconds.
const LEASE_MS: u64 = 3000;
/// The longest wait between two attempts to connect when none is given (ms).
const RETRY_MAX_MS: u64 = 500;

impl LinkArgs {
    /// A session on these endpoints with the defaults of the command line.
    pub fn on(listen: Vec<String>, connect: Vec<String>) -> LinkArgs {
        LinkArgs {
            listen,
            connect,
            multicast_scouting: false,
            lease_ms: LEASE_MS,
            retry_max_ms: RETRY_MAX_MS,
        }
    }

    /// Whether any endpoint was given (the network is asked for).
    pub fn given(&self) -> bool {
        !self.listen.is_empty() || !self.connect.is_empty()
    }

    /// The endpoints as a reader is told them: "listening on A, connecting to B".
    pub fn describe(&self) -> String {
        let listen = self.listen.iter().map(|e| format!("listening on {e}"));
        let connect = self.connect.iter().map(|e| format!("connecting to {e}"));
        listen.chain(connect).collect::<Vec<_>>().join(", ")
    }

    /// Checks the endpoints and numbers, naming the option at fault.
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.given(),
            "give at least one --listen or --connect endpoint (e.g. tcp/127.0.0.1:7447)"
        );
        for (opt, list) in [("--listen", &self.listen), ("--connect", &self.connect)] {
            for e in list {
                EndPoint::from_str(e).map_err(|err| {
                    anyhow::anyhow!(
                        "{opt} {e:?} is not a zenoh endpoint (e.g. tcp/127.0.0.1:7447): {err}"
                    )
                })?;
            }
        }
        anyhow::ensure!(
            (500..=60_000).contains(&self.lease_ms),
            "--lease-ms must be within 500-60,000"
        );
        anyhow::ensure!(
            (50..=60_000).contains(&self.retry_max_ms),
            "--retry-max-ms must be within 50-60,000"
        );
        Ok(())
    }

    /// The zenoh configuration: a peer on exactly these endpoints.
    pub fn config(&self) -> anyhow::Result<zenoh::Config> {
        let mut c = zenoh::Config::default();
        let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
        let set = |c: &mut zenoh::Config, key: &str, value: String| {
            c.insert_json5(key, &value)
                .map_err(|e| anyhow::anyhow!("zenoh configuration {key} = {value}: {e}"))
        };
        set(&mut c, "mode", "\"peer\"".into())?;
        set(&mut c, "listen/endpoints", json(&self.listen))?;
        set(&mut c, "connect/endpoints", json(&self.connect))?;
        set(
            &mut c,
            "scouting/multicast/enabled",
            self.multicast_scouting.to_string(),
        )?;
        set(&mut c, "transport/link/tx/lease", self.lease_ms.to_string())?;
        // Connect in the background for as long as it takes, and again soon
        // after a loss: a shore view must come back by itself.
        set(&mut c, "connect/timeout_ms", "-1".into())?;
        set(&mut c, "connect/exit_on_failure", "false".into())?;
        set(
            &mut c,
            "connect/retry",
            format!(
                "{{ period_init_ms: 100, period_max_ms: {}, period_increase_factor: 2 }}",
                self.retry_max_ms
            ),
        )?;
        Ok(c)
    }

    /// Opens a session (no network traffic needed for it to open).
    pub fn open(&self) -> anyhow::Result<zenoh::Session> {
        zenoh::open(self.config()?)
            .wait()
            .map_err(|e| anyhow::anyhow!("opening the zenoh session: {e}"))
    }
}

/// One message for the network.
#[derive(Debug)]
pub struct Message {
    /// Its full key.
    pub key: String,
    /// Its payload.
    pub payload: Vec<u8>,
    /// Its attachment, if any.
    pub attachment: Option<Vec<u8>>,
    /// Dropped rather than queued behind others when the network is slow
    /// (states); the others (events, alarms, the summary) are sent blocking
    /// in the outbox's thread, never in the tap's.
    pub droppable: bool,
}

/// What the outbox has done, shared with the thread that sends.
#[derive(Debug, Default)]
pub struct Counts {
    /// Messages handed to zenoh.
    pub sent: AtomicU64,
    /// Messages dropped at a full queue.
    pub dropped: AtomicU64,
    /// Messages zenoh refused.
    pub errors: AtomicU64,
}

/// The bounded queue to the network and the thread that empties it.
pub struct Outbox {
    tx: Option<SyncSender<Message>>,
    thread: Option<JoinHandle<()>>,
    /// The counts, read for the health message.
    pub counts: Arc<Counts>,
}

impl Outbox {
    /// Starts the sending thread on `session`, `capacity` messages deep.
    pub fn start(session: zenoh::Session, capacity: usize) -> anyhow::Result<Outbox> {
        let (tx, rx) = sync_channel(capacity);
        let counts = Arc::new(Counts::default());
        let c = Arc::clone(&counts);
        let thread = std::thread::Builder::new()
            .name("telemetry-send".into())
            .spawn(move || send_all(&session, &rx, &c))
            .context("starting the telemetry's sending thread")?;
        Ok(Outbox {
            tx: Some(tx),
            thread: Some(thread),
            counts,
        })
    }

    /// Queues `m`; a full queue drops it and counts it.
    pub fn post(&self, m: Message) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(m) {
            Ok(()) => {}
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.counts.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Sends what is queued, waiting at most `within` for it.
    pub fn finish(mut self, within: Duration) {
        drop(self.tx.take());
        if let Some(t) = self.thread.take() {
            let until = std::time::Instant::now() + within;
            while !t.is_finished() && std::time::Instant::now() < until {
                std::thread::sleep(Duration::from_millis(10));
            }
            if t.is_finished() {
                let _ = t.join();
            }
        }
    }
}

fn send_all(session: &zenoh::Session, rx: &Receiver<Message>, counts: &Counts) {
    while let Ok(m) = rx.recv() {
        let congestion = if m.droppable {
            CongestionControl::Drop
        } else {
            CongestionControl::Block
        };
        let mut put = session
            .put(m.key.as_str(), m.payload)
            .congestion_control(congestion);
        if let Some(a) = m.attachment {
            put = put.attachment(a);
        }
        match put.wait() {
            Ok(()) => counts.sent.fetch_add(1, Ordering::Relaxed),
            Err(_) => counts.errors.fetch_add(1, Ordering::Relaxed),
        };
    }
    let _ = session.close().wait();
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn bad_endpoints_and_numbers_are_named() {
        let mut a = LinkArgs {
            lease_ms: 3000,
            retry_max_ms: 500,
            ..Default::default()
        };
        assert!(a
            .check()
            .unwrap_err()
            .to_string()
            .contains("--listen or --connect"));
        a.connect = vec!["nonsense".into()];
        let e = a.check().unwrap_err().to_string();
        assert!(e.contains("--connect \"nonsense\""), "{e}");
        a.connect = vec!["tcp/127.0.0.1:7447".into()];
        a.check().unwrap();
        a.lease_ms = 10;
        assert!(a.check().unwrap_err().to_string().contains("--lease-ms"));
        a.lease_ms = 3000;
        a.config().unwrap();
    }
}
