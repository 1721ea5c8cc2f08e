//! `supervisor telemetry`: the running loop told to the shore over zenoh. It
//! taps the loop's topics as `supervisor watch` does (one more subscriber
//! without a listener: the loop neither waits for it nor wakes it), runs at
//! idle priority, and hands what it publishes to a bounded queue in front of
//! the network ([`link::Outbox`]), so a network that is gone costs counted
//! drops, never a stalled tap. Keys and payloads: [`wire`];
//! `docs/design/telemetry.md`. `supervisor run --telemetry ENDPOINT` starts it
//! with the loop; `supervisor watch --connect ENDPOINT` is the shore's view.

pub mod command;
pub mod inbox;
pub mod link;
pub mod shore;
pub mod wire;

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Context;
use ipc_types::{service, state_flags, PilotEvent, RudderCommand, ShipState};
use rt_shell::ipc::{termination_requested, Tap};

use link::{LinkArgs, Message, Outbox};
use wire::{Health, Kind};

/// `supervisor telemetry` options.
#[derive(clap::Args, Debug, Clone)]
pub struct TelemetryArgs {
    /// The run's iceoryx2 prefix (default: the one live run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// The ship's name in every key, `helmsman/<ship>/...` (default: the
    /// run's scenario file name).
    #[arg(long)]
    pub ship: Option<String>,
    /// States sent a second (0.1-100); every event and alarm is sent as it
    /// happens, whatever the rate.
    #[arg(long, default_value_t = 10.0)]
    pub rate_hz: f64,
    /// Messages that may wait for the network (16-65,536); beyond, states
    /// are dropped and counted.
    #[arg(long, default_value_t = 1024)]
    pub queue: usize,
    /// The run's summary, published when the telemetry is told to end.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// Seconds to wait for a run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// Take commands from shore signed with the key in this file (only its
    /// owner may read it); without, every command from shore is refused.
    #[arg(long, value_name = "FILE")]
    pub command_key: Option<PathBuf>,
    /// Seconds a command's own stamp (the sender's clock) may be from this
    /// machine's before it counts as a replay (1-600).
    #[arg(long, default_value_t = 30.0)]
    pub command_max_age_s: f64,
    /// Every command from shore, its sender and verdict, one JSON line each.
    #[arg(long, value_name = "FILE")]
    pub command_log: Option<PathBuf>,
    /// The supervisor's pid, when it starts the telemetry itself.
    #[arg(long, hide = true)]
    pub supervisor_pid: Option<i32>,
    /// The network.
    #[command(flatten)]
    pub link: LinkArgs,
}

impl TelemetryArgs {
    fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            (0.1..=100.0).contains(&self.rate_hz),
            "telemetry: --rate-hz must be within 0.1-100"
        );
        anyhow::ensure!(
            (16..=65_536).contains(&self.queue),
            "telemetry: --queue must be within 16-65,536"
        );
        anyhow::ensure!(
            (1.0..=600.0).contains(&self.command_max_age_s),
            "telemetry: --command-max-age-s must be within 1-600"
        );
        if let Some(s) = &self.ship {
            wire::check_ship(s).map_err(|e| anyhow::anyhow!("telemetry: --ship: {e}"))?;
        }
        self.link.check().context("telemetry")
    }
}

/// Publishes until the run ends or the telemetry is told to stop.
pub fn serve(a: &TelemetryArgs) -> anyhow::Result<()> {
    a.check()?;
    let (prefix, pid) =
        crate::watch::companion_of("telemetry", a.supervisor_pid, a.prefix.as_deref(), a.wait_s)?;
    let ship = match &a.ship {
        Some(s) => s.clone(),
        None => pid
            .and_then(crate::watch::run_line)
            .and_then(|(_, o)| {
                o.scenario
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
            })
            .map_or_else(|| "ship".into(), |s| wire::ship_name_from(&s)),
    };
    let key = match &a.command_key {
        Some(f) => Some(command::Key::read(f).map_err(|e| anyhow::anyhow!("telemetry: {e}"))?),
        None => None,
    };
    let takes_commands = key.is_some();
    let session = a.link.open().context("telemetry")?;
    let outbox = Outbox::start(session.clone(), a.queue)?;
    let (n, states, commands) = crate::watch::attach(&prefix, pid, a.wait_s, "telemetry")?;
    let gate = command::Gate::new(&ship, key, a.command_max_age_s);
    let mut inbox = inbox::Inbox::open(&session, &ship, gate, &n, a.command_log.as_deref())?;
    let events = Tap::<PilotEvent>::open_shallow(&n, service::PILOT_EVENT).ok();
    eprintln!(
        "telemetry: the run under prefix {prefix} as helmsman/{ship}/ on {}; commands from shore: {}",
        a.link.describe(),
        if takes_commands { "taken when signed with the access key" } else { "refused" }
    );
    let facts = pid.and_then(crate::watch::run_facts).unwrap_or_default();
    let facts = serde_json::to_vec(&facts).unwrap_or_default();
    let mut t = Telemetry::new(&ship, &outbox);
    let mut healths = 0u64;
    let mut end = crate::watch::End::new(pid);
    let period = Duration::from_secs_f64(1.0 / a.rate_hz);
    let mut next = Instant::now();
    let mut next_health = Instant::now();
    while !end.over(t.health.states_taken) && !termination_requested(&n) {
        t.take(&states, &commands, events.as_ref());
        inbox.take(&outbox);
        let now = Instant::now();
        // Once a state is due, the next new one goes out as it comes (polled
        // each millisecond: the loop does not wake its taps), so its age on
        // the shore is the network's, not the rate's.
        let due = now >= next;
        if due && t.send_state() {
            // Held off the CPU, it skips the states it missed, never sends a burst.
            next = (next + period).max(now);
        }
        if now >= next_health {
            next_health = now + Duration::from_secs(1);
            t.send_health();
            if healths.is_multiple_of(5) {
                t.post(Kind::Facts, facts.clone(), None);
            }
            healths += 1;
        }
        let wake = if due {
            now + Duration::from_millis(1)
        } else {
            next.min(next_health).min(now + Duration::from_millis(20))
        };
        std::thread::sleep(wake.saturating_duration_since(Instant::now()));
    }
    t.take(&states, &commands, events.as_ref());
    let _ = t.send_state();
    t.send_health();
    if let Some(file) = &a.summary {
        t.send_summary(file);
    }
    let h = t.health.clone();
    drop(t);
    drop(inbox);
    outbox.finish(Duration::from_secs(2));
    eprintln!(
        "telemetry: ended: {} states taken, {} messages sent, {} dropped at the queue",
        h.states_taken, h.sent, h.dropped
    );
    drop((states, commands, events));
    drop(n);
    crate::watch::clean_up_after(&prefix, pid);
    Ok(())
}

/// What the telemetry holds between two sends.
struct Telemetry<'a> {
    ship: String,
    outbox: &'a Outbox,
    state: Option<ShipState>,
    command: Option<RudderCommand>,
    taken_at: Option<Instant>,
    masks: Option<(u32, u32)>,
    states_sent: u64,
    last_sent_sequence: Option<u64>,
    /// The command answering the state sent last has gone out too.
    answer_sent: bool,
    health: Health,
}

impl<'a> Telemetry<'a> {
    fn new(ship: &str, outbox: &'a Outbox) -> Self {
        Telemetry {
            ship: ship.to_string(),
            outbox,
            state: None,
            command: None,
            taken_at: None,
            masks: None,
            states_sent: 0,
            last_sent_sequence: None,
            answer_sent: true,
            health: Health::default(),
        }
    }

    fn post(&self, kind: Kind, payload: Vec<u8>, attachment: Option<Vec<u8>>) {
        self.outbox.post(Message {
            key: kind.key(&self.ship),
            payload,
            attachment,
            droppable: kind == Kind::State || kind == Kind::Command,
        });
    }

    /// Takes what the loop published since the last call; events and alarm
    /// changes go out at once.
    fn take(
        &mut self,
        states: &Tap<ShipState>,
        commands: &Tap<RudderCommand>,
        events: Option<&Tap<PilotEvent>>,
    ) {
        let mut newest = self.state;
        let (mut taken, mut missed) = (0, 0);
        states.drain(|s| {
            if let Some(last) = newest {
                missed += s.sequence.saturating_sub(last.sequence + 1);
            }
            taken += 1;
            newest = Some(s);
        });
        if taken > 0 {
            self.state = newest;
            self.taken_at = Some(Instant::now());
            self.health.states_taken += taken;
            self.health.states_missed_by_tap += missed;
        }
        let mut changes = Vec::new();
        let mut masks = self.masks;
        commands.drain(|c| {
            let m = (c.alarms_active, c.alarms_unacknowledged);
            if masks != Some(m) {
                masks = Some(m);
                changes.push(c);
            }
            self.command = Some(c);
        });
        self.masks = masks;
        self.send_answer();
        for c in changes {
            let t_s = self.state.map_or(0.0, |s| s.t_s);
            let json = serde_json::to_vec(&wire::alarms_of(&c, t_s)).unwrap_or_default();
            self.post(Kind::Alarms, json, None);
        }
        if let Some(e) = events {
            let mut got = Vec::new();
            e.drain(|ev| got.push(ev));
            for ev in got {
                self.post(Kind::PilotEvent, wire::bytes_of(&ev), None);
            }
        }
    }

    /// The newest state and the command answering it, if not sent already;
    /// whether one was sent.
    fn send_state(&mut self) -> bool {
        let Some(s) = self.state else { return false };
        if self.last_sent_sequence == Some(s.sequence) {
            return false;
        }
        self.last_sent_sequence = Some(s.sequence);
        self.states_sent += 1;
        let count = wire::count_bytes(self.states_sent).to_vec();
        self.post(Kind::State, wire::bytes_of(&s), Some(count));
        self.answer_sent = false;
        self.send_answer();
        true
    }

    /// The command answering the state sent last, once it has come: the view
    /// gives each state the errors of its own answer.
    fn send_answer(&mut self) {
        let answers = |c: &RudderCommand| Some(c.state_sequence) == self.last_sent_sequence;
        if let Some(c) = self.command.filter(|c| !self.answer_sent && answers(c)) {
            self.answer_sent = true;
            self.post(Kind::Command, wire::bytes_of(&c), None);
        }
    }

    fn send_health(&mut self) {
        let h = &mut self.health;
        if let Some(s) = self.state {
            h.t_s = s.t_s;
            h.state_sequence = s.sequence;
            h.deadline_misses = s.deadline_misses;
            h.refused_commands = s.refused_commands;
            h.safe_state = s.flags & state_flags::SAFE_STATE != 0;
            h.from_sensors = s.flags & state_flags::FROM_SENSORS != 0;
        }
        h.state_age_s = self.taken_at.map(|t| t.elapsed().as_secs_f64());
        let c = &self.outbox.counts;
        h.sent = c.sent.load(Ordering::Relaxed);
        h.dropped = c.dropped.load(Ordering::Relaxed);
        h.send_errors = c.errors.load(Ordering::Relaxed);
        let json = serde_json::to_vec(&self.health).unwrap_or_default();
        self.post(Kind::Health, json, None);
    }

    fn send_summary(&self, file: &std::path::Path) {
        match std::fs::read(file) {
            Ok(bytes) => self.post(Kind::Summary, bytes, None),
            Err(e) => eprintln!(
                "telemetry: warning: no summary sent: {}: {e}",
                file.display()
            ),
        }
    }
}
