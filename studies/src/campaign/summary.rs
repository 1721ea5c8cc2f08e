//! Per controller: the median and the 95th percentile of each metric over the
//! campaign, how often it is the best on a draw, and the draws it lost.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use helm_report::Table;
use serde::Serialize;

use crate::campaign::RunRow;

/// How to read one metric from a row.
pub type Metric = fn(&RunRow) -> f64;

/// The metrics summarised, with how to read them from a row (lower is better
/// for every one).
pub const METRICS: [(&str, Metric); 7] = [
    // A turn never reached is no better than the worst: it counts as infinite.
    ("max_near_turns_m", |r| {
        r.measured.max_near_turns_m.unwrap_or(f64::INFINITY)
    }),
    ("mean_second_halves_m", |r| r.measured.mean_second_halves_m),
    ("rms_path_error_m", |r| r.measured.rms_path_error_m),
    ("max_path_error_m", |r| r.measured.max_path_error_m),
    ("rudder_total_variation_deg", |r| {
        r.measured.rudder_total_variation_deg
    }),
    ("time_saturated_s", |r| r.measured.time_saturated_s),
    ("time_to_last_waypoint_s", |r| {
        r.measured.time_to_last_waypoint_s.unwrap_or(f64::INFINITY)
    }),
];

/// One metric of one controller.
#[derive(Debug, Clone, Serialize)]
pub struct Spread {
    /// Median (NaN values left out).
    pub median: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Draws on which this controller was the best (ties count for each).
    pub wins: usize,
}

/// One controller over the campaign.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerSummary {
    /// Its name.
    pub controller: String,
    /// Runs.
    pub runs: usize,
    /// By metric.
    pub metrics: BTreeMap<String, Spread>,
    /// The draws it lost (run indices).
    pub lost_runs: Vec<u64>,
}

/// The summary of a campaign.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Seed.
    pub seed: u64,
    /// Draws.
    pub draws: usize,
    /// Per controller, in the campaign's order.
    pub controllers: Vec<ControllerSummary>,
    /// Where the turns are arcs: the draws whose track fails the route check,
    /// and the summary over the others.
    pub route_check: Option<RouteCheckSummary>,
}

/// The campaign split by the route check.
#[derive(Debug, Clone, Serialize)]
pub struct RouteCheckSummary {
    /// The draws with a turn that needs more rudder than the check allows.
    pub failing_draws: Vec<u64>,
    /// The summary over the draws that pass.
    pub passing: Box<Summary>,
}

/// The `q` quantile (0..=1) of `xs` by the nearest rank, NaN left out.
pub fn quantile(xs: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Whether `controller` sailed through the sensors.
fn sensed(controller: &str) -> bool {
    controller.ends_with(crate::campaign::sensed::SENSED)
}

/// Summarises `rows` (as [`super::output::merge`] orders them), and, where
/// they were route-checked, the draws that pass apart.
pub fn summarise(seed: u64, rows: &[RunRow]) -> Summary {
    let mut s = summarise_all(seed, rows);
    if rows.iter().any(|r| r.route_check.is_some()) {
        let passes = |r: &RunRow| r.route_check.is_none_or(|v| v.passed);
        let mut failing_draws: Vec<u64> = rows
            .iter()
            .filter(|r| !passes(r))
            .map(|r| r.draw.index)
            .collect();
        failing_draws.dedup();
        let kept: Vec<RunRow> = rows.iter().filter(|r| passes(r)).cloned().collect();
        s.route_check = Some(RouteCheckSummary {
            failing_draws,
            passing: Box::new(summarise_all(seed, &kept)),
        });
    }
    s
}

fn summarise_all(seed: u64, rows: &[RunRow]) -> Summary {
    let names = crate::campaign::controllers_of(rows);
    let mut by_run: BTreeMap<u64, Vec<&RunRow>> = BTreeMap::new();
    for r in rows {
        by_run.entry(r.draw.index).or_default().push(r);
    }
    let controllers = names
        .iter()
        .map(|name| {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| r.controller == *name).collect();
            let metrics = METRICS
                .iter()
                .map(|(key, get)| {
                    let values: Vec<f64> = mine.iter().map(|r| get(r)).collect();
                    let wins = by_run
                        .values()
                        .filter(|run| {
                            // Among the controllers that saw the ship the same way.
                            let best = run
                                .iter()
                                .filter(|r| sensed(&r.controller) == sensed(name))
                                .map(|r| get(r))
                                .filter(|x| !x.is_nan())
                                .fold(f64::INFINITY, f64::min);
                            run.iter().any(|r| r.controller == *name && get(r) == best)
                        })
                        .count();
                    let spread = Spread {
                        median: quantile(&values, 0.5),
                        p95: quantile(&values, 0.95),
                        wins,
                    };
                    (key.to_string(), spread)
                })
                .collect();
            ControllerSummary {
                controller: name.clone(),
                runs: mine.len(),
                metrics,
                lost_runs: mine
                    .iter()
                    .filter(|r| r.measured.lost)
                    .map(|r| r.draw.index)
                    .collect(),
            }
        })
        .collect();
    Summary {
        seed,
        draws: by_run.len(),
        controllers,
        route_check: None,
    }
}

/// A median or percentile: infinite is a ship that never got there (the last
/// waypoint never passed, no turn reached, the voyage lost).
fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1}")
    } else {
        "never".into()
    }
}

/// The summary as Markdown: one table of medians and 95th percentiles, one of
/// wins, and the lost draws.
pub fn markdown(s: &Summary) -> String {
    let mut out = format!(
        "# Campaign: {} draws, seed {}\n\nMedian / 95th percentile per controller (lower is better; \"never\": more than half, or more than 5 %, of the ships never got there):\n\n",
        s.draws, s.seed
    );
    let (spread, wins) = tables(s);
    out.push_str(&spread.markdown());
    out.push_str(
        if s.controllers.iter().any(|c| sensed(&c.controller)) {
            "\nDraws on which each controller is the best, among those that saw the ship the same way, exact or through the sensors (ties count for each):\n\n"
        } else {
            "\nDraws on which each controller is the best (ties count for each):\n\n"
        },
    );
    out.push_str(&wins.markdown());
    out.push_str("\nLost (ended further than the judge's lost distance from the path):\n\n");
    for c in &s.controllers {
        let _ = writeln!(
            out,
            "- {}: {} of {} {:?}",
            c.controller,
            c.lost_runs.len(),
            c.runs,
            c.lost_runs
        );
    }
    if let Some(rc) = &s.route_check {
        route_check_markdown(&mut out, rc);
    }
    out
}

/// [`markdown`], and where the draws were route-checked, the deviation near
/// the turns by how much rudder the tightest turn needs.
pub fn markdown_with_rows(s: &Summary, rows: &[RunRow]) -> String {
    let mut out = markdown(s);
    if s.route_check.is_some() {
        by_share_markdown(&mut out, rows);
    }
    out
}

/// The medians and 95th percentiles, and the wins.
fn tables(s: &Summary) -> (Table, Table) {
    let mut head = vec!["metric".to_string()];
    head.extend(s.controllers.iter().map(|c| c.controller.clone()));
    let mut spread = Table::new(head.clone());
    let mut wins = Table::new(head);
    for (key, _) in METRICS {
        let mut a = vec![key.to_string()];
        let mut b = vec![key.to_string()];
        for c in &s.controllers {
            let m = &c.metrics[key];
            a.push(format!("{} / {}", cell(m.median), cell(m.p95)));
            b.push(m.wins.to_string());
        }
        spread.row(a);
        wins.row(b);
    }
    (spread, wins)
}

fn route_check_markdown(out: &mut String, rc: &RouteCheckSummary) {
    let shown: Vec<u64> = rc.failing_draws.iter().copied().take(40).collect();
    let more = rc.failing_draws.len() - shown.len();
    let _ = write!(
        out,
        "\n## The draws that pass the route check\n\n{} draws have a turn that fails the route check (its radius cut to fit between short legs, it needs more of the rudder limit as the ship is eased onto it than `guidance.turns.route_check_rudder_share` allows; a route offered live with such a turn is refused): {shown:?}{}. Over the {} draws that pass:\n\n",
        rc.failing_draws.len(),
        if more > 0 { format!(" and {more} more") } else { String::new() },
        rc.passing.draws
    );
    out.push_str(&tables(&rc.passing).0.markdown());
}

/// The share of the rudder limit the tightest turn needs, in bins (upper
/// bounds; the last is open).
const SHARE_BINS: [f64; 5] = [0.7, 0.8, 0.9, 1.0, f64::INFINITY];

/// Each controller's `max_near_turns_m` (median / 95th percentile) by the
/// share the draw's tightest turn needs: where the route check's line falls.
fn by_share_markdown(out: &mut String, rows: &[RunRow]) {
    let names = crate::campaign::controllers_of(rows);
    let mut head = vec!["tightest turn needs".to_string(), "draws".to_string()];
    head.extend(names.iter().cloned());
    let mut t = Table::new(head);
    let mut lo = 0.0;
    for hi in SHARE_BINS {
        let inside = |r: &&RunRow| {
            r.route_check
                .is_some_and(|v| v.rudder_share > lo && v.rudder_share <= hi)
        };
        let mine: Vec<&RunRow> = rows.iter().filter(inside).collect();
        let mut row = vec![
            if hi.is_finite() {
                format!("{lo:.1}-{hi:.1} of the limit")
            } else {
                format!("over {lo:.1}")
            },
            mine.iter()
                .filter(|r| r.controller == names[0])
                .count()
                .to_string(),
        ];
        for n in &names {
            let v: Vec<f64> = mine
                .iter()
                .filter(|r| r.controller == *n)
                .map(|r| METRICS[0].1(r))
                .collect();
            row.push(format!(
                "{} / {}",
                cell(quantile(&v, 0.5)),
                cell(quantile(&v, 0.95))
            ));
        }
        t.row(row);
        lo = hi;
    }
    out.push_str("\nmax_near_turns_m (median / 95th percentile) by the share of the rudder limit the draw's tightest turn needs on the design model as the ship is eased onto it:\n\n");
    out.push_str(&t.markdown());
}
