//! `supervisor watch`: a live view of a running loop, in the terminal (ratatui,
//! works over ssh) or as plain lines. It taps the state and command topics as one
//! more subscriber without a listener, so the loop neither waits for it nor
//! wakes it (`rt_shell::ipc::Tap`); its effect on the loop's latency is measured
//! by `bench --bin watch-effect`.

pub mod pilot;
pub mod remote;
pub mod state;
pub mod view;
pub mod web;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use clap::Parser;
use ipc_types::{service, RudderCommand, ShipState};
use rt_shell::ipc::{node, termination_requested, Tap};
use scenario::Scenario;

use crate::run::RunOptions;
use state::{Live, RunFacts};

/// `supervisor watch` options.
#[derive(clap::Args, Debug, Clone)]
pub struct WatchArgs {
    /// The run's iceoryx2 prefix, as `supervisor run` prints it when it starts
    /// (default: the one live run; with two runs it must be given).
    #[arg(long)]
    pub prefix: Option<String>,
    /// One status line every `--every-s` instead of the terminal view (for logs).
    #[arg(long)]
    pub plain: bool,
    /// Seconds between plain lines.
    #[arg(long, default_value_t = 1.0)]
    pub every_s: f64,
    /// Frames a second of the terminal view: each frame is output the terminal
    /// (sshd, the emulator) must process on the loop's cores; 4 is smooth for a ship.
    #[arg(long, default_value_t = 4.0)]
    pub fps: f64,
    /// Seconds to wait for a run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// At the end, write the last screen as text to this file (140 x 45), for a
    /// log or a bug report.
    #[arg(long)]
    pub snapshot: Option<PathBuf>,
    /// With --connect or --listen: the ship to show, by the name its telemetry
    /// publishes under (default: the first seen).
    #[arg(long)]
    pub ship: Option<String>,
    /// A ship far away, through its telemetry over zenoh (`supervisor run
    /// --telemetry`): where to meet it.
    #[command(flatten)]
    pub link: crate::telemetry::link::LinkArgs,
    /// Also serve the view as a web page on this address, e.g.
    /// 127.0.0.1:8080 (read-only: the track, rudder, errors and alarms, live).
    #[arg(long, value_name = "ADDR")]
    pub web: Option<std::net::SocketAddr>,
}

impl WatchArgs {
    /// Whether the ship is watched over the network rather than on this machine.
    pub fn remote(&self) -> bool {
        self.link.given()
    }
}

/// Where the view's samples come from, and when it is over.
pub trait Feed {
    /// Takes what came into `live`; the lines worth printing.
    fn take(&mut self, live: &mut Live) -> Vec<String>;
    /// Whether the run is over (or the view was told to end).
    fn over(&mut self, live: &Live) -> bool;
    /// The ship's name where the feed knows it (a remote ship's telemetry).
    fn source(&self) -> Option<String> {
        None
    }
}

/// The taps of a run on this machine.
struct Local<'a> {
    states: &'a Tap<ShipState>,
    commands: &'a Tap<RudderCommand>,
    end: End,
    n: &'a rt_shell::ipc::IpcNode,
}

impl Feed for Local<'_> {
    fn take(&mut self, live: &mut Live) -> Vec<String> {
        take(self.states, self.commands, live);
        Vec::new()
    }

    fn over(&mut self, live: &Live) -> bool {
        self.end.over(live.states) || termination_requested(self.n)
    }
}

/// Watches until the run ends or the user quits; prints the last status.
pub fn watch(a: &WatchArgs) -> anyhow::Result<()> {
    // Bound first, so that an address in use is told before any wait.
    let web = a.web.map(web::Web::serve).transpose()?;
    if let Some(addr) = a.web {
        eprintln!("watch: the view's web page is at http://{addr}/");
    }
    if a.remote() {
        return remote::watch(a, web.as_ref());
    }
    // The loop first: the view takes only CPU time nothing else wants.
    if let Err(e) = rt_shell::realtime::run_only_when_idle() {
        eprintln!("watch: warning: SCHED_IDLE not set ({e}); the view competes with the loop");
    }
    let (prefix, pid) = find_run(a)?;
    let facts = pid.and_then(run_facts).unwrap_or_default();
    let (n, states, commands) = attach(&prefix, pid, a.wait_s, "watch")?;
    eprintln!(
        "watch: attached to the run under prefix {prefix}{}",
        pid.map_or(String::new(), |p| format!(" (supervisor pid {p})"))
    );
    let mut live = Live::new(facts);
    let mut feed = Local {
        states: &states,
        commands: &commands,
        end: End::new(pid),
        n: &n,
    };
    // The keys command the pilot; a run from an older supervisor has no
    // pilot topics, and its view has no keys but q.
    let mut client = (!a.plain).then(|| pilot::Client::open(&n).ok()).flatten();
    show(
        a,
        &mut feed,
        &mut live,
        (&prefix, web.as_ref()),
        client.as_mut(),
    )?;
    println!(
        "watch: {} ({} states seen, {} dropped by the watch)",
        live.status(),
        live.states,
        live.missed_by_watch
    );
    drop((states, commands));
    drop(n);
    clean_up_after(&prefix, pid);
    Ok(())
}

/// The plain lines or the terminal view until `feed` is over, then the
/// snapshot if asked for.
fn show(
    a: &WatchArgs,
    feed: &mut dyn Feed,
    live: &mut Live,
    (title, web): (&str, Option<&web::Web>),
    client: Option<&mut pilot::Client>,
) -> anyhow::Result<()> {
    let mut paged;
    let feed: &mut dyn Feed = match web {
        Some(w) => {
            paged = web::WebFeed::new(feed, w, title.to_string());
            &mut paged
        }
        None => feed,
    };
    if a.plain {
        let every = Duration::from_secs_f64(a.every_s.max(0.05));
        while !feed.over(live) {
            std::thread::sleep(every);
            for note in feed.take(live) {
                println!("{note}");
            }
            let mut line = format!("watch: {}", live.status());
            for extra in [live.pilot_line(), live.link_line.clone()]
                .into_iter()
                .flatten()
            {
                line = format!("{line}  |  {extra}");
            }
            println!("{line}");
        }
    } else {
        let frame = Duration::from_secs_f64(1.0 / a.fps.clamp(0.2, 30.0));
        tui(feed, live, (title, frame), client)?;
    }
    feed.take(live);
    if let Some(file) = &a.snapshot {
        std::fs::write(file, view::snapshot(live, title, 140, 45)?)
            .with_context(|| format!("writing {}", file.display()))?;
    }
    Ok(())
}

/// Joins the run under `prefix` as node `name` and taps its states and
/// commands, waiting up to `wait_s` for its topics.
pub(crate) fn attach(
    prefix: &str,
    pid: Option<i32>,
    wait_s: f64,
    name: &str,
) -> anyhow::Result<(rt_shell::ipc::IpcNode, Tap<ShipState>, Tap<RudderCommand>)> {
    // A run just started may not have made its topics yet; one that does not
    // exist must not get a management segment from this node.
    let until = Instant::now() + Duration::from_secs_f64(wait_s.max(0.0));
    while rt_shell::ipc::shm_files(prefix).is_empty() {
        anyhow::ensure!(
            Instant::now() < until,
            "no loop under the prefix {prefix}: nothing of it in /dev/shm after {wait_s} s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let n = node(prefix, name).context("joining the run")?;
    let taps = loop {
        let taps = Tap::<ShipState>::open(&n, service::SHIP_STATE)
            .and_then(|s| Tap::<RudderCommand>::open(&n, service::RUDDER_COMMAND).map(|c| (s, c)));
        match taps {
            Ok(t) => break Ok(t),
            Err(_) if Instant::now() < until => std::thread::sleep(Duration::from_millis(100)),
            Err(e) => break Err(e),
        }
    };
    match taps {
        Ok((s, c)) => Ok((n, s, c)),
        Err(e) => {
            drop(n);
            clean_up_after(prefix, pid);
            Err(anyhow::anyhow!("no loop under the prefix {prefix}: {e}"))
        }
    }
}

/// A watcher that outlives its run (or found none) removes the run's management
/// segment, which the supervisor leaves while any node of the run, the watcher's
/// included, is still there: only once the supervisor is gone and the segment is
/// the prefix's last file, so no other node of the run can still need it.
pub(crate) fn clean_up_after(prefix: &str, supervisor: Option<i32>) {
    let alive = supervisor.is_some_and(crate::run::process::alive);
    if alive || rt_shell::ipc::shm_files(prefix).len() > 1 {
        return;
    }
    if let Err(e) = rt_shell::ipc::remove_domain_segment(prefix) {
        eprintln!("watch: warning: {e}");
    }
}

fn tui(
    feed: &mut dyn Feed,
    live: &mut Live,
    (title, frame): (&str, Duration),
    mut client: Option<&mut pilot::Client>,
) -> anyhow::Result<()> {
    use ratatui::crossterm::event::{self, Event, KeyCode, KeyModifiers};
    let mut term = ratatui::init();
    let mut asked: Option<u64> = None;
    let result = (|| -> anyhow::Result<()> {
        while !feed.over(live) {
            let next = Instant::now() + frame;
            feed.take(live);
            if let Some(c) = client.as_deref() {
                for (id, _, words) in c.answers() {
                    if asked == Some(id) {
                        live.pilot_answer = Some(words);
                    }
                }
            }
            term.draw(|f| view::draw(f, live, title))?;
            // One frame each `frame`; q ends the view, the pilot's keys send.
            if event::poll(next.saturating_duration_since(Instant::now()))? {
                if let Event::Key(k) = event::read()? {
                    let ctrl_c =
                        k.code == KeyCode::Char('c') && k.modifiers.contains(KeyModifiers::CONTROL);
                    if matches!(k.code, KeyCode::Char('q') | KeyCode::Esc) || ctrl_c {
                        break;
                    }
                    let command = match k.code {
                        KeyCode::Char(ch) => live.key_command(ch),
                        _ => None,
                    };
                    if let (Some(cmd), Some(c)) = (command, client.as_deref_mut()) {
                        asked = c.send(cmd);
                        live.pilot_answer = Some(format!("{cmd:?} sent"));
                    }
                }
            }
        }
        Ok(())
    })();
    ratatui::restore();
    result
}

/// Drains both taps in sample order: each state, then the commands that answer it.
fn take(states: &Tap<ShipState>, commands: &Tap<RudderCommand>, live: &mut Live) {
    for s in in_order(states, commands) {
        match s {
            Tapped::State(s) => live.on_state(s),
            Tapped::Command(c) => live.on_command(c),
        }
    }
}

/// A sample a tap gave.
pub enum Tapped {
    /// A state.
    State(ShipState),
    /// A command.
    Command(RudderCommand),
}

/// What the taps hold, in the loop's order: each command after the state it
/// answers and before the next.
pub(crate) fn in_order(states: &Tap<ShipState>, commands: &Tap<RudderCommand>) -> Vec<Tapped> {
    let mut ss = Vec::new();
    let mut cs = Vec::new();
    states.drain(|s| ss.push(s));
    commands.drain(|c| cs.push(c));
    let mut out = Vec::with_capacity(ss.len() + cs.len());
    let mut cs = cs.into_iter().peekable();
    for s in ss {
        while let Some(c) = cs.next_if(|c| c.state_sequence < s.sequence) {
            out.push(Tapped::Command(c));
        }
        out.push(Tapped::State(s));
    }
    out.extend(cs.map(Tapped::Command));
    out
}

/// The run to watch: `--prefix`, or the one live run (waiting `--wait-s` for it).
fn find_run(a: &WatchArgs) -> anyhow::Result<(String, Option<i32>)> {
    find_live_run(a.prefix.as_deref(), a.wait_s)
}

/// The run under `prefix`, or the one live run (waiting up to `wait_s` for one),
/// with its supervisor's pid where known.
pub fn find_live_run(prefix: Option<&str>, wait_s: f64) -> anyhow::Result<(String, Option<i32>)> {
    if let Some(p) = prefix {
        return Ok((p.to_string(), supervisor_of(p)));
    }
    let until = Instant::now() + Duration::from_secs_f64(wait_s.max(0.0));
    loop {
        let runs = crate::run::sweep::live_runs();
        match runs.len() {
            1 => return Ok((runs[0].0.clone(), Some(runs[0].1))),
            0 if Instant::now() < until => std::thread::sleep(Duration::from_millis(200)),
            0 => bail!("no running loop found in {wait_s:.0} s: start one with `supervisor run` (or give --prefix)"),
            _ => bail!(
                "{} runs are live: give --prefix, one of {}",
                runs.len(),
                runs.iter().map(|r| format!("{} (supervisor pid {})", r.0, r.1)).collect::<Vec<_>>().join(", ")
            ),
        }
    }
}

/// A process beside the loop (`nmea-server`, `telemetry`), named `name`: set to
/// idle priority, and the run it serves with its supervisor's pid (given by the
/// supervisor that started it, or the one live run, or the run under `prefix`).
pub(crate) fn companion_of(
    name: &str,
    supervisor_pid: Option<i32>,
    prefix: Option<&str>,
    wait_s: f64,
) -> anyhow::Result<(String, Option<i32>)> {
    if let Err(e) = rt_shell::realtime::run_only_when_idle() {
        eprintln!("{name}: warning: SCHED_IDLE not set ({e}); it competes with the loop");
    }
    match (supervisor_pid, prefix) {
        (Some(p), Some(prefix)) => Ok((prefix.to_string(), Some(p))),
        _ => find_live_run(prefix, wait_s),
    }
}

/// The pid of the `supervisor run` started with `--prefix prefix`.
fn supervisor_of(prefix: &str) -> Option<i32> {
    crate::run::sweep::processes()?
        .into_iter()
        .find_map(|(pid, args)| {
            let exe = Path::new(args.first()?).file_name()?;
            let ours = exe == "supervisor"
                && args.iter().any(|a| a == "run")
                && args
                    .windows(2)
                    .any(|w| w[0] == "--prefix" && w[1] == prefix);
            ours.then_some(pid)
        })
}

/// Whether the run is over: its supervisor is gone, or (supervisor unknown) no
/// state came for [`QUIET`] after some had.
pub(crate) struct End {
    pid: Option<i32>,
    seen: u64,
    since: Instant,
}

/// How long a run whose supervisor is unknown may be silent before it counts as over.
const QUIET: Duration = Duration::from_secs(3);

impl End {
    /// The end of the run of supervisor `pid` (unknown: none).
    pub(crate) fn new(pid: Option<i32>) -> End {
        End {
            pid,
            seen: 0,
            since: Instant::now(),
        }
    }

    /// Whether the run is over, `states` taken so far.
    pub(crate) fn over(&mut self, states: u64) -> bool {
        if states != self.seen {
            self.seen = states;
            self.since = Instant::now();
        }
        match self.pid {
            Some(p) => !crate::run::process::alive(p),
            None => self.seen > 0 && self.since.elapsed() > QUIET,
        }
    }
}

/// The scenario and the options of the run supervisor `pid` was started
/// with, read from its command line and folder.
pub(crate) fn run_line(pid: i32) -> Option<(Scenario, RunOptions)> {
    #[derive(Parser)]
    struct RunLine {
        #[command(flatten)]
        opts: RunOptions,
    }
    let args = crate::run::sweep::args_of(pid)?;
    let at = args.iter().position(|a| a == "run")?;
    let line = RunLine::try_parse_from(
        std::iter::once("run".to_string()).chain(args[at + 1..].iter().cloned()),
    )
    .ok()?;
    let cwd = std::fs::read_link(format!("/proc/{pid}/cwd")).ok()?;
    let o = line.opts;
    let path = scenario_path(&cwd, &o.scenario)?;
    let s = Scenario::load_with(&path, &o.overrides).ok()?;
    Some((s, o))
}

/// The run's scenario, read from its supervisor's command line and folder.
pub(crate) fn run_facts(pid: i32) -> Option<RunFacts> {
    let (s, o) = run_line(pid)?;
    let controller = o.controller.unwrap_or(s.file.controller);
    let period_ms = crate::run::period_ms(&o, &s);
    Some(RunFacts {
        title: format!("{} ({})", s.file.name, controller.name()),
        waypoints: s.file.guidance.waypoints_m.clone(),
        duration_s: o.duration_s.unwrap_or(s.file.duration_s),
        period_us: 1000.0 * period_ms,
    })
}

fn scenario_path(cwd: &Path, p: &Path) -> Option<PathBuf> {
    let beside = cwd.join(p);
    if beside.is_file() {
        return Some(beside);
    }
    helm_config::shipped::locate(p).ok()
}
