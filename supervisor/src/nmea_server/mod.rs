//! `supervisor nmea-server`: the running loop told to chart plotters and Signal
//! K servers as NMEA 0183 over TCP, on port 10110 by their convention. It taps
//! the loop's topics as `supervisor watch` does (one more subscriber, no
//! listener: the loop neither waits for it nor wakes it), runs at idle
//! priority, and never waits for a client: each has a bounded queue
//! ([`clients`]). The sentences are made by `sensor_bridge::broadcast`; the
//! pilot's alarms go out as `ALR`, on each change and repeated while active or
//! unacknowledged. `supervisor run --nmea-tcp ADDR` starts it with the loop.

pub mod clients;

use std::net::TcpListener;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::Context;
use ipc_types::{service, RouteOffer, RudderCommand, ShipState, LAYOUT_VERSION};
use pilot::alarm::AlarmId;
use pilot::alr::AlrSchedule;
use rt_shell::ipc::{termination_requested, Tap};
use scenario::file::PlantSource;
use scenario::Scenario;
use sensor_bridge::broadcast::{Broadcast, Leg, Moment};

use clients::Clients;

/// `supervisor nmea-server` options.
#[derive(clap::Args, Debug, Clone)]
pub struct NmeaServerArgs {
    /// The run's iceoryx2 prefix (default: the one live run).
    #[arg(long)]
    pub prefix: Option<String>,
    /// Address to listen on: 10110 is the port chart plotters and Signal K
    /// servers expect NMEA 0183 on; 0.0.0.0 serves the whole network.
    #[arg(long, default_value = "127.0.0.1:10110")]
    pub listen: String,
    /// Rounds of sentences a second (0.1-20).
    #[arg(long, default_value_t = 1.0)]
    pub rate_hz: f64,
    /// The local frame's origin on the chart, `LAT,LON` in degrees (default:
    /// the scenario's route, bridge or NMEA ship origin).
    #[arg(long, value_parser = crate::parse_origin)]
    pub origin: Option<(f64, f64)>,
    /// The talker of every sentence (two capital letters; AG: autopilot).
    #[arg(long, default_value = "AG")]
    pub talker: String,
    /// Radius of APB's arrival circle around the waypoint steered to (m).
    #[arg(long, default_value_t = 185.2)]
    pub arrival_radius_m: f64,
    /// Bytes a client may have waiting (512-1,048,576); beyond, its lines
    /// are dropped and counted.
    #[arg(long, default_value_t = 16_384)]
    pub client_buffer_bytes: usize,
    /// Seconds a client may take nothing before it is disconnected.
    #[arg(long, default_value_t = 10.0)]
    pub stall_s: f64,
    /// Clients served at once (1-1,000); one more is refused at once.
    #[arg(long, default_value_t = 16)]
    pub max_clients: usize,
    /// Seconds between repeats of an active or unacknowledged alarm's ALR.
    #[arg(long, default_value_t = 30.0)]
    pub alarm_repeat_s: f64,
    /// Seconds without a new state after which nothing more is sent until one
    /// comes: a plotter must see the data stop, not an old position as new.
    #[arg(long, default_value_t = 2.0)]
    pub stale_s: f64,
    /// Seconds to wait for a run to appear.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// The supervisor's pid, when it starts the server itself.
    #[arg(long, hide = true)]
    pub supervisor_pid: Option<i32>,
}

impl NmeaServerArgs {
    fn check(&self) -> anyhow::Result<()> {
        let ok = |c: bool, what: &str| -> anyhow::Result<()> {
            anyhow::ensure!(c, "nmea-server: {what}");
            Ok(())
        };
        ok(
            (0.1..=20.0).contains(&self.rate_hz),
            "--rate-hz must be within 0.1-20",
        )?;
        ok(
            self.talker.len() == 2 && self.talker.bytes().all(|b| b.is_ascii_uppercase()),
            "--talker must be two capital letters (AG, II, GP...)",
        )?;
        ok(
            (512..=1 << 20).contains(&self.client_buffer_bytes),
            "--client-buffer-bytes must be within 512-1,048,576",
        )?;
        ok(
            (1..=1000).contains(&self.max_clients),
            "--max-clients must be within 1-1,000",
        )?;
        ok(
            [
                self.arrival_radius_m,
                self.stall_s,
                self.alarm_repeat_s,
                self.stale_s,
            ]
            .iter()
            .all(|v| *v > 0.0),
            "--arrival-radius-m, --stall-s, --alarm-repeat-s and --stale-s must be above 0",
        )
    }
}

/// Where the ship is on the chart and what it is, from the run's scenario.
fn broadcast(a: &NmeaServerArgs, scenario: Option<&Scenario>) -> anyhow::Result<Broadcast> {
    let origin = a
        .origin
        .or_else(|| scenario.and_then(Scenario::chart_origin));
    let origin = origin.with_context(|| match scenario {
        Some(s) => format!(
            "nmea-server: {} does not place its ship on a chart (no route file, no bridge or NMEA ship with a fixed origin): give --origin LAT,LON",
            s.path.display()
        ),
        None => "nmea-server: the run's scenario is unknown: give --origin LAT,LON".into(),
    })?;
    // Simulated sensors are simulated positions, whatever the bridge does.
    let simulated = scenario
        .is_some_and(|s| s.plant_source() == PlantSource::Sim || s.file.nmea_ship.is_some());
    Ok(Broadcast::new(
        origin,
        &a.talker,
        simulated,
        a.arrival_radius_m,
    ))
}

/// Serves until the run ends or the server is told to stop.
pub fn serve(a: &NmeaServerArgs) -> anyhow::Result<()> {
    a.check()?;
    let (prefix, pid) = crate::watch::companion_of(
        "nmea-server",
        a.supervisor_pid,
        a.prefix.as_deref(),
        a.wait_s,
    )?;
    let scenario = pid.and_then(crate::watch::run_line).map(|(s, _)| s);
    let made = broadcast(a, scenario.as_ref())?;
    let listener = TcpListener::bind(&a.listen)
        .with_context(|| format!("nmea-server: cannot listen on {}", a.listen))?;
    let stall = Duration::from_secs_f64(a.stall_s);
    let mut clients = Clients::new(listener, a.client_buffer_bytes, stall)?;
    clients.max = a.max_clients;
    let (n, states, commands) = crate::watch::attach(&prefix, pid, a.wait_s, "nmea-server")?;
    let offers = Tap::<RouteOffer>::open_shallow(&n, service::ROUTE_OFFER).ok();
    eprintln!(
        "nmea-server: NMEA 0183 on tcp://{} for the run under prefix {prefix}",
        a.listen
    );
    let mut book = Book::new(scenario.map(|s| s.file.guidance.waypoints_m.clone()));
    let mut alarms = Alarms::new(Duration::from_secs_f64(a.alarm_repeat_s));
    let mut end = crate::watch::End::new(pid);
    let period = Duration::from_secs_f64(1.0 / a.rate_hz);
    let mut next = Instant::now();
    let stale = Duration::from_secs_f64(a.stale_s);
    let mut was_fresh = true;
    while !end.over(book.states) && !termination_requested(&n) {
        for (peer, refused) in clients.accept() {
            // A flood of connections must not flood the log: the first few.
            if refused && clients.served.refused <= 3 {
                eprintln!(
                    "nmea-server: {peer} refused: {} clients already",
                    a.max_clients
                );
            } else if !refused {
                eprintln!("nmea-server: {peer} connected");
            }
        }
        book.take(&states, &commands, offers.as_ref());
        let now = Instant::now();
        if now >= next {
            // A server held off the CPU skips the rounds it missed, never
            // sends them in a burst.
            next += period;
            if next <= now {
                next = now + period;
            }
            let fresh = book.fresh(stale);
            if fresh {
                for line in book.lines(&made, utc_now_s()) {
                    clients.queue(&line);
                }
                for line in alarms.lines(book.command.as_ref(), &a.talker) {
                    clients.queue(&line);
                }
            }
            if fresh != was_fresh {
                was_fresh = fresh;
                say_freshness(fresh, a.stale_s);
            }
        }
        for (peer, why) in clients.flush() {
            eprintln!("nmea-server: {peer} {why}");
        }
        std::thread::sleep(Duration::from_millis(20).min(period));
    }
    let s = clients.served;
    eprintln!(
        "nmea-server: {} clients served, {} lines sent, {} lost by slow clients, {} disconnected for taking nothing, {} refused as too many",
        s.clients, s.lines, s.dropped_lines, s.stalled, s.refused
    );
    drop((states, commands, offers));
    drop(n);
    crate::watch::clean_up_after(&prefix, pid);
    Ok(())
}

fn say_freshness(fresh: bool, stale_s: f64) {
    if fresh {
        eprintln!("nmea-server: states from the loop again: sending");
    } else {
        eprintln!(
            "nmea-server: no state from the loop for {stale_s:.1} s: sending nothing until one comes"
        );
    }
}

fn utc_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// Routes offered while the server listens that it keeps (the one accepted
/// is among the newest).
const OFFERS_KEPT: usize = 16;

/// The newest samples and the routes the loop may steer.
struct Book {
    state: Option<ShipState>,
    command: Option<RudderCommand>,
    states: u64,
    /// The scenario's waypoints (route 0).
    scenario_route: Option<Vec<[f64; 2]>>,
    /// Routes offered while the server listened, by number.
    offered: Vec<(u64, Vec<[f64; 2]>)>,
}

impl Book {
    fn new(scenario_route: Option<Vec<[f64; 2]>>) -> Book {
        Book {
            state: None,
            command: None,
            states: 0,
            scenario_route,
            offered: Vec::new(),
        }
    }

    fn take(
        &mut self,
        states: &Tap<ShipState>,
        commands: &Tap<RudderCommand>,
        offers: Option<&Tap<RouteOffer>>,
    ) {
        states.drain(|s| {
            if s.layout_version == LAYOUT_VERSION {
                self.states += 1;
                self.state = Some(s);
            }
        });
        commands.drain(|c| {
            if c.layout_version == LAYOUT_VERSION {
                self.command = Some(c);
            }
        });
        if let Some(o) = offers {
            o.drain(|o| {
                let n = (o.count as usize).min(o.waypoints_m.len());
                self.offered.retain(|(id, _)| *id != o.id);
                // A flood of offers must not grow the server: the newest few.
                if self.offered.len() >= OFFERS_KEPT {
                    self.offered.remove(0);
                }
                self.offered.push((o.id, o.waypoints_m[..n].to_vec()));
            });
        }
    }

    /// Whether the newest state was published within `stale` (by its own
    /// stamp, so a server held off the CPU does not take old data for new;
    /// none yet: nothing to say until the first).
    fn fresh(&self, stale: Duration) -> bool {
        self.state.as_ref().is_none_or(|s| {
            rt_shell::monotonic_ns().saturating_sub(s.publish_stamp_ns) <= stale.as_nanos() as u64
        })
    }

    /// The leg the newest command steers, if its route is known here.
    fn leg(&self) -> Option<Leg> {
        let c = self.command.as_ref()?;
        let route = match c.route {
            0 => self.scenario_route.as_deref()?,
            id => &self.offered.iter().find(|(k, _)| *k == id)?.1,
        };
        let i = c.segment as usize;
        Some(Leg {
            from_m: *route.get(i)?,
            to_m: *route.get(i + 1)?,
            to_number: i + 2,
        })
    }

    fn lines(&self, made: &Broadcast, utc_s: f64) -> Vec<String> {
        let Some(state) = &self.state else {
            return Vec::new();
        };
        made.sentences(
            utc_s,
            &Moment {
                state,
                command: self.command.as_ref(),
                leg: self.leg(),
            },
        )
    }
}

/// When each alarm's `ALR` is due ([`AlrSchedule`], the bridge's rule too).
struct Alarms {
    schedule: AlrSchedule,
}

impl Alarms {
    fn new(repeat: Duration) -> Alarms {
        Alarms {
            schedule: AlrSchedule::new(repeat.as_nanos() as u64),
        }
    }

    /// The `ALR` sentences due: each alarm whose state changed, and each one
    /// active or unacknowledged whose last was `repeat` ago.
    fn lines(&mut self, c: Option<&RudderCommand>, talker: &str) -> Vec<String> {
        let Some(c) = c else {
            return Vec::new();
        };
        let time_of_day = utc_now_s() % 86_400.0;
        let mut out = Vec::new();
        let masks = (c.alarms_active, c.alarms_unacknowledged);
        self.schedule.due(
            masks,
            rt_shell::monotonic_ns(),
            |a, active, acknowledged| {
                let (number, text) = AlarmId::alr(a);
                out.push(sensor_bridge::alert::alr(
                    talker,
                    time_of_day,
                    number,
                    active,
                    acknowledged,
                    text,
                ));
            },
        );
        out
    }
}
