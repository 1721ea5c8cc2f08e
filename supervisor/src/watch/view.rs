//! The terminal picture of [`Live`]: status, track over the waypoints, and the
//! last five minutes of cross-track error, rudder and loop latency.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::canvas::{Canvas, Line as Segment, Points};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, Paragraph, Wrap};
use ratatui::Frame;

use super::state::{Live, Point, WINDOW_S};

/// Draws the whole screen.
pub fn draw(f: &mut Frame, live: &Live, prefix: &str) {
    let [head, body, foot] = Layout::vertical([
        Constraint::Length(5),
        Constraint::Min(12),
        Constraint::Length(1),
    ])
    .areas(f.area());
    let title = if live.facts.title.is_empty() {
        format!(" helmsman watch - {prefix} ")
    } else {
        format!(" helmsman watch - {} - {prefix} ", live.facts.title)
    };
    let mut text = live.status();
    for extra in [live.pilot_line(), live.link_line.clone()]
        .into_iter()
        .flatten()
    {
        text = format!("{text}\n{extra}");
    }
    f.render_widget(
        Paragraph::new(text)
            .wrap(Wrap { trim: true })
            .block(Block::bordered().title(title)),
        head,
    );
    let [left, right] =
        Layout::horizontal([Constraint::Percentage(40), Constraint::Percentage(60)]).areas(body);
    track(f, live, left);
    let [ey, rudder, latency] = Layout::vertical([Constraint::Ratio(1, 3); 3]).areas(right);
    let series: Vec<Point> = live.series.iter().copied().collect();
    let pick = |g: fn(&Point) -> f64| -> Vec<(f64, f64)> {
        series
            .iter()
            .filter(|p| g(p).is_finite())
            .map(|p| (p.t_s, g(p)))
            .collect()
    };
    chart(
        f,
        ey,
        " cross-track error e_y (m, + starboard of the path) ",
        &[("e_y", Color::Cyan, pick(|p| p.e_y_m))],
    );
    chart(
        f,
        rudder,
        " rudder (deg, + starboard): yellow command, green applied ",
        &[
            ("command", Color::Yellow, pick(|p| p.command_deg)),
            ("applied", Color::Green, pick(|p| p.rudder_deg)),
        ],
    );
    let mut lat = vec![("loop", Color::Magenta, pick(|p| p.latency_us))];
    if live.facts.period_us > 0.0 {
        let (t0, t1) = time_bounds(&series);
        lat.push((
            "period",
            Color::Red,
            vec![(t0, live.facts.period_us), (t1, live.facts.period_us)],
        ));
    }
    chart(
        f,
        latency,
        " loop latency per period (us): magenta measured, red the period ",
        &lat,
    );
    let keys = match (&live.pilot_answer, live.pilot_line().is_some()) {
        (Some(a), _) => {
            format!(" q quit  t track  s standby  h hold heading  [ ] -/+5 deg  a ack all  r accept route   {a}")
        }
        (None, true) => {
            " q quit  t track  s standby  h hold heading  [ ] -/+5 deg  a ack all  r accept route"
                .to_string()
        }
        (None, false) => {
            " q quit   (the loop does not wait for this view: it reads what was published)"
                .to_string()
        }
    };
    f.render_widget(Line::from(keys), foot);
}

/// The screen as text, `width` x `height`, as a terminal of that size shows it.
pub fn snapshot(live: &Live, prefix: &str, width: u16, height: u16) -> std::io::Result<String> {
    let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(width, height))?;
    term.draw(|f| draw(f, live, prefix))?;
    let buffer = term.backend().buffer();
    let cells: Vec<&str> = buffer.content().iter().map(|c| c.symbol()).collect();
    Ok(cells
        .chunks(usize::from(width))
        .map(|row| row.concat().trim_end().to_string() + "\n")
        .collect())
}

fn time_bounds(series: &[Point]) -> (f64, f64) {
    let t1 = series.last().map_or(WINDOW_S, |p| p.t_s);
    ((t1 - WINDOW_S).max(0.0), t1.max(1.0))
}

/// A line of a chart: its name, colour and (time, value) points.
type Series<'a> = (&'a str, Color, Vec<(f64, f64)>);

fn chart(f: &mut Frame, area: Rect, title: &str, lines: &[Series]) {
    let values = lines.iter().flat_map(|(_, _, d)| d.iter().map(|p| p.1));
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        let pad = 0.05 * (hi - lo);
        // A quantity that cannot be negative gets no negative axis.
        let floor = if lo >= 0.0 { 0.0 } else { f64::NEG_INFINITY };
        ((lo - pad).max(floor), hi + pad)
    } else if lo.is_finite() {
        (lo - 1.0, lo + 1.0)
    } else {
        (-1.0, 1.0)
    };
    let t: Vec<(f64, f64)> = lines.first().map(|l| l.2.clone()).unwrap_or_default();
    let (t0, t1) = match (t.first(), t.last()) {
        (Some(a), Some(b)) if b.0 > a.0 => (a.0, b.0),
        _ => (0.0, 1.0),
    };
    let sets: Vec<Dataset> = lines
        .iter()
        .map(|(name, colour, data)| {
            Dataset::default()
                .name(*name)
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::default().fg(*colour))
                .data(data)
        })
        .collect();
    let label = |v: f64| format!("{v:.0}");
    // Colours are named in the title: a legend box would cover the newest data.
    let chart = Chart::new(sets)
        .legend_position(None)
        .block(Block::bordered().title(title.to_string()))
        .x_axis(Axis::default().bounds([t0, t1]).labels([
            label(t0),
            "ship time (s)".to_string(),
            label(t1),
        ]))
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([format!("{lo:.1}"), format!("{hi:.1}")]),
        );
    f.render_widget(chart, area);
}

/// The track in metres, East to the right and North up, at one scale on both
/// axes (a braille dot is as wide as it is tall).
fn track(f: &mut Frame, live: &Live, area: Rect) {
    let points: Vec<(f64, f64)> = live.track.iter().copied().collect();
    let wps = &live.facts.waypoints;
    let xs = points.iter().map(|p| p.0).chain(wps.iter().map(|w| w[1]));
    let ys = points.iter().map(|p| p.1).chain(wps.iter().map(|w| w[0]));
    let (e0, e1) = extent(xs);
    let (n0, n1) = extent(ys);
    let w = f64::from(area.width.saturating_sub(2).max(1)) * 2.0;
    let h = f64::from(area.height.saturating_sub(2).max(1)) * 4.0;
    let scale = ((e1 - e0) / w).max((n1 - n0) / h).max(1e-3) * 1.05;
    let (ce, cn) = (0.5 * (e0 + e1), 0.5 * (n0 + n1));
    let canvas = Canvas::default()
        .block(Block::bordered().title(" track (North up, East right; white: path) "))
        .marker(Marker::Braille)
        .x_bounds([ce - 0.5 * scale * w, ce + 0.5 * scale * w])
        .y_bounds([cn - 0.5 * scale * h, cn + 0.5 * scale * h])
        .paint(move |ctx| {
            for leg in wps.windows(2) {
                ctx.draw(&Segment {
                    x1: leg[0][1],
                    y1: leg[0][0],
                    x2: leg[1][1],
                    y2: leg[1][0],
                    color: Color::White,
                });
            }
            ctx.draw(&Points {
                coords: &points,
                color: Color::Cyan,
            });
            if let Some(last) = points.last() {
                ctx.print(last.0, last.1, Line::from("o"));
            }
        });
    f.render_widget(canvas, area);
}

fn extent(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo.is_finite() {
        (lo, hi)
    } else {
        (-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::watch::state::RunFacts;
    use ipc_types::{RudderCommand, ShipState};

    #[test]
    fn the_screen_shows_the_status_the_panels_and_the_track() {
        let facts = RunFacts {
            title: "paper-retuned (afsmc-ftdo)".into(),
            waypoints: vec![[0.0, 0.0], [1500.0, 500.0], [3000.0, 2000.0]],
            duration_s: 1500.0,
            period_us: 2000.0,
        };
        let mut live = Live::new(facts);
        for k in 0..50u64 {
            let t = k as f64 * 0.1;
            live.on_state(ShipState {
                sequence: k,
                t_s: t,
                x_m: 30.0 * t,
                y_m: 10.0 * t,
                command_latency_ns: 150_000,
                ..ShipState::default()
            });
            live.on_command(RudderCommand {
                state_sequence: k,
                e_y_m: -3.0,
                ..RudderCommand::default()
            });
        }
        let screen = snapshot(&live, "hm1x000000000001_", 120, 40).expect("draw");
        assert_eq!(screen.lines().count(), 40);
        for text in [
            "helmsman watch - paper-retuned (afsmc-ftdo) - hm1x000000000001_",
            "t 4.9 s / 1500 s",
            "e_y -3.0 m",
            "p99 150",
            "cross-track error e_y",
            "rudder (deg, + starboard)",
            "loop latency per period",
            "track (North up",
        ] {
            assert!(screen.contains(text), "missing {text:?} in\n{screen}");
        }
        // Braille dots were drawn: the track and the lines.
        assert!(screen
            .chars()
            .any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)));
    }
}
