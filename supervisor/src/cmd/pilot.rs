//! `supervisor pilot`: the operator's command interface to a running loop's
//! track-control system. A command is one `PilotCommand` sample on the run's
//! `helmsman/pilot_command` topic; the controller takes it at its next step and
//! answers with an accepted or refused event carrying the command's number,
//! which this waits for and prints. `status` reads the mode and alarms the
//! last rudder command carries. The protocol is in docs/design/track-control.md.

use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use control_proc::pilot_wire;
use ipc_types::{pilot_event, pilot_mode, service, PilotCommand, PilotEvent, RudderCommand};
use pilot::alarm::{AlarmId, ALL};
use pilot::{Command, Event, Mode};
use rt_shell::ipc::{node, Sender, Tap};

/// `supervisor pilot` options.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct Args {
    /// The run's iceoryx2 prefix (default: the one live run).
    #[arg(long)]
    prefix: Option<String>,
    /// Seconds to wait for a run, and for the answer.
    #[arg(long, default_value_t = 10.0)]
    wait_s: f64,
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand, Debug, Clone)]
enum What {
    /// The mode, the set heading and the alarms shown.
    Status,
    /// Stop steering: no rudder order leaves the loop.
    Standby,
    /// Hold a heading (deg, 0 to 360).
    Heading {
        /// The set heading (deg).
        deg: f64,
    },
    /// Engage track control (refused, with the reason, unless the ship is
    /// near the track and on its course with every sensor valid).
    Track,
    /// Acknowledge an alarm by its ALR number (101-110), or every one shown.
    Ack {
        /// The alarm's number; none: all.
        number: Option<u16>,
    },
}

impl Args {
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        let (prefix, _) = supervisor::watch::find_live_run(self.prefix.as_deref(), self.wait_s)?;
        let n = node(&prefix, "pilot-client").context("joining the run")?;
        let command = match self.what {
            What::Status => return status(&n, self.wait_s),
            What::Standby => Command::Standby,
            What::Heading { deg } => Command::Heading { set_deg: deg },
            What::Track => Command::Track,
            What::Ack { number: None } => Command::AckAll,
            What::Ack { number: Some(k) } => Command::Ack {
                alarm: AlarmId::from_alr(k).with_context(|| {
                    format!("no alarm has the number {k}: they are 101 to 110 (`supervisor pilot status` shows those raised)")
                })?,
            },
        };
        let events = Tap::<PilotEvent>::open(&n, service::PILOT_EVENT)
            .context("this run has no pilot topics (was it started by an older supervisor?)")?;
        let tx = Sender::<PilotCommand>::open(&n, service::PILOT_COMMAND)?;
        // A command is kept for nobody: sent before the controller listens, it
        // would be lost. Its first rudder command shows it listens.
        last_command(&n, self.wait_s)?;
        let id = (u64::from(std::process::id()) << 20)
            | u64::from(rt_shell::monotonic_ns() as u32 >> 12);
        let mut sample = pilot_wire::command_sample(command, id, pilot_event::origin::LOCAL);
        sample.stamp_ns = rt_shell::monotonic_ns();
        anyhow::ensure!(tx.send(sample), "the command could not be published");
        let reply = wait_for(&events, id, self.wait_s)?;
        match reply {
            (pilot_event::ACCEPTED, _) => {
                println!("accepted: {command:?}");
                Ok(())
            }
            (_, text) => bail!("refused: {text}"),
        }
    }
}

/// The reply to command `id`: its kind and its words.
fn wait_for(events: &Tap<PilotEvent>, id: u64, wait_s: f64) -> anyhow::Result<(u32, String)> {
    let until = Instant::now() + Duration::from_secs_f64(wait_s.max(0.0));
    loop {
        let mut reply = None;
        events.drain(|e| {
            let answer = matches!(e.kind, pilot_event::ACCEPTED | pilot_event::REFUSED);
            if answer && e.command_id == id {
                let text = match pilot_wire::decode(&e) {
                    Ok(Event::Refused { reason, .. }) => format!("{reason:?}"),
                    Ok(ev) => supervisor::run::pilot_log::describe(&ev),
                    Err(pilot_event::reason::NO_PILOT) => {
                        "this run's scenario has no track-control system ([pilot])".into()
                    }
                    Err(_) => "the loop did not understand the command".into(),
                };
                reply = Some((e.kind, text));
            }
        });
        if let Some(r) = reply {
            return Ok(r);
        }
        if Instant::now() >= until {
            bail!("no answer from the controller within {wait_s} s (is the loop still running?)");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The controller's latest rudder command (the topic keeps one for a newcomer).
fn last_command(n: &rt_shell::ipc::IpcNode, wait_s: f64) -> anyhow::Result<RudderCommand> {
    let commands = Tap::<RudderCommand>::open(n, service::RUDDER_COMMAND)?;
    let until = Instant::now() + Duration::from_secs_f64(wait_s.max(0.0));
    loop {
        let mut last = None;
        commands.drain(|c| last = Some(c));
        if let Some(c) = last {
            return Ok(c);
        }
        if Instant::now() >= until {
            bail!("no rudder command within {wait_s} s: is the loop running?");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn status(n: &rt_shell::ipc::IpcNode, wait_s: f64) -> anyhow::Result<()> {
    let last = last_command(n, wait_s)?;
    if last.pilot_mode == pilot_mode::NONE {
        println!(
            "mode: none (this run's scenario has no [pilot]: the route is steered from the start)"
        );
        return Ok(());
    }
    let mode = match pilot_wire::mode_of(last.pilot_mode, last.set_heading_rad) {
        Some(Mode::Heading { set_rad }) => format!(
            "heading control, set {:.1} deg",
            set_rad.to_degrees().rem_euclid(360.0)
        ),
        Some(Mode::Track) => "track control".into(),
        Some(Mode::Standby) => "standby".into(),
        None => format!("unknown ({})", last.pilot_mode),
    };
    println!("mode: {mode}");
    for a in ALL {
        let (active, unack) = (
            last.alarms_active & a.bit() != 0,
            last.alarms_unacknowledged & a.bit() != 0,
        );
        if active || unack {
            let (k, text) = a.alr();
            let state = match (active, unack) {
                (true, true) => "active, unacknowledged",
                (true, false) => "active, acknowledged",
                _ => "rectified, unacknowledged",
            };
            println!("alarm {k} {text}: {state}");
        }
    }
    println!("events so far: {}", last.pilot_events);
    Ok(())
}
