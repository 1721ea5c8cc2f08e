//! `supervisor`: the helmsman command line. Offline tools (manoeuvres, Nomoto
//! identification, sensitivity) link the plant library directly.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand, ValueEnum};
use plant_proc::Ship;
use supervisor::manoeuvre::{self, ManoeuvreSetup, Side};
use supervisor::offline::ControllerChoice;
use supervisor::scenario::Scenario;
use supervisor::{metrics, nomoto, offline, plot, report, sensitivity, validation};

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
        let ship = Ship::load(&self.ship, &self.overrides, self.rudder_variant.as_deref())?;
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
        /// Write a PNG of the track and of heading/rudder against time.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Write the time series as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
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
    /// Manoeuvre indices for the uncertain coefficients (spec 1.10 item 5).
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

fn main() -> anyhow::Result<()> {
    match Cli::parse().command {
        Command::Manoeuvre {
            ship,
            kind,
            rudder_deg,
            check_deg,
            side,
            json,
            plot: plot_path,
            csv,
        } => {
            anyhow::ensure!(
                rudder_deg > 0.0 && rudder_deg <= 35.0,
                "--rudder-deg {rudder_deg}: expected (0, 35]"
            );
            let (ship, setup) = ship.load()?;
            let (text, log, title) = match kind {
                Kind::Turning => {
                    let r = manoeuvre::turning(&ship, &setup, rudder_deg, side)?;
                    let text = if json {
                        serde_json::to_string_pretty(&r)?
                    } else {
                        report::turning_table(&r)
                    };
                    (
                        text,
                        r.log,
                        format!("{} - {rudder_deg} deg turn to {side:?}", ship.name),
                    )
                }
                Kind::Zigzag => {
                    let check = check_deg.unwrap_or(rudder_deg);
                    let r = manoeuvre::zigzag(&ship, &setup, rudder_deg, check, side)?;
                    let text = if json {
                        serde_json::to_string_pretty(&r)?
                    } else {
                        report::zigzag_table(&r)
                    };
                    (
                        text,
                        r.log,
                        format!(
                            "{} - {rudder_deg}/{check} zig-zag, {side:?} first",
                            ship.name
                        ),
                    )
                }
            };
            println!("{text}");
            if let Some(path) = csv {
                report::write_csv(&path, &log)
                    .with_context(|| format!("writing {}", path.display()))?;
            }
            if let Some(path) = plot_path {
                plot::manoeuvre(&path, &title, &log, ship.length_m())
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
                if !json {
                    println!("plot written to {}", path.display());
                }
            }
        }
        Command::IdentifyNomoto { ship, json } => {
            let (ship, setup) = ship.load()?;
            let fit = nomoto::identify(&ship, &setup)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&fit)?);
            } else {
                println!("{}", report::nomoto_table(&fit));
            }
        }
        Command::Run(mut opts) => {
            opts.live_status = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let out = opts.out.clone();
            let s = supervisor::run::run(&opts)?;
            println!("{}", supervisor::report::run_table(&s));
            println!("wrote {}/summary.json, events.jsonl, trajectory.csv, latency/*.hgrm, latency/intervals.hlog, latency.png", out.display());
            if !s.completed {
                std::process::exit(1);
            }
        }
        Command::Simulate {
            scenario,
            controller,
            out,
            overrides,
        } => {
            let scn = Scenario::load_with(&scenario, &overrides)?;
            let kinds = controller.kinds();
            let bar = indicatif::ProgressBar::new(1000 * kinds.len() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix:>12} [{bar:40}] {percent:>3}% {elapsed}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            let index: std::collections::HashMap<&str, u64> = kinds
                .iter()
                .enumerate()
                .map(|(i, k)| (k.name(), i as u64))
                .collect();
            let all = offline::simulate_all(&scn, &kinds, &out, |name, f| {
                bar.set_prefix(name.to_string());
                bar.set_position(
                    1000 * index.get(name).copied().unwrap_or(0) + (1000.0 * f) as u64,
                );
            })?;
            bar.finish_and_clear();
            println!("{}", metrics::markdown(&scn, &all));
            println!(
                "wrote {}/{{{}}}/trajectory.csv, metrics.json, metrics.md, fig06..fig12 PNGs",
                out.display(),
                kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join(",")
            );
        }
        Command::FtdoConvergence {
            scenario,
            tolerance,
            plot: plot_path,
        } => {
            let scn = Scenario::load(&scenario)?;
            let rows = supervisor::convergence::run(
                scn.file.observer,
                scn.file.timing.control_period_s,
                tolerance,
            );
            println!("{}", supervisor::convergence::markdown(&rows, tolerance));
            if let Some(p) = plot_path {
                supervisor::convergence::plot(&p, &rows)
                    .map_err(|e| anyhow::anyhow!("writing {}: {e}", p.display()))?;
                println!("plot written to {}", p.display());
            }
        }
        Command::Validate {
            ship,
            reference,
            json,
        } => {
            let (ship, setup) = ship.load()?;
            let reference = validation::Reference::load(&reference)?;
            let rows = validation::compare(&ship, &setup, &reference)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                println!("{}", validation::markdown(&rows));
            }
        }
        Command::Sensitivity { ship, study, json } => {
            let study_def = sensitivity::Study::load(&study)?;
            let rows = sensitivity::run(
                &ship.ship,
                ship.rudder_variant.as_deref(),
                ship.step_s,
                &study_def,
                |i, n, name| {
                    eprintln!("[{i}/{n}] {name}");
                },
            )?;
            if json {
                println!("{}", serde_json::to_string_pretty(&rows)?);
            } else {
                println!("{}", sensitivity::markdown(&rows));
            }
        }
    }
    Ok(())
}
