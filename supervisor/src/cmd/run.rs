//! `supervisor run`: the loop (`supervisor::run`), then its summary on the
//! terminal and its figures, drawn from the files it wrote once it has stopped.

use std::io::Write;

use scenario::Scenario;

/// The loop; the exit code says why it stopped (docs/faults.md, "Exit codes").
pub(crate) fn run(mut opts: supervisor::run::RunOptions) -> anyhow::Result<()> {
    opts.scenario = super::found(&opts.scenario)?;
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
    super::plot::draw(&opts.out, &[(label, rows)], Some(&scn))
}
