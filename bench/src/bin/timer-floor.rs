//! `timer-floor`: the wake-up lateness of an absolute-deadline periodic thread,
//! the operating system's own floor under the loop (cyclictest's measurement),
//! with cyclictest's figure from the same invocation where it is installed.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::path::PathBuf;
use std::time::Duration;

use bench::harness::{report, Series};
use bench::load::Load;
use bench::rt::RtArgs;
use clap::Parser;

#[derive(Parser)]
#[command(
    about = "wake-up lateness of an absolute-deadline periodic thread (cyclictest's measurement)"
)]
struct Args {
    /// Period (us).
    #[arg(long, default_value_t = 1000)]
    period_us: u64,
    /// How long to measure (s).
    #[arg(long, default_value_t = 60.0)]
    duration_s: f64,
    /// A short smoke run (3 s, no cyclictest): checks that it works, not the numbers.
    #[arg(long)]
    quick: bool,
    /// A CPU load on every core while measuring.
    #[arg(long)]
    load: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench/timer-floor")]
    out: PathBuf,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
    #[command(flatten)]
    rt: RtArgs,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    let page = bench::harness::page("timer-floor", a.write_docs.as_deref(), &machine);
    anyhow::ensure!(
        (10..=1_000_000).contains(&a.period_us),
        "--period-us {}: expected 10 to 1000000",
        a.period_us
    );
    anyhow::ensure!(
        a.duration_s > 0.0 && a.duration_s <= 86_400.0,
        "--duration-s {}: expected (0, 86400]",
        a.duration_s
    );
    let period = Duration::from_micros(a.period_us);
    let duration = Duration::from_secs_f64(if a.quick { 3.0 } else { a.duration_s });
    let load = a.load.then(Load::start);
    eprintln!(
        "timer-floor: {} us period for {:.0} s",
        a.period_us,
        duration.as_secs_f64()
    );
    let (sleep, timerfd) = bench::timer::measure_both(period, duration, a.rt);
    let mut series = vec![
        Series {
            name: "clock_nanosleep".into(),
            histogram: Some(sleep),
            note: Some("half the time, in alternating slices of about 1 s".into()),
        },
        Series {
            name: "timerfd".into(),
            histogram: Some(timerfd),
            note: Some("periodic absolute timerfd, the other half".into()),
        },
    ];
    if !a.quick {
        eprintln!("timer-floor: cyclictest, same period and duration");
        let (histogram, note) = match bench::timer::cyclictest(period, duration, a.rt) {
            Ok(h) => (Some(h), Some("cyclictest -h, 1 us buckets".to_string())),
            Err(why) => (None, Some(why)),
        };
        series.push(Series {
            name: "cyclictest".into(),
            histogram,
            note,
        });
    }
    let conditions = serde_json::json!({
        "period_us": a.period_us,
        "duration_s": duration.as_secs_f64(),
        "quick": a.quick,
        "load": load.as_ref().map(|l| l.kind),
        "realtime": a.rt,
    });
    drop(load);
    let title = "timer-floor: wake-up lateness";
    let table = report(&a.out, title, &conditions, &series, machine)?;
    match page {
        Some(p) => Ok(p.write(title, &bench::harness::page_body(&conditions, &table))?),
        None => Ok(()),
    }
}
