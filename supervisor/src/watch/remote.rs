//! `supervisor watch --connect ENDPOINT`: the same view of a ship far away, fed
//! by its telemetry over zenoh (`crate::telemetry`) instead of by taps. The
//! states come decimated, so the view's counts of what was missed are the
//! network's (gaps in the telemetry's own count), and its ages are the time from
//! the loop's publish to this view's arrival, meaningful where the two share a
//! clock (one machine, network namespaces); with two machines they say so.

use std::collections::BTreeSet;
use std::time::{Duration, Instant};

use hdrhistogram::Histogram;
use ipc_types::{PilotEvent, RudderCommand, ShipState};
use std::sync::mpsc::{sync_channel, Receiver};

use zenoh::pubsub::Subscriber;
use zenoh::sample::Sample;
use zenoh::Wait;

use super::state::Live;
use crate::telemetry::link::LinkArgs;
use crate::telemetry::wire::{self, Alarms, Health, Kind};

/// A gap between two states longer than this is told when states come again.
const GAP: Duration = Duration::from_secs(1);

/// Samples that may wait for the view between two of its frames.
const ARRIVALS: usize = 4096;

/// Ages beyond this are another machine's clock, not an age.
const CLOCKS_APART_NS: u64 = 3_600_000_000_000;

/// What the view has had from the network.
#[derive(Debug)]
pub struct Seen {
    /// States received.
    pub states: u64,
    /// States the network lost (gaps in the telemetry's count).
    pub lost: u64,
    /// Samples refused (wrong size or layout), with the last reason.
    pub refused: (u64, Option<String>),
    /// Publish-to-arrival ages of the states (ns), where the clocks agree.
    pub ages: Histogram<u64>,
    /// States whose age could not be taken (clocks apart).
    pub clocks_apart: u64,
    /// The ship's newest health.
    pub health: Option<Health>,
    /// The ship's newest alarms.
    pub alarms: Option<Alarms>,
    /// Pilot events received.
    pub events: u64,
    /// The run's summary, once it ended.
    pub summary: Option<String>,
    /// What the run is, when it came and the view has not taken it yet.
    pub facts: Option<super::state::RunFacts>,
    last_count: Option<u64>,
    last_arrival_ns: Option<u64>,
    last_state_at: Option<Instant>,
    others: BTreeSet<String>,
}

impl Default for Seen {
    fn default() -> Self {
        Seen {
            states: 0,
            lost: 0,
            refused: (0, None),
            ages: Histogram::new_with_bounds(1_000, CLOCKS_APART_NS, 3)
                .unwrap_or_else(|_| Histogram::new(3).unwrap_or_else(|_| unreachable!())),
            clocks_apart: 0,
            health: None,
            alarms: None,
            events: 0,
            summary: None,
            facts: None,
            last_count: None,
            last_arrival_ns: None,
            last_state_at: None,
            others: BTreeSet::new(),
        }
    }
}

/// The shore's end of one ship's telemetry.
pub struct Remote {
    session: zenoh::Session,
    sub: Subscriber<()>,
    /// Each sample with its arrival on this machine's monotonic clock (ns):
    /// stamped in zenoh's own thread, so that a view drawing four frames a
    /// second does not count its own wait in the ages.
    arrivals: Receiver<(u64, Sample)>,
    /// The ship shown (the first seen, if none was named).
    pub ship: Option<String>,
    /// What came.
    pub seen: Seen,
}

impl Remote {
    /// Joins the network on `link` and listens to `ship`'s telemetry (any
    /// ship's, the first seen kept, when `None`).
    pub fn open(link: &LinkArgs, ship: Option<&str>) -> anyhow::Result<Remote> {
        link.check()?;
        if let Some(s) = ship {
            wire::check_ship(s).map_err(|e| anyhow::anyhow!("--ship: {e}"))?;
        }
        let session = link.open()?;
        let key = format!("{}/{}/**", wire::ROOT, ship.unwrap_or("*"));
        let (tx, arrivals) = sync_channel(ARRIVALS);
        let sub = session
            .declare_subscriber(key.as_str())
            .callback(move |sample| {
                // A view that stopped reading loses the newest, never blocks zenoh.
                let _ = tx.try_send((rt_shell::monotonic_ns(), sample));
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("subscribing to {key}: {e}"))?;
        Ok(Remote {
            session,
            sub,
            arrivals,
            ship: ship.map(str::to_string),
            seen: Seen::default(),
        })
    }

    /// Takes what came into `live`; returns the lines worth telling (a ship
    /// back after a gap, another ship on the network, a refused sample).
    pub fn take(&mut self, live: &mut Live) -> Vec<String> {
        let mut notes = Vec::new();
        while let Ok((at_ns, sample)) = self.arrivals.try_recv() {
            self.one(&sample, at_ns, live, &mut notes);
        }
        live.missed_by_watch = self.seen.lost;
        notes
    }

    fn one(&mut self, sample: &Sample, at_ns: u64, live: &mut Live, notes: &mut Vec<String>) {
        let Some((ship, kind)) = Kind::of_key(sample.key_expr().as_str()) else {
            return;
        };
        match &self.ship {
            None => {
                notes.push(format!("watch: showing the ship {ship}"));
                self.ship = Some(ship.to_string());
            }
            Some(s) if s != ship => {
                if self.seen.others.insert(ship.to_string()) {
                    notes.push(format!(
                        "watch: another ship, {ship}, is on this network: give --ship to choose"
                    ));
                }
                return;
            }
            Some(_) => {}
        }
        let payload = sample.payload().to_bytes();
        let refused = match kind {
            Kind::State => wire::sample_of::<ShipState>(&payload).map(|s| {
                let count = sample
                    .attachment()
                    .and_then(|a| wire::count_of(&a.to_bytes()));
                self.on_state(&s, count, at_ns, notes);
                live.on_state(s);
            }),
            Kind::Command => wire::sample_of::<RudderCommand>(&payload).map(|c| live.on_command(c)),
            Kind::PilotEvent => {
                wire::sample_of::<PilotEvent>(&payload).map(|_| self.seen.events += 1)
            }
            Kind::Health => {
                self.seen.health = serde_json::from_slice(&payload).ok();
                Ok(())
            }
            Kind::Alarms => {
                self.seen.alarms = serde_json::from_slice(&payload).ok();
                Ok(())
            }
            Kind::Facts => {
                self.seen.facts = serde_json::from_slice(&payload).ok();
                Ok(())
            }
            // The shore's own commands and the ship's replies are
            // `supervisor pilot --connect`'s business.
            Kind::PilotCommand | Kind::Reply => Ok(()),
            Kind::Summary => {
                self.seen.summary = Some(String::from_utf8_lossy(&payload).into_owned());
                Ok(())
            }
        };
        if let Err(why) = refused {
            self.seen.refused.0 += 1;
            if self.seen.refused.0 <= 3 {
                notes.push(format!("watch: a {} sample refused: {why}", kind.leaf()));
            }
            self.seen.refused.1 = Some(why.to_string());
        }
    }

    fn on_state(&mut self, s: &ShipState, count: Option<u64>, at_ns: u64, notes: &mut Vec<String>) {
        let seen = &mut self.seen;
        seen.states += 1;
        match (seen.last_count, count) {
            (Some(last), Some(k)) if k > last => seen.lost += k - last - 1,
            // A telemetry started again counts from 1.
            _ => {}
        }
        seen.last_count = count.or(seen.last_count);
        match at_ns.checked_sub(s.publish_stamp_ns) {
            Some(age) if age < CLOCKS_APART_NS => {
                let _ = seen.ages.record(age.max(1_000));
            }
            _ => seen.clocks_apart += 1,
        }
        if let Some(at) = seen.last_arrival_ns {
            let gap = Duration::from_nanos(at_ns.saturating_sub(at));
            if gap > GAP {
                notes.push(format!(
                    "watch: states again after {:.1} s without",
                    gap.as_secs_f64()
                ));
            }
        }
        seen.last_arrival_ns = Some(at_ns);
        seen.last_state_at = Some(Instant::now());
    }

    /// Seconds since the last state, if one came.
    pub fn silent_for(&self) -> Option<Duration> {
        self.seen.last_state_at.map(|t| t.elapsed())
    }

    /// The network's line of the plain output and of the view.
    pub fn status(&self) -> String {
        let s = &self.seen;
        let ms = |q: f64| s.ages.value_at_quantile(q) as f64 / 1e6;
        let age = if s.ages.is_empty() {
            "age unknown (clocks apart)".to_string()
        } else {
            format!(
                "age p50 {:.2} p99 {:.2} max {:.2} ms",
                ms(0.5),
                ms(0.99),
                s.ages.max() as f64 / 1e6
            )
        };
        let link = match self.silent_for() {
            Some(d) if d > GAP => format!(", nothing for {:.1} s", d.as_secs_f64()),
            _ => String::new(),
        };
        let ship = match &s.health {
            Some(h) => format!(
                "; ship: {} states taken, {} dropped at its queue",
                h.states_taken, h.dropped
            ),
            None => String::new(),
        };
        format!(
            "remote {}: {} states, lost {}, {age}{link}{ship}",
            self.ship.as_deref().unwrap_or("(no ship yet)"),
            s.states,
            s.lost
        )
    }

    /// Leaves the network.
    pub fn close(self) {
        drop(self.sub);
        let _ = self.session.close().wait();
    }
}

/// `supervisor watch --connect/--listen`: the view of a ship far away, until
/// its run's summary comes or the user quits.
pub fn watch(a: &super::WatchArgs, web: Option<&super::web::Web>) -> anyhow::Result<()> {
    let mut remote = Remote::open(&a.link, a.ship.as_deref())?;
    eprintln!(
        "watch: on zenoh ({}), waiting for {}",
        a.link.describe(),
        a.ship
            .as_deref()
            .map_or("a ship".into(), |s| format!("the ship {s}"))
    );
    let mut live = Live::new(super::state::RunFacts::default());
    let title = format!("zenoh {}", a.ship.as_deref().unwrap_or("ship"));
    let mut feed = Shore {
        remote: &mut remote,
        started: Instant::now(),
        wait: Duration::from_secs_f64(a.wait_s.max(0.0)),
        gave_up: false,
    };
    super::show(a, &mut feed, &mut live, (&title, web), None)?;
    let gave_up = feed.gave_up;
    println!(
        "watch: {} ({} states seen)  |  {}",
        live.status(),
        live.states,
        remote.status()
    );
    let ended = remote.seen.summary.is_some();
    remote.close();
    if gave_up {
        anyhow::bail!(
            "no ship's telemetry came in {} s (is `supervisor run --telemetry` running, and the endpoint right?)",
            a.wait_s
        );
    }
    if ended {
        println!("watch: the ship's run has ended (its summary came)");
    }
    Ok(())
}

/// A remote ship as the view's feed.
struct Shore<'a> {
    remote: &'a mut Remote,
    started: Instant,
    wait: Duration,
    gave_up: bool,
}

impl super::Feed for Shore<'_> {
    fn take(&mut self, live: &mut Live) -> Vec<String> {
        let notes = self.remote.take(live);
        if let Some(f) = self.remote.seen.facts.take() {
            live.facts = f;
        }
        live.link_line = Some(self.remote.status());
        notes
    }

    fn over(&mut self, live: &Live) -> bool {
        if live.states == 0 && self.started.elapsed() > self.wait {
            self.gave_up = true;
        }
        self.gave_up || self.remote.seen.summary.is_some()
    }

    fn source(&self) -> Option<String> {
        self.remote.ship.clone()
    }
}
