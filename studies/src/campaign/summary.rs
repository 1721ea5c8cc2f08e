//! Per controller: the median and the 95th percentile of each metric over the
//! campaign, how often it is the best on a draw, and the draws it lost.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use helm_report::Table;
use serde::Serialize;

use crate::campaign::rows::{self, Rows};
use crate::campaign::{select, RunRow};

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

/// What one pass gathers of a set of draws (all, or those that pass the
/// route check): per controller, in the order they first appear.
#[derive(Default)]
struct Tally {
    names: Vec<String>,
    runs: Vec<usize>,
    lost: Vec<Vec<u64>>,
    wins: Vec<[usize; METRICS.len()]>,
    draws: usize,
}

impl Tally {
    fn index(&mut self, name: &str) -> usize {
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return i;
        }
        self.names.push(name.to_string());
        self.runs.push(0);
        self.lost.push(Vec::new());
        self.wins.push([0; METRICS.len()]);
        self.names.len() - 1
    }

    /// One draw's rows.
    fn draw(&mut self, run: &[&RunRow]) {
        if run.is_empty() {
            return;
        }
        self.draws += 1;
        let at: Vec<usize> = run.iter().map(|r| self.index(&r.controller)).collect();
        for (r, &i) in run.iter().zip(&at) {
            self.runs[i] += 1;
            if r.measured.lost {
                self.lost[i].push(r.draw.index);
            }
        }
        for (m, (_, get)) in METRICS.iter().enumerate() {
            // Among the controllers that saw the ship the same way.
            let best = |seen: bool| {
                run.iter()
                    .filter(|r| sensed(&r.controller) == seen)
                    .map(|r| get(r))
                    .filter(|x| !x.is_nan())
                    .fold(f64::INFINITY, f64::min)
            };
            let (exact, through) = (best(false), best(true));
            let mut won = vec![false; self.names.len()];
            for (r, &i) in run.iter().zip(&at) {
                let b = if sensed(&r.controller) {
                    through
                } else {
                    exact
                };
                won[i] |= get(r) == b;
            }
            for (i, w) in won.into_iter().enumerate() {
                self.wins[i][m] += usize::from(w);
            }
        }
    }

    /// The summary, given the median and 95th percentile of each of its
    /// controllers' metrics (in `spreads`, controller by controller).
    fn summary(self, seed: u64, spreads: &[f64]) -> Summary {
        let controllers = self
            .names
            .into_iter()
            .enumerate()
            .map(|(i, controller)| ControllerSummary {
                controller,
                runs: self.runs[i],
                metrics: METRICS
                    .iter()
                    .enumerate()
                    .map(|(m, (key, _))| {
                        let at = 2 * (i * METRICS.len() + m);
                        let spread = Spread {
                            median: spreads[at],
                            p95: spreads[at + 1],
                            wins: self.wins[i][m],
                        };
                        (key.to_string(), spread)
                    })
                    .collect(),
                lost_runs: self.lost[i].clone(),
            })
            .collect();
        Summary {
            seed,
            draws: self.draws,
            controllers,
            route_check: None,
        }
    }
}

/// Whether `r` passes the route check (or was not checked).
fn passes(r: &RunRow) -> bool {
    r.route_check.is_none_or(|v| v.passed)
}

/// Where draws were route-checked: the tally of those that pass, and the
/// failing draws.
type Checked = Option<(Tally, Vec<u64>)>;

/// The tallies of one pass: all draws, and the route check's split.
fn tally(rows: &dyn Rows) -> anyhow::Result<(Tally, Checked)> {
    let (mut all, mut pass, mut failing) = (Tally::default(), Tally::default(), Vec::new());
    let mut checked = false;
    let mut run: Vec<RunRow> = Vec::new();
    let flush = |run: &mut Vec<RunRow>, all: &mut Tally, pass: &mut Tally| {
        all.draw(&run.iter().collect::<Vec<_>>());
        pass.draw(&run.iter().filter(|r| passes(r)).collect::<Vec<_>>());
        run.clear();
    };
    rows.each(&mut |r| {
        if run.first().is_some_and(|f| f.draw.index != r.draw.index) {
            flush(&mut run, &mut all, &mut pass);
        }
        checked |= r.route_check.is_some();
        if !passes(r) && failing.last() != Some(&r.draw.index) {
            failing.push(r.draw.index);
        }
        run.push(r.clone());
        Ok(())
    })?;
    flush(&mut run, &mut all, &mut pass);
    Ok((all, checked.then_some((pass, failing))))
}

/// Summarises `rows` (in the campaign's order, as [`super::rows::merge_files`]
/// writes them), and, where they were route-checked, the draws that pass
/// apart. Two passes and the selection's: memory independent of the rows.
pub fn summarise(seed: u64, rows: &dyn Rows) -> anyhow::Result<Summary> {
    let (all, checked) = tally(rows)?;
    let per = |t: &Tally| t.names.len() * METRICS.len();
    let split = per(&all);
    let groups = split + checked.as_ref().map_or(0, |(p, _)| per(p));
    let queries: Vec<(usize, f64)> = (0..groups).flat_map(|g| [(g, 0.5), (g, 0.95)]).collect();
    let pass_names = checked.as_ref().map(|(p, _)| p.names.clone());
    let values = |r: &RunRow, emit: &mut dyn FnMut(usize, f64)| {
        let of = |names: &[String]| names.iter().position(|n| *n == r.controller);
        if let Some(c) = of(&all.names) {
            for (m, (_, get)) in METRICS.iter().enumerate() {
                emit(c * METRICS.len() + m, get(r));
            }
        }
        if let Some(c) = pass_names.as_deref().filter(|_| passes(r)).and_then(of) {
            for (m, (_, get)) in METRICS.iter().enumerate() {
                emit(split + c * METRICS.len() + m, get(r));
            }
        }
    };
    let q = select::quantiles(rows, groups, &queries, &values)?;
    let mut s = all.summary(seed, &q[..2 * split]);
    if let Some((pass, failing_draws)) = checked {
        s.route_check = Some(RouteCheckSummary {
            failing_draws,
            passing: Box::new(pass.summary(seed, &q[2 * split..])),
        });
    }
    Ok(s)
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
pub fn markdown_with_rows(s: &Summary, rows: &dyn Rows) -> anyhow::Result<String> {
    let mut out = markdown(s);
    if s.route_check.is_some() {
        by_share_markdown(&mut out, rows)?;
    }
    Ok(out)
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
fn by_share_markdown(out: &mut String, rows: &dyn Rows) -> anyhow::Result<()> {
    let names = rows::controllers(rows)?;
    let bin = |r: &RunRow| {
        let share = r.route_check?.rudder_share;
        let mut lo = 0.0;
        for (b, hi) in SHARE_BINS.iter().enumerate() {
            if share > lo && share <= *hi {
                return Some(b);
            }
            lo = *hi;
        }
        None
    };
    let mut draws = [0usize; SHARE_BINS.len()];
    rows.each(&mut |r| {
        if let Some(b) = bin(r).filter(|_| names.first() == Some(&r.controller)) {
            draws[b] += 1;
        }
        Ok(())
    })?;
    let groups = SHARE_BINS.len() * names.len();
    let queries: Vec<(usize, f64)> = (0..groups).flat_map(|g| [(g, 0.5), (g, 0.95)]).collect();
    let values = |r: &RunRow, emit: &mut dyn FnMut(usize, f64)| {
        if let (Some(b), Some(c)) = (bin(r), names.iter().position(|n| *n == r.controller)) {
            emit(b * names.len() + c, METRICS[0].1(r));
        }
    };
    let q = select::quantiles(rows, groups, &queries, &values)?;
    let mut head = vec!["tightest turn needs".to_string(), "draws".to_string()];
    head.extend(names.iter().cloned());
    let mut t = Table::new(head);
    let mut lo = 0.0;
    for (b, hi) in SHARE_BINS.into_iter().enumerate() {
        let mut row = vec![
            if hi.is_finite() {
                format!("{lo:.1}-{hi:.1} of the limit")
            } else {
                format!("over {lo:.1}")
            },
            draws[b].to_string(),
        ];
        for c in 0..names.len() {
            let at = 2 * (b * names.len() + c);
            row.push(format!("{} / {}", cell(q[at]), cell(q[at + 1])));
        }
        t.row(row);
        lo = hi;
    }
    out.push_str("\nmax_near_turns_m (median / 95th percentile) by the share of the rudder limit the draw's tightest turn needs on the design model as the ship is eased onto it:\n\n");
    out.push_str(&t.markdown());
    Ok(())
}
