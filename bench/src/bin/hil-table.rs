//! `hil-table`: the hardware-in-the-loop run of `scenarios/paper-hil.toml` in
//! real time, for each of the four controllers, on the raw sensors with the laws
//! as published and through the navigation and rudder filters: eight real-time
//! runs at once (each on its own TCP port and iceoryx2 prefix), beside the same
//! eight sailed by the offline twin and the exact-state run. Not in CI: it takes
//! the run's length in wall time.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use anyhow::Context;
use clap::Parser;
use control_proc::ControllerKind;
use helm_report::Table;
use scenario::closed_loop::{simulate, Sailing};
use scenario::{Row, Scenario};
use studies::sensors::{self, Variant};

#[derive(Parser)]
#[command(
    about = "the hardware-in-the-loop table: four controllers, raw and filtered, real and twin"
)]
struct Args {
    /// Ship seconds of each run (real time).
    #[arg(long, default_value_t = 300.0)]
    seconds: f64,
    /// A short smoke run (20 s): checks that it works, not the numbers.
    #[arg(long)]
    quick: bool,
    /// The supervisor binary (default: next to this one).
    #[arg(long)]
    supervisor: Option<PathBuf>,
    /// Output folder (one run folder per configuration).
    #[arg(long, default_value = "out/bench/hil-table")]
    out: PathBuf,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

const SCENARIO: &str = "scenarios/paper-hil.toml";

/// The rudder filter's corner where it is on (`supervisor sensors`'s default).
const CORNER: f64 = 2.0;

/// The two ways each controller is run, as `supervisor sensors` makes them.
const WAYS: [(&str, Variant); 2] = [
    ("raw sensors, laws as published", Variant::Raw),
    ("navigation and rudder filters", Variant::Smoothed),
];

/// A port nobody listens on now.
fn free_port() -> anyhow::Result<u16> {
    Ok(std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port())
}

/// One real-time run, started.
struct Started {
    kind: ControllerKind,
    way: usize,
    dir: PathBuf,
    child: Child,
}

fn start(a: &Args, sup: &Path, kind: ControllerKind, way: usize) -> anyhow::Result<Started> {
    let port = free_port()?;
    let tcp = format!("\"tcp:127.0.0.1:{port}\"");
    let dir = a.out.join(format!("{}-{way}", kind.name()));
    let mut cmd = Command::new(sup);
    cmd.args(["run", "--scenario", SCENARIO, "--controller", kind.name()])
        .args(["--duration-s", &a.seconds.to_string()])
        .arg("--out")
        .arg(&dir)
        .args([
            "--prefix",
            &format!("hilt{}k{way}{kind:?}", std::process::id()),
        ])
        // Explicit: started by cargo, the supervisor would build the loop again.
        .arg("--bin-dir")
        .arg(sup.parent().unwrap_or(Path::new(".")));
    for s in [
        format!("nmea_ship.serve={tcp}"),
        format!("bridge.input={tcp}"),
        format!("bridge.output={tcp}"),
    ] {
        cmd.args(["--set", &s]);
    }
    for s in WAYS[way].1.overrides(CORNER) {
        cmd.args(["--set", &s]);
    }
    let child = cmd
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .with_context(|| format!("starting {}", sup.display()))?;
    Ok(Started {
        kind,
        way,
        dir,
        child,
    })
}

/// Command total variation (deg) and RMS cross-track error (m) of rows.
fn tv_and_rms(rows: &[Row]) -> (f64, f64) {
    (
        sensors::command_tv_deg(rows),
        sensors::rms_cross_track_m(rows),
    )
}

/// The offline rows of `kind` sailed `sailing` as `variant` makes the scenario.
fn offline(
    a: &Args,
    kind: ControllerKind,
    sailing: Sailing,
    variant: Variant,
) -> anyhow::Result<Vec<Row>> {
    let mut o = vec![format!("duration_s={}", a.seconds)];
    o.extend(variant.overrides(CORNER));
    let s = Scenario::load_with(Path::new(SCENARIO), &o)?;
    let env = plant_proc::Environment::new(&s.file.environment, &s.ship, &s.path)?;
    Ok(simulate(&s, kind, env, sailing, |_| {})?)
}

fn main() -> anyhow::Result<()> {
    let mut a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("hil-table", a.write_docs.as_deref(), &machine);
    if a.quick {
        a.seconds = 20.0;
    }
    anyhow::ensure!(
        a.seconds >= 10.0 && a.seconds <= 1500.0,
        "--seconds {}: expected [10, 1500]",
        a.seconds
    );
    let sup = bench::harness::supervisor_binary(a.supervisor.as_deref(), "hil-table")?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    eprintln!(
        "hil-table: 8 real-time runs of {} s at once, then their twins",
        a.seconds
    );
    let mut started = Vec::new();
    for kind in ControllerKind::ALL {
        for way in 0..2 {
            started.push(start(&a, &sup, kind, way)?);
        }
    }
    let mut t = Table::new([
        "controller",
        "the ship seen",
        "exact: command TV (deg)",
        "real: command TV (deg)",
        "x exact",
        "twin: command TV (deg)",
        "exact: RMS e_y (m)",
        "real: RMS e_y (m)",
        "twin: RMS e_y (m)",
        "real: deadline misses",
    ]);
    // The exact run is the same for both ways of a controller: sailed once.
    let mut exact: Option<(ControllerKind, (f64, f64))> = None;
    for s in started {
        let out = s.child.wait_with_output()?;
        let summary = bench::harness::run_summary(&s.dir, &out).map_err(anyhow::Error::msg)?;
        let real = scenario::trajectory::read_csv(&s.dir.join("trajectory.csv"))
            .map_err(anyhow::Error::msg)?;
        let (label, variant) = WAYS[s.way];
        let twin = offline(&a, s.kind, Sailing::ThroughSensors, variant)?;
        let (tv_e, rms_e) = match exact {
            Some((k, e)) if k == s.kind => e,
            _ => tv_and_rms(&offline(&a, s.kind, Sailing::Exact, Variant::Exact)?),
        };
        exact = Some((s.kind, (tv_e, rms_e)));
        let ((tv_r, rms_r), (tv_t, rms_t)) = (tv_and_rms(&real), tv_and_rms(&twin));
        t.row([
            s.kind.name().to_string(),
            label.to_string(),
            format!("{tv_e:.0}"),
            format!("{tv_r:.0}"),
            format!("{:.2}", tv_r / tv_e),
            format!("{tv_t:.0}"),
            format!("{rms_e:.1}"),
            format!("{rms_r:.1}"),
            format!("{rms_t:.1}"),
            summary["deadline_misses"].to_string(),
        ]);
    }
    let title = format!(
        "Hardware in the loop: {SCENARIO}, {} s, four controllers, raw and filtered",
        a.seconds
    );
    let conditions = serde_json::json!({
        "runs": "8 real-time `supervisor run` at once, one per controller and way, each on its own TCP port",
        "exact": "the offline run on the exact state, laws as published",
        "twin": "the offline twin (simulate --through-sensors) with the same settings",
        "rows": "the states the loop saw (real and twin: through the sensors), up to the run's end",
    });
    let body = bench::harness::page_body(&conditions, t.markdown().trim_end());
    let text = format!("# {title}\n\n{body}\n");
    std::fs::write(a.out.join("hil-table.md"), &text)?;
    print!("{text}");
    match page {
        Some(p) => Ok(p.write(&title, &body)?),
        None => Ok(()),
    }
}
