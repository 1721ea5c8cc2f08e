//! The options of `supervisor run` (its command-line arguments) and the fault
//! policies they choose.

use std::path::PathBuf;

use control_proc::ControllerKind;
use rt_shell::Schedule;
use serde::Serialize;

/// What to do about a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Policy {
    /// Write it to events.jsonl and carry on.
    Record,
    /// Safe state: the plant puts the rudder midships and ignores commands; the loop goes on.
    SafeMidships,
    /// Safe state: the plant holds the last command it had and ignores new ones.
    SafeHold,
    /// Stop the loop.
    Stop,
}

/// Options of a run (also its command-line arguments).
#[derive(Debug, Clone, clap::Args)]
pub struct RunOptions {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper-retuned.toml")]
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Schedule: event-triggered, time-triggered, or lockstep (= `simulate`).
    #[arg(long, value_enum, default_value_t = Schedule::Event)]
    pub schedule: Schedule,
    /// Wall-clock period (ms); default: the control period / --realtime-factor.
    #[arg(long)]
    pub period_ms: Option<f64>,
    /// Ship seconds per wall second [default: 50; with the sensor bridge 1, the
    /// only speed a real ship has].
    #[arg(long)]
    pub realtime_factor: Option<f64>,
    /// Ship time to run (s); default: the scenario's duration.
    #[arg(long)]
    pub duration_s: Option<f64>,
    /// Controller (one: the loop runs one); default: the scenario's `controller`.
    #[arg(long, value_parser = parse_controller)]
    pub controller: Option<ControllerKind>,
    /// Ask for SCHED_FIFO 50, core pinning, mlockall and a 1 ns timer slack (not
    /// /dev/cpu_dma_latency = 0: on a VM it costs more than it gives; the scenario's
    /// `[realtime]` table can still ask for it).
    #[arg(long)]
    pub rt: bool,
    /// How the processes' receivers wait; default: the scenario's `realtime.wait`.
    #[arg(long, value_enum)]
    pub wait: Option<WaitArg>,
    /// How each loop waits for its period's deadlines; default: the scenario's
    /// `realtime.tick`.
    #[arg(long, value_enum)]
    pub tick: Option<TickArg>,
    /// A process silent for this many loop periods is hung...
    #[arg(long, default_value_t = 10)]
    pub hang_periods: u32,
    /// ...but never sooner than this (ms): the floor that keeps a loaded or slow
    /// machine's stalls from counting as hangs.
    #[arg(long, default_value_t = 500)]
    pub heartbeat_timeout_ms: u64,
    /// This many deadline misses in a row escalate (0: never): the rudder has been
    /// frozen that long. The default is 5 s of ship time at a 0.1 s control period.
    #[arg(long, default_value_t = 50)]
    pub consecutive_miss_limit: u32,
    /// What to do when the plant refuses a command (not finite, beyond 90 deg, or of
    /// another layout); it holds the last good one meanwhile.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_bad_command: Policy,
    /// What to do when a state comes out of order (its sequence goes back or jumps,
    /// its stamp goes back) or the controller refuses one.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_bad_state: Policy,
    /// What to do when misses reach --consecutive-miss-limit in a row.
    #[arg(long, value_enum, default_value_t = Policy::SafeMidships)]
    pub on_consecutive_misses: Policy,
    /// Rudder demand beyond the limit for longer than this is a fault (ship s).
    #[arg(long, default_value_t = 120.0)]
    pub saturation_fault_s: f64,
    /// What to do on a deadline miss.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_deadline_miss: Policy,
    /// What to do on a saturation fault.
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_saturation: Policy,
    /// What to do when the sensor bridge's state lacks a fresh steering input (the
    /// controller already orders its stale-input rudder meanwhile).
    #[arg(long, value_enum, default_value_t = Policy::Record)]
    pub on_sensor_stale: Policy,
    /// What to do when the sensor bridge refuses samples as implausible (it has
    /// already dropped them: the controller never sees them). The option's name
    /// before layout v9, `--on-sensor-rejected`, is still taken.
    #[arg(long, value_enum, default_value_t = Policy::Record, alias = "on-sensor-rejected")]
    pub on_sensor_refused: Policy,
    /// Restart a dead or hung process up to this many times in a run (0 = stop the
    /// loop instead). The restarted process resumes from the state in the samples.
    #[arg(long, default_value_t = 0)]
    pub max_restarts: u32,
    /// Start-up time before tick 0 (ms).
    #[arg(long, default_value_t = 500)]
    pub startup_ms: u64,
    /// Folder with plant-proc, control-proc, observer-proc (default: next to this program).
    #[arg(long)]
    pub bin_dir: Option<PathBuf>,
    /// Seconds between the plain progress lines when stderr is not a terminal.
    #[arg(long, default_value_t = 5.0, value_parser = parse_status_every)]
    pub status_every_s: f64,
    /// How progress is shown on stderr (`main` picks from whether it is a terminal).
    #[arg(skip)]
    pub status: StatusStyle,
    /// Override a scenario value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Tell chart plotters and Signal K servers about the loop as NMEA 0183
    /// over TCP on this address, e.g. 127.0.0.1:10110 (`supervisor nmea-server`).
    #[arg(long, value_name = "ADDR")]
    pub nmea_tcp: Option<std::net::SocketAddr>,
    /// The local frame's origin on the chart for `--nmea-tcp`, `LAT,LON` in
    /// degrees, where the scenario gives none.
    #[arg(long, value_parser = crate::parse_origin)]
    pub nmea_origin: Option<(f64, f64)>,
    /// Tell the shore about the loop over zenoh, listening on this endpoint,
    /// e.g. tcp/0.0.0.0:7447 (`supervisor telemetry`; the shore's view is
    /// `supervisor watch --connect ENDPOINT`).
    #[arg(long, value_name = "ENDPOINT")]
    pub telemetry: Option<String>,
    /// The same, connecting to this endpoint (a zenoh router, or a shore
    /// view that listens) instead of or as well as listening.
    #[arg(long, value_name = "ENDPOINT")]
    pub telemetry_connect: Option<String>,
    /// The ship's name in the telemetry's keys, `helmsman/<ship>/...`
    /// (default: the scenario's file name).
    #[arg(long, value_name = "NAME")]
    pub telemetry_ship: Option<String>,
    /// States a second the telemetry sends (0.1-100; default: the scenario's
    /// telemetry.rate_hz, else 10).
    #[arg(long)]
    pub telemetry_rate_hz: Option<f64>,
    /// Take commands from shore (`supervisor pilot --connect`) signed with the
    /// access key in this file (only its owner may read it); without, the
    /// telemetry refuses every one. Each is recorded in remote-commands.jsonl.
    #[arg(long, value_name = "FILE")]
    pub telemetry_command_key: Option<PathBuf>,
    /// Also write the run to this recording for Rerun's viewer (`.rrd`,
    /// `supervisor record`; needs a supervisor built with `--features record`).
    #[arg(long, value_name = "FILE.rrd")]
    pub record: Option<PathBuf>,
    /// iceoryx2 prefix (default: fresh per run; tests set it to find the run).
    #[arg(long, hide = true)]
    pub prefix: Option<String>,
}

impl RunOptions {
    /// Whether the command line asks for the telemetry (then its endpoints,
    /// not the scenario's, are the ones used).
    pub fn telemetry_given(&self) -> bool {
        self.telemetry.is_some() || self.telemetry_connect.is_some()
    }
}

/// Checks every option against its stated limits before anything is started, so a
/// bad value is one message naming the option and what was expected, never a
/// half-started loop. `duration_s` is the option's or the scenario's.
pub fn check(o: &RunOptions, duration_s: f64) -> anyhow::Result<()> {
    let within = |name: &str, v: f64, lo: f64, hi: f64, unit: &str| {
        anyhow::ensure!(
            v.is_finite() && v >= lo && v <= hi,
            "{name} {v}: expected {lo} to {hi} {unit}"
        );
        Ok(())
    };
    anyhow::ensure!(
        duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_DURATION_S,
        "--duration-s {duration_s}: expected more than 0 and at most {MAX_DURATION_S} s of ship time"
    );
    if let Some(f) = o.realtime_factor {
        anyhow::ensure!(
            f.is_finite() && f > 0.0 && f <= 1e6,
            "--realtime-factor {f}: expected more than 0 and at most 1e6"
        );
    }
    within(
        "--heartbeat-timeout-ms",
        o.heartbeat_timeout_ms as f64,
        10.0,
        600_000.0,
        "ms",
    )?;
    within("--startup-ms", o.startup_ms as f64, 0.0, 60_000.0, "ms")?;
    within(
        "--saturation-fault-s",
        o.saturation_fault_s,
        0.0,
        1e6,
        "s of ship time",
    )?;
    within("--max-restarts", f64::from(o.max_restarts), 0.0, 1000.0, "")?;
    within(
        "--hang-periods",
        f64::from(o.hang_periods),
        1.0,
        1e6,
        "periods",
    )?;
    within(
        "--consecutive-miss-limit",
        f64::from(o.consecutive_miss_limit),
        0.0,
        1e6,
        "periods",
    )?;
    Ok(())
}

/// What the plant does on its own when commands stop coming: the supervisor's
/// consecutive-miss limit and its policy, so plant and supervisor agree; a policy
/// that only records or stops still leaves the plant its midships (it must do
/// something while nobody else can).
pub fn command_age(o: &RunOptions) -> plant_proc::process::CommandAgeLimit {
    use plant_proc::process::{CommandAgeAction, CommandAgeLimit};
    CommandAgeLimit {
        limit_periods: o.consecutive_miss_limit,
        action: match o.on_consecutive_misses {
            Policy::SafeHold => CommandAgeAction::Hold,
            Policy::SafeMidships | Policy::Stop | Policy::Record => CommandAgeAction::Midships,
        },
    }
}

/// Ship seconds per wall second of a simulated run when `--realtime-factor` is not
/// given: a 0.1 s control period becomes a 2 ms loop period, the hard period the
/// latency results are about.
pub const DEFAULT_REALTIME_FACTOR: f64 = 50.0;

/// The longest run `supervisor run` accepts (ship s): 11.6 days, far beyond any
/// voyage leg the scenarios describe, and small enough that its rows fit in memory.
pub const MAX_DURATION_S: f64 = 1e6;

/// `--wait`: how the processes' receivers wait for a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WaitArg {
    /// Sleep on the event until notified.
    Event,
    /// Poll without sleeping.
    Spin,
    /// Poll for the scenario's `realtime.hybrid_spin_us`, then sleep.
    Hybrid,
}

impl WaitArg {
    /// The scenario's spelling.
    pub fn choice(self) -> scenario::file::WaitChoice {
        match self {
            WaitArg::Event => scenario::file::WaitChoice::Event,
            WaitArg::Spin => scenario::file::WaitChoice::Spin,
            WaitArg::Hybrid => scenario::file::WaitChoice::Hybrid,
        }
    }
}

/// `--tick`: how each loop waits for its period's deadlines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TickArg {
    /// An absolute `clock_nanosleep` to each deadline.
    Sleep,
    /// A periodic absolute `timerfd`.
    Timerfd,
}

impl TickArg {
    /// The scenario's spelling.
    pub fn choice(self) -> scenario::file::TickChoice {
        match self {
            TickArg::Sleep => scenario::file::TickChoice::Sleep,
            TickArg::Timerfd => scenario::file::TickChoice::Timerfd,
        }
    }
}

/// Parses a controller name as the scenario files spell it; `all` is refused here,
/// because a loop runs one controller.
fn parse_controller(text: &str) -> Result<ControllerKind, String> {
    ControllerKind::from_name(text).ok_or_else(|| {
        let names: Vec<_> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
        format!(
            "expected one of {} (the loop runs one controller)",
            names.join(", ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        run: RunOptions,
    }

    fn opts(args: &[&str]) -> RunOptions {
        use clap::Parser;
        Cli::try_parse_from(std::iter::once("run").chain(args.iter().copied()))
            .unwrap()
            .run
    }

    #[test]
    fn bad_values_are_refused_with_the_option_and_its_limits() {
        let cases = [
            (
                // `=`: this test's own parser lacks the binary's negative numbers.
                vec!["--duration-s=-5"],
                -5.0,
                "--duration-s -5: expected more than 0",
            ),
            (vec![], 1e12, "--duration-s 1000000000000: expected"),
            (
                vec!["--heartbeat-timeout-ms", "0"],
                100.0,
                "--heartbeat-timeout-ms 0: expected 10 to 600000 ms",
            ),
            (
                vec!["--realtime-factor=-1"],
                100.0,
                "--realtime-factor -1: expected more than 0",
            ),
            (
                vec!["--saturation-fault-s", "NaN"],
                100.0,
                "--saturation-fault-s NaN",
            ),
        ];
        for (args, duration_s, message) in cases {
            let o = opts(&args);
            let duration_s = o.duration_s.unwrap_or(duration_s);
            let e = check(&o, duration_s).unwrap_err().to_string();
            assert!(e.starts_with(message), "{args:?}: {e}");
        }
        assert!(check(&opts(&[]), 1500.0).is_ok());
    }

    #[test]
    fn run_accepts_one_controller_and_names_the_choices_otherwise() {
        assert_eq!(
            parse_controller("afsmc-ftdo"),
            Ok(ControllerKind::AfsmcFtdo)
        );
        let e = parse_controller("all").unwrap_err();
        assert!(e.contains("smc, afsmc, afsmc-ftdo"), "{e}");
    }
}

/// How `run` shows its progress on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StatusStyle {
    /// Nothing (the library's default: tests and embedders).
    #[default]
    Off,
    /// One line redrawn four times a second (a terminal).
    Live,
    /// A plain line every few seconds (a log file, a pipe, a CI job).
    Plain,
}

fn parse_status_every(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.01 => Ok(v),
        _ => Err(format!("{s:?}: expected seconds, at least 0.01")),
    }
}
