//! The ship's end of commands from shore: each one received is checked by the
//! [`Gate`], answered on `pilot/reply`, written to the run's
//! `remote-commands.jsonl` with its sender and verdict, and only when it passed
//! put on the loop's pilot command topic as a command of origin `REMOTE`.

use std::io::Write;
use std::sync::mpsc::{sync_channel, Receiver};
use std::time::{SystemTime, UNIX_EPOCH};

use ipc_types::{pilot_event, service, PilotCommand};
use rt_shell::ipc::{IpcNode, Sender};
use serde::Serialize;
use zenoh::pubsub::Subscriber;
use zenoh::Wait;

use super::command::{Envelope, Gate, Reply};
use super::link::{Message, Outbox};
use super::wire::Kind;

/// Commands that may wait between two rounds of the telemetry; beyond, a
/// flood is dropped (and counted) before any key is checked.
const WAITING: usize = 64;

/// One line of `remote-commands.jsonl`.
#[derive(Serialize)]
struct Record<'a> {
    unix_s: f64,
    from: &'a str,
    command: u32,
    passed: bool,
    refusal: Option<&'a str>,
    id: Option<u64>,
}

/// Received, not yet checked: payload, envelope (if readable).
type Received = (Vec<u8>, Option<Envelope>);

/// Commands from shore for one ship.
pub struct Inbox {
    _sub: Subscriber<()>,
    rx: Receiver<Received>,
    gate: Gate,
    to_pilot: Option<Sender<PilotCommand>>,
    log: Option<std::fs::File>,
    ship: String,
    passed: u64,
    /// Commands refused, by the gate or for want of a pilot.
    pub refused: u64,
}

impl Inbox {
    /// Listens for `ship`'s commands on `session`; passes them through `gate`
    /// to the run on `n`; records them in `log`.
    pub fn open(
        session: &zenoh::Session,
        ship: &str,
        gate: Gate,
        n: &IpcNode,
        log: Option<&std::path::Path>,
    ) -> anyhow::Result<Inbox> {
        let (tx, rx) = sync_channel::<Received>(WAITING);
        let key = Kind::PilotCommand.key(ship);
        let sub = session
            .declare_subscriber(key.as_str())
            .callback(move |s| {
                let envelope = s
                    .attachment()
                    .and_then(|a| serde_json::from_slice(&a.to_bytes()).ok());
                let _ = tx.try_send((s.payload().to_bytes().into_owned(), envelope));
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        let log = match log {
            Some(p) => Some(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(p)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
            ),
            None => None,
        };
        Ok(Inbox {
            _sub: sub,
            rx,
            gate,
            to_pilot: Sender::open(n, service::PILOT_COMMAND).ok(),
            log,
            ship: ship.to_string(),
            passed: 0,
            refused: 0,
        })
    }

    /// Checks and passes on what came; answers each on `outbox`.
    pub fn take(&mut self, outbox: &Outbox) {
        while let Ok((payload, envelope)) = self.rx.try_recv() {
            let now = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64);
            let from = envelope
                .as_ref()
                .map_or("", |e| e.from.as_str())
                .to_string();
            let verdict = self
                .gate
                .check(&payload, envelope.as_ref(), now)
                .and_then(|c| self.pass(c).map(|id| (c, id)));
            // Which command a refusal answers, where its sample can be read.
            let (stamp_ns, command) = super::wire::sample_of::<PilotCommand>(&payload)
                .map_or((0, 0), |c| (c.stamp_ns, c.command));
            let reply = Reply {
                from: from.clone(),
                stamp_ns,
                passed: verdict.is_ok(),
                refusal: verdict.as_ref().err().cloned(),
                id: verdict.as_ref().ok().map(|v| v.1),
            };
            if verdict.is_err() {
                self.refused += 1;
            }
            self.record(&reply, command, now);
            outbox.post(Message {
                key: Kind::Reply.key(&self.ship),
                payload: serde_json::to_vec(&reply).unwrap_or_default(),
                attachment: None,
                droppable: false,
            });
        }
    }

    /// Puts a checked command on the loop's topic; its number there.
    fn pass(&mut self, mut c: PilotCommand) -> Result<u64, String> {
        let tx = self
            .to_pilot
            .as_ref()
            .ok_or("this run has no pilot command topic")?;
        self.passed += 1;
        // Numbers no local client uses: theirs are a process id above 32 bits.
        c.id = 1 << 63 | self.passed;
        c.origin = pilot_event::origin::REMOTE;
        c.stamp_ns = rt_shell::monotonic_ns();
        if tx.send(c) {
            Ok(c.id)
        } else {
            Err("the loop's pilot command topic took nothing (is the loop running?)".into())
        }
    }

    fn record(&mut self, r: &Reply, command: u32, now_ns: u64) {
        let Some(f) = self.log.as_mut() else { return };
        let line = Record {
            unix_s: now_ns as f64 / 1e9,
            from: &r.from,
            command,
            passed: r.passed,
            refusal: r.refusal.as_deref(),
            id: r.id,
        };
        if let Ok(text) = serde_json::to_string(&line) {
            let _ = writeln!(f, "{text}");
        }
    }
}
