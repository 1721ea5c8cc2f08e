//! `supervisor`: the helmsman command line: `run` (the real-time loop) and the
//! offline studies, one short function per subcommand.
#![allow(clippy::disallowed_methods)] // the supervisor owns the clock and its threads

mod plot;
mod scenario_cmd;

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use control_proc::ControllerKind;
use plant_proc::Ship;
use scenario::Scenario;
use studies::paper::{convergence, metrics, simulate};
use studies::ship::manoeuvre::{self, ManoeuvreSetup, Side};
use studies::ship::{figure, imo, nomoto, report, sensitivity, validation};

/// Which controller(s) `simulate` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ControllerChoice {
    /// Plain SMC.
    Smc,
    /// AF-SMC.
    Afsmc,
    /// AF-SMC + FTDO.
    AfsmcFtdo,
    /// helmsman's own controller.
    Helm,
    /// The paper's three.
    Paper,
    /// All four: the paper's three and helm.
    All,
}

impl ControllerChoice {
    fn kinds(self) -> Vec<ControllerKind> {
        match self {
            ControllerChoice::Smc => vec![ControllerKind::Smc],
            ControllerChoice::Afsmc => vec![ControllerKind::Afsmc],
            ControllerChoice::AfsmcFtdo => vec![ControllerKind::AfsmcFtdo],
            ControllerChoice::Helm => vec![ControllerKind::Helm],
            ControllerChoice::Paper => ControllerKind::PAPER.to_vec(),
            ControllerChoice::All => ControllerKind::ALL.to_vec(),
        }
    }
}

#[derive(Parser)]
#[command(version, about = "helmsman supervisor and offline tools")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every command that loads a ship.
#[derive(clap::Args, Clone)]
struct ShipArgs {
    /// Ship description (TOML).
    #[arg(long, default_value = "scenarios/ships/kvlcc2.toml")]
    ship: PathBuf,
    /// Rudder variant from the ship file (default: its `[rudder]` table).
    #[arg(long)]
    rudder_variant: Option<String>,
    /// Override a ship value, e.g. `--set propeller.x_p_over_lpp=-0.69` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Integration step (s).
    #[arg(long, default_value_t = 0.5)]
    step_s: f64,
    /// Approach speed (m/s); default: the ship's design speed.
    #[arg(long)]
    speed_mps: Option<f64>,
}

impl ShipArgs {
    fn load(&self) -> anyhow::Result<(Ship, ManoeuvreSetup)> {
        anyhow::ensure!(
            self.step_s.is_finite() && self.step_s > 0.0 && self.step_s <= 5.0,
            "--step-s {}: expected a step in (0, 5] s",
            self.step_s
        );
        let ship = Ship::load(
            &found(&self.ship)?,
            &self.overrides,
            self.rudder_variant.as_deref(),
        )?;
        let mut setup = ManoeuvreSetup::standard(&ship, self.step_s);
        if let Some(speed) = self.speed_mps {
            anyhow::ensure!(
                speed > 0.5 && speed < 20.0,
                "--speed-mps {speed}: expected (0.5, 20) m/s"
            );
            setup.approach_speed_mps = speed;
        }
        Ok((ship, setup))
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    Turning,
    Zigzag,
}

#[derive(Subcommand)]
enum Command {
    /// Run the full loop as real processes over iceoryx2 (the main job).
    Run(supervisor::run::RunOptions),
    /// Every controller on many drawn voyages (paths, sea states, currents,
    /// model mismatch), in parallel; `campaign merge` joins shards.
    Campaign(supervisor::campaign::CampaignArgs),
    /// Check a scenario, write a new one, or write the reference of every key.
    #[command(subcommand)]
    Scenario(scenario_cmd::ScenarioCmd),
    /// Watch a running loop live: track, errors, rudder and latency in the terminal.
    Watch(supervisor::live::WatchArgs),
    /// Draw the figures of one or more trajectory.csv files, overlaid.
    Plot {
        /// `trajectory.csv` files from `run` or `simulate`.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// A name per file for the legends (repeatable; default: folder/file).
        #[arg(long = "label")]
        labels: Vec<String>,
        /// Scenario for the waypoints and the turn zooms.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "out/plot")]
        out: PathBuf,
    },
    /// Run a standard manoeuvre (turning circle or zig-zag) in calm water.
    Manoeuvre {
        #[command(flatten)]
        ship: ShipArgs,
        /// Which manoeuvre.
        #[arg(long)]
        kind: Kind,
        /// Rudder angle (deg).
        #[arg(long, default_value_t = 35.0)]
        rudder_deg: f64,
        /// Check heading for the zig-zag (deg); default: equal to the rudder angle.
        #[arg(long)]
        check_deg: Option<f64>,
        /// Side of the (first) rudder order.
        #[arg(long, value_enum, default_value_t = Side::Starboard)]
        side: Side,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Write a PNG of the track and of heading/rudder against time (default
        /// file: out/manoeuvre/KIND-RUDDER-SIDE.png).
        #[arg(long, value_name = "FILE")]
        plot: Option<Option<PathBuf>>,
        /// Write the time series as CSV (default file: out/manoeuvre/KIND-RUDDER-SIDE.csv;
        /// columns in docs/ship-model.md, "Standard manoeuvres").
        #[arg(long, value_name = "FILE")]
        csv: Option<Option<PathBuf>>,
    },
    /// Fit a first-order Nomoto model to the 10/10 and 20/20 zig-zags.
    IdentifyNomoto {
        #[command(flatten)]
        ship: ShipArgs,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Run the closed loop offline (the same library code as the real-time loop).
    Simulate {
        /// Scenario file.
        #[arg(long, default_value = "scenarios/paper-retuned.toml")]
        scenario: PathBuf,
        /// Which controller(s).
        #[arg(long, value_enum, default_value_t = ControllerChoice::All)]
        controller: ControllerChoice,
        /// Output folder.
        #[arg(long, default_value = "out/simulate")]
        out: PathBuf,
        /// Override a scenario value, e.g. `--set design_model="paper"` (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        overrides: Vec<String>,
    },
    /// FTDO settling time against the initial error (table and PNG).
    FtdoConvergence {
        /// Scenario whose observer gains and control period to use.
        #[arg(long, default_value = "scenarios/paper.toml")]
        scenario: PathBuf,
        /// Settling tolerance on |Delta_hat - Delta| (rad/s).
        #[arg(long, default_value_t = 1e-5)]
        tolerance: f64,
        /// Write the figure here.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Compare the standard manoeuvres with reference free-running tests.
    Validate {
        #[command(flatten)]
        ship: ShipArgs,
        /// Reference results.
        #[arg(
            long,
            default_value = "scenarios/reference/simman2008-marin-kvlcc2.toml"
        )]
        reference: PathBuf,
        /// Print JSON instead of a Markdown table.
        #[arg(long)]
        json: bool,
    },
    /// Manoeuvre indices for the uncertain coefficients (docs/design/ship-model.md).
    Sensitivity {
        #[command(flatten)]
        ship: ShipArgs,
        /// Study definition: variants as lists of overrides.
        #[arg(long, default_value = "scenarios/kvlcc2-sensitivity.toml")]
        study: PathBuf,
        /// Print JSON instead of a Markdown table.
        #[arg(long)]
        json: bool,
    },
}

/// A file named on the command line, found wherever the program is started
/// (`helm_config::shipped`: as given, `$HELMSMAN_HOME`, the checkout, built in).
fn found(path: &Path) -> anyhow::Result<PathBuf> {
    Ok(helm_config::shipped::locate(path)?)
}

/// The command line, every value-taking option of every subcommand accepting a
/// negative number as its value (`--duration-s -5` reaches the range check with
/// its message, instead of clap taking `-5` for an unknown flag).
fn cli_command() -> clap::Command {
    fn negatives_are_values(c: clap::Command) -> clap::Command {
        c.mut_args(|a| {
            if a.get_action().takes_values() && !a.is_positional() {
                a.allow_negative_numbers(true)
            } else {
                a
            }
        })
        .mut_subcommands(negatives_are_values)
    }
    negatives_are_values(<Cli as clap::CommandFactory>::command())
}

fn parse_cli() -> Cli {
    let matches = cli_command().get_matches();
    <Cli as clap::FromArgMatches>::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

#[cfg(test)]
mod cli_tests;

/// Errors are one line of causes, `error: what: why`, never Rust's debug form or
/// a backtrace (`RUST_BACKTRACE` in the environment included): they are for the
/// person at the terminal. Exit code 1 (docs/faults.md, "Exit codes").
fn main() {
    if let Err(e) = dispatch(parse_cli()) {
        eprintln!("supervisor: error: {e:#}");
        std::process::exit(1);
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(opts) => run(opts),
        Command::Campaign(a) => supervisor::campaign::campaign_cmd(&a),
        Command::Scenario(c) => scenario_cmd::scenario_cmd(&c),
        Command::Watch(a) => supervisor::live::watch(&a),
        Command::Plot {
            files,
            labels,
            scenario,
            out,
        } => {
            let scenario = scenario.as_deref().map(found).transpose()?;
            plot::plot_cmd(&files, &labels, scenario.as_deref(), &out)
        }
        Command::Manoeuvre {
            ship,
            kind,
            rudder_deg,
            check_deg,
            side,
            json,
            plot,
            csv,
        } => {
            let m = ManoeuvreArgs {
                kind,
                rudder_deg,
                check_deg,
                side,
                json,
                plot,
                csv,
            };
            manoeuvre_cmd(&ship, &m)
        }
        Command::IdentifyNomoto { ship, json } => identify_nomoto(&ship, json),
        Command::Simulate {
            scenario,
            controller,
            out,
            overrides,
        } => simulate_cmd(&found(&scenario)?, controller, &out, &overrides),
        Command::FtdoConvergence {
            scenario,
            tolerance,
            plot,
        } => ftdo_convergence(&found(&scenario)?, tolerance, plot.as_deref()),
        Command::Validate {
            ship,
            reference,
            json,
        } => validate(&ship, &found(&reference)?, json),
        Command::Sensitivity { ship, study, json } => sensitivity_cmd(&ship, &found(&study)?, json),
    }
}

/// The loop; the exit code says why it stopped (docs/faults.md, "Exit codes").
fn run(mut opts: supervisor::run::RunOptions) -> anyhow::Result<()> {
    opts.scenario = found(&opts.scenario)?;
    opts.status = if std::io::IsTerminal::is_terminal(&std::io::stderr()) {
        supervisor::run::options::StatusStyle::Live
    } else {
        supervisor::run::options::StatusStyle::Plain
    };
    let s = match supervisor::run::run(&opts) {
        Ok(s) => s,
        Err(e) => match e.downcast_ref::<supervisor::run::signals::InterruptedBeforeStart>() {
            Some(i) => {
                eprintln!("supervisor: {i}");
                std::process::exit(supervisor::run::StopReason::Interrupted.exit_code());
            }
            None => return Err(e),
        },
    };
    // The terminal may be gone (SIGHUP): the run's files hold all of this, and a
    // failed print must not turn its exit code into a panic's.
    let say = |text: String| {
        let _ = writeln!(std::io::stdout(), "{text}");
    };
    say(supervisor::run::outputs::table(&s));
    match &s.records_error {
        None => say(format!(
            "wrote {}/summary.json, events.jsonl, trajectory.csv, processes.log, latency/*.hgrm, latency/intervals.hlog, latency.png",
            opts.out.display()
        )),
        Some(e) => say(format!(
            "the run's files in {} are incomplete: {e}",
            opts.out.display()
        )),
    }
    // The track and time-series figures come after the loop has stopped, from the
    // file it wrote: drawing is offline work and never shares the loop's cores.
    match run_figures(&opts) {
        Ok(()) => say(format!(
            "wrote {}/fig06_path.png ... fig12",
            opts.out.display()
        )),
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "supervisor: warning: no figures for this run: {e:#}"
            );
        }
    }
    let code = s.stop_reason.exit_code();
    if code != 0 {
        std::process::exit(code);
    }
    Ok(())
}

fn run_figures(opts: &supervisor::run::RunOptions) -> anyhow::Result<()> {
    let rows = scenario::trajectory::read_csv(&opts.out.join("trajectory.csv"))
        .map_err(anyhow::Error::msg)?;
    anyhow::ensure!(!rows.is_empty(), "trajectory.csv has no rows");
    let scn = Scenario::load_with(&opts.scenario, &opts.overrides)?;
    let label = format!(
        "run ({})",
        opts.controller.map_or(scn.file.controller, |c| c).name()
    );
    plot::draw(&opts.out, &[(label, rows)], Some(&scn))
}

struct ManoeuvreArgs {
    kind: Kind,
    rudder_deg: f64,
    check_deg: Option<f64>,
    side: Side,
    json: bool,
    plot: Option<Option<PathBuf>>,
    csv: Option<Option<PathBuf>>,
}

impl ManoeuvreArgs {
    /// `out/manoeuvre/turning-35-starboard.EXT`: beside the other commands' output,
    /// never in the folder the command happens to be started from.
    fn default_file(&self, ext: &str) -> PathBuf {
        let kind = match self.kind {
            Kind::Turning => "turning",
            Kind::Zigzag => "zigzag",
        };
        let side = format!("{:?}", self.side).to_lowercase();
        PathBuf::from("out/manoeuvre").join(format!("{kind}-{}-{side}.{ext}", self.rudder_deg))
    }

    fn file(&self, choice: &Option<Option<PathBuf>>, ext: &str) -> Option<PathBuf> {
        choice
            .as_ref()
            .map(|f| f.clone().unwrap_or_else(|| self.default_file(ext)))
    }
}

fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}

fn manoeuvre_cmd(ship: &ShipArgs, m: &ManoeuvreArgs) -> anyhow::Result<()> {
    let rudder_deg = m.rudder_deg;
    anyhow::ensure!(
        rudder_deg > 0.0 && rudder_deg <= 35.0,
        "--rudder-deg {rudder_deg}: expected (0, 35]"
    );
    let (ship, setup) = ship.load()?;
    let side = m.side;
    let (text, log, title) = match m.kind {
        Kind::Turning => {
            let r = manoeuvre::turning(&ship, &setup, rudder_deg, side)?;
            let text = if m.json {
                serde_json::to_string_pretty(&r)?
            } else {
                report::turning_table(&r)
            };
            let title = format!("{} - {rudder_deg} deg turn to {side:?}", ship.name);
            (text, r.log, title)
        }
        Kind::Zigzag => {
            let check = m.check_deg.unwrap_or(rudder_deg);
            let r = manoeuvre::zigzag(&ship, &setup, rudder_deg, check, side)?;
            let text = if m.json {
                serde_json::to_string_pretty(&r)?
            } else {
                report::zigzag_table(&r)
            };
            let title = format!(
                "{} - {rudder_deg}/{check} zig-zag, {side:?} first",
                ship.name
            );
            (text, r.log, title)
        }
    };
    println!("{text}");
    if let Some(path) = m.file(&m.csv, "csv") {
        create_parent(&path)?;
        report::write_csv(&path, &log).with_context(|| format!("writing {}", path.display()))?;
        if !m.json {
            println!("time series written to {}", path.display());
        }
    }
    if let Some(path) = m.file(&m.plot, "png") {
        create_parent(&path)?;
        figure::manoeuvre(&path, &title, &log, ship.length_m())
            .with_context(|| format!("writing {}", path.display()))?;
        if !m.json {
            println!("plot written to {}", path.display());
        }
    }
    Ok(())
}

fn identify_nomoto(ship: &ShipArgs, json: bool) -> anyhow::Result<()> {
    let (ship, setup) = ship.load()?;
    let fit = nomoto::identify(&ship, &setup)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&fit)?);
    } else {
        println!("{}", report::nomoto_table(&fit));
    }
    Ok(())
}

fn simulate_cmd(
    scenario: &Path,
    controller: ControllerChoice,
    out: &Path,
    overrides: &[String],
) -> anyhow::Result<()> {
    let scn = Scenario::load_with(scenario, overrides)?;
    for n in &scn.notices {
        eprintln!("supervisor: notice: {n}");
    }
    let kinds = controller.kinds();
    let bar = indicatif::ProgressBar::new(1000 * kinds.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let index: std::collections::HashMap<&str, u64> = kinds
        .iter()
        .enumerate()
        .map(|(i, k)| (k.name(), i as u64))
        .collect();
    let all = simulate::simulate_all(&scn, &kinds, out, |name, f| {
        bar.set_prefix(name.to_string());
        bar.set_position(1000 * index.get(name).copied().unwrap_or(0) + (1000.0 * f) as u64);
    })?;
    bar.finish_and_clear();
    println!("{}", metrics::markdown(&scn, &all));
    // The same measure for every controller: the distance to the planned path.
    if let Ok(t) = std::fs::read_to_string(out.join("path_errors.md")) {
        println!("{t}");
    }
    println!(
        "wrote {}/{{{}}}/trajectory.csv, metrics.json, metrics.md, path_errors.md, fig06..fig12 PNGs",
        out.display(),
        kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(",")
    );
    Ok(())
}

fn ftdo_convergence(scenario: &Path, tolerance: f64, plot: Option<&Path>) -> anyhow::Result<()> {
    let scn = Scenario::load(scenario)?;
    let rows = convergence::settling_table(
        scn.file.observer,
        scn.file.timing.control_period_s,
        tolerance,
    );
    println!("{}", convergence::markdown(&rows, tolerance));
    if let Some(p) = plot {
        convergence::plot(p, &rows).with_context(|| format!("writing {}", p.display()))?;
        println!("plot written to {}", p.display());
    }
    Ok(())
}

fn validate(ship: &ShipArgs, reference: &Path, json: bool) -> anyhow::Result<()> {
    let (ship, setup) = ship.load()?;
    let reference = validation::Reference::load(reference)?;
    let rows = validation::compare(&ship, &setup, &reference)?;
    let imo = imo::judge(&ship, &setup)?;
    let l_over_v_s = ship.length_m() / setup.approach_speed_mps;
    if json {
        let all =
            serde_json::json!({ "comparison": rows, "imo_msc137": imo, "l_over_v_s": l_over_v_s });
        println!("{}", serde_json::to_string_pretty(&all)?);
    } else {
        println!("{}", validation::markdown(&rows));
        println!("{}", imo::markdown(&imo, l_over_v_s));
    }
    Ok(())
}

fn sensitivity_cmd(ship: &ShipArgs, study: &Path, json: bool) -> anyhow::Result<()> {
    let study_def = sensitivity::Study::load(study)?;
    // The base ship, loaded once so that a bad --set or --speed-mps fails before
    // the first variant, naming the command line's value.
    ship.load()?;
    let base = sensitivity::Base {
        ship_path: &found(&ship.ship)?,
        overrides: &ship.overrides,
        rudder_variant: ship.rudder_variant.as_deref(),
        step_s: ship.step_s,
        speed_mps: ship.speed_mps,
    };
    let rows = sensitivity::study(&base, &study_def, |i, n, name| {
        eprintln!("[{i}/{n}] {name}")
    })?;
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!("{}", sensitivity::markdown(&rows));
    }
    Ok(())
}
