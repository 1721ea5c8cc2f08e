//! `supervisor pilot --connect`: a command sent from shore to a ship's
//! telemetry, signed with the access key ([`super::command`]), and the two
//! answers waited for: the telemetry's (passed to the pilot, or refused and
//! why) and then the pilot's own (accepted, or refused with its reason).

use std::path::Path;
use std::sync::mpsc::{sync_channel, Receiver};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context};
use ipc_types::{pilot_event, PilotEvent, RudderCommand};
use zenoh::pubsub::Subscriber;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

use super::command::{Envelope, Key, Reply};
use super::link::LinkArgs;
use super::wire::{self, Kind};

/// A shore client of one ship.
pub struct Shore {
    session: zenoh::Session,
    _sub: Subscriber<()>,
    rx: Receiver<(Kind, Vec<u8>)>,
    ship: String,
    until: Instant,
}

impl Shore {
    /// Joins the network on `link` and listens to `ship`, for at most `wait_s`.
    pub fn open(link: &LinkArgs, ship: &str, wait_s: f64) -> anyhow::Result<Shore> {
        link.check()?;
        wire::check_ship(ship).map_err(|e| anyhow::anyhow!("--ship: {e}"))?;
        let session = link.open()?;
        let (tx, rx) = sync_channel(1024);
        let key = format!("{}/{ship}/**", wire::ROOT);
        let sub = session
            .declare_subscriber(key.as_str())
            .callback(move |s| {
                if let Some((_, kind)) = Kind::of_key(s.key_expr().as_str()) {
                    let _ = tx.try_send((kind, s.payload().to_bytes().into_owned()));
                }
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        Ok(Shore {
            session,
            _sub: sub,
            rx,
            ship: ship.to_string(),
            until: Instant::now() + Duration::from_secs_f64(wait_s.max(0.0)),
        })
    }

    /// The next message of `kind` that `pick` takes, before the deadline.
    fn next<T>(&self, kind: Kind, mut pick: impl FnMut(&[u8]) -> Option<T>) -> Option<T> {
        loop {
            let left = self.until.saturating_duration_since(Instant::now());
            let (k, payload) = self.rx.recv_timeout(left).ok()?;
            if k == kind {
                if let Some(t) = pick(&payload) {
                    return Some(t);
                }
            }
        }
    }

    /// The ship's newest rudder command: proof that it is heard, and what the
    /// pilot shows.
    pub fn heard(&self) -> anyhow::Result<RudderCommand> {
        self.next(Kind::Command, |p| wire::sample_of::<RudderCommand>(p).ok())
            .with_context(|| {
                format!(
                    "no word from the ship {} (is its telemetry running, and the endpoint right?)",
                    self.ship
                )
            })
    }

    /// Sends `command` as `from` under `key`; the pilot's answer in words.
    pub fn command(
        &self,
        command: pilot::Command,
        key_file: &Path,
        from: &str,
    ) -> anyhow::Result<String> {
        let key = Key::read(key_file).map_err(anyhow::Error::msg)?;
        self.heard()?;
        let stamp_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let mut sample = control_proc::pilot_wire::command_sample(command, 0, 0);
        sample.stamp_ns = stamp_ns;
        let payload = wire::bytes_of(&sample);
        let envelope = Envelope {
            from: from.to_string(),
            mac: key.tag(&self.ship, from, &payload),
        };
        self.session
            .put(Kind::PilotCommand.key(&self.ship), payload)
            .attachment(serde_json::to_vec(&envelope)?)
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow::anyhow!("sending the command: {e}"))?;
        let reply = self
            .next(Kind::Reply, |p| {
                serde_json::from_slice::<Reply>(p)
                    .ok()
                    .filter(|r| r.from == from && r.stamp_ns == stamp_ns)
            })
            .context("no reply from the ship's telemetry in time")?;
        let Some(id) = reply.id.filter(|_| reply.passed) else {
            bail!(
                "refused by the ship: {}",
                reply.refusal.unwrap_or_else(|| "no reason given".into())
            );
        };
        let event = self
            .next(Kind::PilotEvent, |p| {
                wire::sample_of::<PilotEvent>(p).ok().filter(|e| {
                    e.command_id == id
                        && matches!(e.kind, pilot_event::ACCEPTED | pilot_event::REFUSED)
                })
            })
            .context("the ship passed the command on, but no answer from its pilot came in time")?;
        let words = crate::watch::pilot::answer_words(&event);
        if event.kind == pilot_event::ACCEPTED {
            Ok(words)
        } else {
            bail!("{words}")
        }
    }

    /// Leaves the network.
    pub fn close(self) {
        let _ = self.session.close().wait();
    }
}
