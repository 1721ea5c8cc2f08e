//! `supervisor watch --web ADDR`: the view's picture as a small web page, for
//! a shore office that would rather open a browser than a terminal. The view
//! (local taps or a remote ship's telemetry) publishes a JSON snapshot of what
//! it knows after each of its frames; a thread answers `GET /` with the page
//! (one self-contained HTML file) and `GET /live.json` with the newest
//! snapshot, which the page polls twice a second. Read-only: commands still
//! go through `supervisor pilot` with the ship's access key.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde_json::{json, Value};

use super::state::Live;
use super::Feed;

/// The page, served as it is.
const PAGE: &str = include_str!("web.html");

/// Track and time-series points a snapshot carries at most (the page draws
/// them on canvases of 600 pixels).
const TRACK_POINTS: usize = 2000;
const SERIES_POINTS: usize = 600;

/// How long the page is still served after the view has ended, so that a
/// browser polling twice a second is told the run ended.
const LINGER: Duration = Duration::from_millis(1500);

/// Every `k`-th of `n` items so that at most `most` remain, the last kept.
fn every(n: usize, most: usize) -> impl Fn(usize) -> bool {
    let k = n.div_ceil(most.max(1)).max(1);
    move |i| (n - 1 - i).is_multiple_of(k)
}

/// What the page shows: pure, from the view's model.
pub fn snapshot(live: &Live, ship: &str, ended: bool, silent_s: Option<f64>) -> Value {
    let keep = every(live.track.len(), TRACK_POINTS);
    let track: Vec<[f64; 2]> = (live.track.iter().enumerate())
        .filter(|(i, _)| keep(*i))
        .map(|(_, (e, n))| [*e, *n])
        .collect();
    let keep = every(live.series.len(), SERIES_POINTS);
    let series: Vec<_> = (live.series.iter().enumerate())
        .filter(|(i, _)| keep(*i))
        .map(|(_, p)| p)
        .collect();
    let column =
        |f: fn(&super::state::Point) -> f64| series.iter().map(|p| f(p)).collect::<Vec<_>>();
    let state = live.state.map(|s| {
        json!({
            "t_s": s.t_s, "north_m": s.x_m, "east_m": s.y_m,
            "heading_deg": s.heading_rad.to_degrees().rem_euclid(360.0),
            "speed_mps": s.u_ground_mps.hypot(s.v_ground_mps),
            "yaw_rate_dps": s.r_radps.to_degrees(),
            "rudder_deg": s.rudder_rad.to_degrees(),
            "deadline_misses": s.deadline_misses,
            "refused_commands": s.refused_commands,
        })
    });
    let command = live.command.map(|c| {
        json!({
            "rudder_deg": c.command_rad.to_degrees(),
            "e_y_m": c.e_y_m,
            "mode": super::pilot::mode_words(&c),
            "alarms": super::pilot::alarm_lines(&c),
            "route_offered": c.route_offered,
        })
    });
    json!({
        "title": live.facts.title,
        "ship": ship,
        "ended": ended,
        "silent_s": silent_s,
        "states": live.states,
        "duration_s": live.facts.duration_s,
        "waypoints_north_east_m": live.facts.waypoints,
        "track_east_north_m": track,
        "state": state,
        "command": command,
        "series": {
            "t_s": column(|p| p.t_s),
            "e_y_m": column(|p| p.e_y_m),
            "command_deg": column(|p| p.command_deg),
            "rudder_deg": column(|p| p.rudder_deg),
        },
        "status": live.status(),
        "pilot": live.pilot_line(),
        "link": live.link_line,
    })
}

/// The page's server: the newest snapshot, shared with its thread.
pub struct Web {
    newest: Arc<Mutex<Arc<String>>>,
    ended: Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Web {
    /// Listens on `addr` (refused, naming it, if it cannot).
    pub fn serve(addr: SocketAddr) -> anyhow::Result<Web> {
        let server = tiny_http::Server::http(addr)
            .map_err(|e| anyhow::anyhow!("--web {addr}: cannot listen there: {e}"))?;
        let newest = Arc::new(Mutex::new(Arc::new("{}".to_string())));
        let ended = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (shared, over) = (newest.clone(), ended.clone());
        let thread = std::thread::Builder::new()
            .name("web".into())
            .spawn(move || answer_all(&server, &shared, &over))
            .context("starting the web page's thread")?;
        Ok(Web {
            newest,
            ended,
            thread: Some(thread),
        })
    }

    fn publish(&self, v: &Value) {
        let text = Arc::new(v.to_string());
        if let Ok(mut n) = self.newest.lock() {
            *n = text;
        }
    }
}

impl Drop for Web {
    fn drop(&mut self) {
        self.ended.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn answer_all(
    server: &tiny_http::Server,
    newest: &Mutex<Arc<String>>,
    ended: &std::sync::atomic::AtomicBool,
) {
    let mut ended_at: Option<Instant> = None;
    loop {
        if ended.load(std::sync::atomic::Ordering::Relaxed) {
            let at = *ended_at.get_or_insert_with(Instant::now);
            if at.elapsed() > LINGER {
                return;
            }
        }
        let Ok(Some(req)) = server.recv_timeout(Duration::from_millis(100)) else {
            continue;
        };
        let (body, kind, code) = match (req.method(), req.url()) {
            (tiny_http::Method::Get, "/" | "/index.html") => {
                (PAGE.to_string(), "text/html; charset=utf-8", 200)
            }
            (tiny_http::Method::Get, "/live.json") => {
                let text = newest.lock().map(|n| n.to_string()).unwrap_or_default();
                (text, "application/json", 200)
            }
            _ => ("not here: try /\n".to_string(), "text/plain", 404),
        };
        let mut resp = tiny_http::Response::from_string(body).with_status_code(code);
        for (k, v) in [("Content-Type", kind), ("Cache-Control", "no-store")] {
            if let Ok(h) = tiny_http::Header::from_bytes(k, v) {
                resp.add_header(h);
            }
        }
        // A browser gone mid-answer is its own business.
        let _ = req.respond(resp);
    }
}

/// A feed that also publishes the page's snapshot after each take.
pub struct WebFeed<'a> {
    /// The view's own feed.
    pub inner: &'a mut dyn Feed,
    /// The server.
    pub web: &'a Web,
    /// The ship's name (or the run's prefix) on the page.
    pub ship: String,
    last: (u64, Instant),
    ended: bool,
}

impl<'a> WebFeed<'a> {
    /// `inner` with `web` beside it.
    pub fn new(inner: &'a mut dyn Feed, web: &'a Web, ship: String) -> WebFeed<'a> {
        WebFeed {
            inner,
            web,
            ship,
            last: (0, Instant::now()),
            ended: false,
        }
    }

    fn publish(&mut self, live: &Live) {
        if live.states != self.last.0 {
            self.last = (live.states, Instant::now());
        }
        let silent = (live.states > 0).then(|| self.last.1.elapsed().as_secs_f64());
        let ship = self.inner.source().unwrap_or_else(|| self.ship.clone());
        self.web.publish(&snapshot(live, &ship, self.ended, silent));
    }
}

impl Feed for WebFeed<'_> {
    fn take(&mut self, live: &mut Live) -> Vec<String> {
        let notes = self.inner.take(live);
        self.publish(live);
        notes
    }

    fn over(&mut self, live: &Live) -> bool {
        let over = self.inner.over(live);
        if over && !self.ended {
            // Told once, and kept for the view's last take after it.
            self.ended = true;
            self.publish(live);
        }
        over
    }

    fn source(&self) -> Option<String> {
        self.inner.source()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)]
    use super::*;

    #[test]
    fn a_long_track_is_thinned_to_the_page_and_keeps_its_newest_point() {
        let keep = every(10_000, 2000);
        let kept: Vec<usize> = (0..10_000).filter(|i| keep(*i)).collect();
        assert_eq!(kept.len(), 2000);
        assert_eq!(*kept.last().unwrap(), 9999);
        let keep = every(5, 2000);
        assert_eq!((0..5).filter(|i| keep(*i)).count(), 5);
    }

    #[test]
    fn the_snapshot_says_what_the_view_knows_and_nothing_before_the_first_state() {
        let mut live = Live::new(super::super::state::RunFacts {
            title: "north-sea".into(),
            waypoints: vec![[0.0, 0.0], [1000.0, 0.0]],
            duration_s: 100.0,
            period_us: 100_000.0,
        });
        let v = snapshot(&live, "tanker-1", false, None);
        assert!(v["state"].is_null() && v["command"].is_null());
        assert_eq!(v["waypoints_north_east_m"][1][0], 1000.0);
        let s = ipc_types::ShipState {
            t_s: 5.0,
            x_m: 100.0,
            y_m: 20.0,
            heading_rad: -0.5f64.to_radians(),
            u_ground_mps: 3.0,
            v_ground_mps: 4.0,
            ..Default::default()
        };
        live.on_state(s);
        let v = snapshot(&live, "tanker-1", true, Some(0.5));
        assert_eq!(v["state"]["north_m"], 100.0);
        assert!((v["state"]["speed_mps"].as_f64().unwrap() - 5.0).abs() < 1e-12);
        assert!((v["state"]["heading_deg"].as_f64().unwrap() - 359.5).abs() < 1e-9);
        assert_eq!(v["track_east_north_m"][0][0], 20.0);
        assert_eq!(v["ended"], true);
        assert_eq!(v["ship"], "tanker-1");
    }
}
