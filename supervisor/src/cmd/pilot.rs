//! `supervisor pilot`: the operator's command interface to a running loop's
//! track-control system. A command is one `PilotCommand` sample on the run's
//! `helmsman/pilot_command` topic; the controller takes it at its next step and
//! answers with an accepted or refused event carrying the command's number,
//! which this waits for and prints. `status` reads the mode and alarms the
//! last rudder command carries. The protocol is in docs/design/track-control.md.

use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use ipc_types::{service, RudderCommand};
use pilot::alarm::AlarmId;
use pilot::Command;
use rt_shell::ipc::{node, IpcNode, Tap};
use supervisor::watch::pilot::{alarm_lines, mode_words, Client};

/// `supervisor pilot` options.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct Args {
    /// The run's iceoryx2 prefix (default: the one live run).
    #[arg(long)]
    prefix: Option<String>,
    /// Seconds to wait for a run, and for the answer.
    #[arg(long, default_value_t = 10.0)]
    wait_s: f64,
    /// From shore (with --connect or --listen): the ship, by the name its
    /// telemetry publishes under.
    #[arg(long)]
    ship: Option<String>,
    /// From shore: the access key the ship's telemetry was given
    /// (`--telemetry-command-key`), in a file only its owner may read.
    #[arg(long, value_name = "FILE")]
    key: Option<std::path::PathBuf>,
    /// From shore: this client's name in the ship's record.
    #[arg(long, default_value = "shore")]
    from: String,
    /// A ship far away, through its telemetry over zenoh: where to meet it.
    #[command(flatten)]
    link: supervisor::telemetry::link::LinkArgs,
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
    /// Accept the route a chart plotter offered (in track control only where
    /// it could be engaged): it becomes the track.
    AcceptRoute {
        /// The route's number (`status` shows it); none: the one waiting.
        number: Option<u64>,
    },
}

impl Args {
    pub(crate) fn run(&self) -> anyhow::Result<()> {
        if self.link.given() {
            return self.sent_from_shore();
        }
        let (prefix, _) = supervisor::watch::find_live_run(self.prefix.as_deref(), self.wait_s)?;
        let n = node(&prefix, "pilot-client").context("joining the run")?;
        if matches!(self.what, What::Status) {
            return status(&last_command(&n, self.wait_s)?);
        }
        let command = self.command(|| last_command(&n, self.wait_s))?;
        // A command is kept for nobody: sent before the controller listens, it
        // would be lost. Its first rudder command shows it listens, and that
        // the run's topics exist: a run just starting has none yet.
        last_command(&n, self.wait_s)?;
        let mut client = Client::open(&n)
            .context("this run has no pilot topics (was it started by an older supervisor?)")?;
        let id = client
            .send(command)
            .context("the command could not be published")?;
        let until = Instant::now() + Duration::from_secs_f64(self.wait_s.max(0.0));
        loop {
            if let Some((_, accepted, words)) = client.answers().into_iter().find(|a| a.0 == id) {
                if accepted {
                    println!("{words}");
                    return Ok(());
                }
                bail!("{words}");
            }
            if Instant::now() >= until {
                bail!(
                    "no answer from the controller within {} s (is the loop still running?)",
                    self.wait_s
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Args {
    /// The command asked for; `last` gives the pilot's newest state where the
    /// command depends on it (the route waiting).
    fn command(
        &self,
        last: impl FnOnce() -> anyhow::Result<RudderCommand>,
    ) -> anyhow::Result<Command> {
        Ok(match self.what {
            What::Status => bail!("status is not a command"),
            What::AcceptRoute { number: Some(route) } => Command::AcceptRoute { route },
            What::AcceptRoute { number: None } => match last()?.route_offered {
                0 => bail!("no route is waiting to be accepted (a chart plotter sends one to the bridge's input as WPL and RTE sentences)"),
                route => Command::AcceptRoute { route },
            },
            What::Standby => Command::Standby,
            What::Heading { deg } => Command::Heading { set_deg: deg },
            What::Track => Command::Track,
            What::Ack { number: None } => Command::AckAll,
            What::Ack { number: Some(k) } => Command::Ack {
                alarm: AlarmId::from_alr(k).with_context(|| {
                    format!("no alarm has the number {k}: they are 101 to 110 (`supervisor pilot status` shows those raised)")
                })?,
            },
        })
    }

    /// The same, to a ship far away through its telemetry.
    fn sent_from_shore(&self) -> anyhow::Result<()> {
        let ship = self
            .ship
            .as_deref()
            .context("from shore, name the ship: --ship NAME")?;
        let shore = supervisor::telemetry::shore::Shore::open(&self.link, ship, self.wait_s)?;
        let result = if matches!(self.what, What::Status) {
            shore.heard().and_then(|c| status(&c))
        } else {
            let key = self
                .key
                .as_deref()
                .context("from shore, a command needs the ship's access key: --key FILE");
            key.and_then(|k| {
                let command = self.command(|| shore.heard())?;
                shore.command(command, k, &self.from)
            })
            .map(|words| println!("{words}"))
        };
        shore.close();
        result
    }
}

/// The controller's latest rudder command (the topic keeps one for a newcomer).
fn last_command(n: &IpcNode, wait_s: f64) -> anyhow::Result<RudderCommand> {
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

fn status(last: &RudderCommand) -> anyhow::Result<()> {
    let Some(mode) = mode_words(last) else {
        println!(
            "mode: none (this run's scenario has no [pilot]: the route is steered from the start)"
        );
        return Ok(());
    };
    println!("mode: {mode}");
    for a in alarm_lines(last) {
        println!("alarm {a}");
    }
    match last.route {
        0 => println!("route: the scenario's"),
        k => println!("route: {k}, offered while the loop ran"),
    }
    if last.route_offered != 0 {
        println!(
            "route offered: {} (supervisor pilot accept-route)",
            last.route_offered
        );
    }
    println!("events so far: {}", last.pilot_events);
    Ok(())
}
