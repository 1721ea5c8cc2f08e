//! The bridge in a loop: publishes state k at tick k from the latest sensor data,
//! takes command k until tick k+1 and sends it to the steering system, heartbeats
//! every tick, exactly like the simulated plant (`sim.rs`) but with the ship real.
//! The input and the orders run on their own threads; this loop only drains and
//! fills lock-free rings, so it makes no call but IPC and the clock.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ipc_types::{
    exit_code, pilot_command, pilot_event, service, PilotCommand, RouteOffer, LAYOUT_VERSION,
};
use pilot::alr::AlrSchedule;
use plant_proc::process::BridgeProcessConfig;
use rt_shell::ipc::{termination_requested, Heartbeats, IpcNode, Sender};
use rt_shell::{monotonic_ns, CommonArgs, Schedule, StartupError, TimingArgs};
use sensor_bridge::{ship_state, Fusion};

use super::output::Outgoing;
use super::{input, output};
use crate::inbox::{Book, Inbox, Links, PilotShown};
use crate::sim::SPEC;

/// Fixes buffered between the input thread and the loop: at 100 sentences per
/// second and a 0.1 s period, 40x what one period brings.
const INPUT_RING: usize = 4096;
/// Orders and alarms buffered for the order thread.
const ORDER_RING: usize = 256;
/// `ACK` sentences buffered for the loop: far more than an operator sends.
const ACK_RING: usize = 64;
/// Routes buffered for the loop: a plotter sends one when asked.
const ROUTE_RING: usize = 4;

/// Runs the bridge as the plant of a loop.
pub(crate) fn run(common: &CommonArgs, timing: &TimingArgs) -> Result<i32, StartupError> {
    if timing.schedule == Schedule::Lockstep {
        eprintln!("plant-proc bridge: a real ship does not wait for its commands: use the event or time schedule");
        return Ok(exit_code::CONFIG);
    }
    let shell = rt_shell::start(
        &SPEC,
        common,
        |cfg: &BridgeProcessConfig, path| {
            cfg.bridge.validate(path)?;
            Ok::<_, plant_proc::ConfigError>(Fusion::new(&cfg.bridge))
        },
        Links::open,
    )?;
    let rt_shell::Started {
        config: cfg,
        algorithm: mut fusion,
        links,
        node,
        heartbeats,
        realtime: _realtime,
    } = shell;
    let (fix_tx, mut fix_rx) = rtrb::RingBuffer::new(INPUT_RING);
    let (order_tx, order_rx) = rtrb::RingBuffer::new(ORDER_RING);
    let (ack_tx, ack_rx) = rtrb::RingBuffer::new(ACK_RING);
    let (route_tx, route_rx) = rtrb::RingBuffer::new(ROUTE_RING);
    let asides = input::Asides {
        acks: ack_tx,
        routes: route_tx,
    };
    let started = input::start(&cfg.bridge, timing.epoch_ns, fix_tx, asides)
        .and_then(|i| Ok((i, output::start(&cfg.bridge, order_rx)?)));
    let (inp, out) = match started {
        Ok(t) => t,
        Err(e) => {
            eprintln!("plant-proc bridge: {e}");
            return Ok(exit_code::CONFIG);
        }
    };
    // An `ACK` on the input acknowledges the pilot's alarm; without the
    // pilot's topic (a loop from another supervisor) it goes nowhere, said once.
    let pilot_tx = Sender::<PilotCommand>::open(&node, service::PILOT_COMMAND)
        .map_err(|e| eprintln!("plant-proc bridge: ACK sentences go nowhere: {e}"))
        .ok();
    let offer_tx = Sender::<RouteOffer>::open(&node, service::ROUTE_OFFER)
        .map_err(|e| eprintln!("plant-proc bridge: routes from the input go nowhere: {e}"))
        .ok();
    let mut ctx = Loop {
        cfg: &cfg,
        links: &links,
        node: &node,
        beats: &heartbeats,
        timing,
        order_tx,
        orders: out.as_ref().map(|o| (o.sent.clone(), o.failed.clone())),
        acks: (ack_rx, pilot_tx, 0),
        routes: (route_rx, offer_tx, 0, 0),
        alr: AlrSchedule::new((cfg.bridge.alarm_repeat_s * 1e9) as u64),
        route_id: 0,
    };
    let code = ctx.run(&mut fusion, &mut fix_rx);
    let (_, _, offered, unplaced) = ctx.routes;
    if offered + unplaced > 0 {
        eprintln!(
            "plant-proc bridge: {offered} routes offered to the pilot, {unplaced} dropped before the bridge had an origin to place them"
        );
    }
    if cfg.bridge.filter.enabled {
        let (refused, restarts) = fusion.filter_counts();
        eprintln!(
            "plant-proc bridge: navigation filter: {refused} measurements refused as outliers, {restarts} restarts"
        );
    }
    inp.stop.store(true, Ordering::Relaxed);
    let _ = inp.handle.join();
    let counts = inp.counts.snapshot();
    eprintln!(
        "plant-proc bridge: input {}: {counts}; {} fixes dropped; {} datagrams from senders not allowed",
        cfg.bridge.input,
        inp.counts.dropped(),
        inp.counts.foreign()
    );
    if let Some(o) = out {
        o.stop.store(true, Ordering::Relaxed);
        let _ = o.handle.join();
        let (sent, failed) = (
            o.sent.load(Ordering::Relaxed),
            o.failed.load(Ordering::Relaxed),
        );
        eprintln!(
            "plant-proc bridge: output {}: {sent} orders sent, {failed} failed",
            cfg.bridge.output
        );
    }
    Ok(code)
}

type RouteLinks = (
    rtrb::Consumer<input::PlottedRoute>,
    Option<Sender<RouteOffer>>,
    u64,
    u64,
);

struct Loop<'a> {
    cfg: &'a BridgeProcessConfig,
    links: &'a Links,
    node: &'a IpcNode,
    beats: &'a Heartbeats,
    timing: &'a TimingArgs,
    order_tx: rtrb::Producer<Outgoing>,
    /// The order thread's counts (sent, failed), reported in every state so the
    /// supervisor knows whether the steering system is being reached.
    orders: Option<(Arc<AtomicU64>, Arc<AtomicU64>)>,
    /// `ACK`s from the input, the pilot's command topic, and ACKs sent so far.
    acks: (rtrb::Consumer<u16>, Option<Sender<PilotCommand>>, u64),
    /// Routes from the input, the route topic, routes offered, routes dropped
    /// for want of a frame to place them in.
    routes: RouteLinks,
    /// When each of the pilot's alarms goes out next.
    alr: AlrSchedule,
    /// The number of the last route offered: never one the pilot holds.
    route_id: u64,
}

impl Loop<'_> {
    fn run(&mut self, fusion: &mut Fusion, fixes: &mut rtrb::Consumer<input::Stamped>) -> i32 {
        let Links {
            state_tx,
            command_rx,
            request_rx,
        } = self.links;
        let timing = self.timing;
        let mut book = Book::new(
            self.cfg.initial_order_rad,
            self.cfg.slot.safe_rudder_rad,
            self.cfg.slot.command_age,
        );
        let mut inbox = Inbox::resuming(self.cfg.slot.resumed_state_stamp_ns);
        let mut ticker = timing.ticker("plant-proc");
        book.lateness_ns = ticker.wait(0);
        for k in self.cfg.slot.start_sequence..=self.cfg.slot.periods {
            let t0 = monotonic_ns();
            while let Ok((t, fix)) = fixes.pop() {
                fusion.apply(t, &fix);
            }
            let now_s = t0.saturating_sub(timing.epoch_ns) as f64 * 1e-9;
            let mut s = ship_state(&fusion.state(now_s), k, book.rudder_rad());
            book.stamp(&mut s, &mut inbox);
            if let Some((sent, failed)) = &self.orders {
                s.orders_sent = sent.load(Ordering::Relaxed);
                s.orders_failed = failed.load(Ordering::Relaxed);
            }
            s.publish_stamp_ns = monotonic_ns();
            state_tx.send(s);
            inbox.published(&s);
            let last = k == self.cfg.slot.periods;
            self.beats
                .stepped(k, monotonic_ns() - t0, book.lateness_ns, last);
            book.requests(request_rx);
            book.stop |= termination_requested(self.node);
            if last || book.stop {
                break;
            }
            let tick = ticker.deadline_ns(k + 1);
            inbox.wait_until(command_rx, k, tick, timing.wait_mode());
            book.lateness_ns = ticker.wait(k + 1);
            book.settle(&mut inbox);
            // Every period, even a held one: steering systems drop to their own
            // safe mode when orders stop coming, which is what a dead loop should
            // get. In standby none leaves: the officer steers.
            if book.orders_rudder() {
                let _ = self
                    .order_tx
                    .push(Outgoing::Order(book.rudder_rad().to_degrees()));
            }
            self.alerts(book.pilot);
            self.forward_acks();
            self.offer_routes(fusion, book.pilot.routes_seen);
            // The command holds from tick k + 1 on, in bridge time.
            fusion.rudder_command((tick - timing.epoch_ns) as f64 * 1e-9, book.rudder_rad());
        }
        // Whatever ended the loop, the ship is no longer steered: the safe order is
        // the last one the steering system gets.
        let _ = self
            .order_tx
            .push(Outgoing::Order(self.cfg.safe_order_rad.to_degrees()));
        book.exit_code()
    }

    /// An `ALR` for every alarm whose state changed since the last period,
    /// and again for each that stands once `bridge.alarm_repeat_s` has passed.
    fn alerts(&mut self, now: PilotShown) {
        let tx = &mut self.order_tx;
        let masks = (now.active, now.unacknowledged);
        self.alr
            .due(masks, monotonic_ns(), |alarm, active, acknowledged| {
                let (number, _) = alarm.alr();
                let _ = tx.push(Outgoing::Alert(number, active, acknowledged));
            });
    }

    /// The routes that came in, in the bridge's frame, offered to the pilot.
    /// A restarted bridge counts on from the highest number the pilot holds
    /// (`seen`, from its commands), so an operator's `accept-route N` can never
    /// take a new route for the one N named before the restart; until a
    /// command has said which that is, routes wait in the ring.
    fn offer_routes(&mut self, fusion: &Fusion, seen: Option<u64>) {
        let (rx, tx, offered, unplaced) = &mut self.routes;
        let Some(seen) = seen else { return };
        self.route_id = self.route_id.max(seen);
        while let Ok(r) = rx.pop() {
            let (Some(tx), Some(frame)) = (tx.as_ref(), fusion.frame()) else {
                *unplaced += 1;
                continue;
            };
            *offered += 1;
            self.route_id += 1;
            let mut o = RouteOffer {
                layout_version: LAYOUT_VERSION,
                count: r.count as u32,
                id: self.route_id,
                stamp_ns: monotonic_ns(),
                name: r.name,
                ..RouteOffer::default()
            };
            for (m, [lat, lon]) in o.waypoints_m.iter_mut().zip(r.lat_lon_deg).take(r.count) {
                let (n, e) = frame.to_north_east(lat, lon);
                *m = [n, e];
            }
            tx.send(o);
        }
    }

    /// The `ACK`s that came in, as the operator's acknowledgements.
    fn forward_acks(&mut self) {
        let (rx, tx, sent) = &mut self.acks;
        while let Ok(number) = rx.pop() {
            let Some(tx) = tx.as_ref() else { continue };
            *sent += 1;
            tx.send(PilotCommand {
                layout_version: LAYOUT_VERSION,
                command: pilot_command::ACK,
                id: *sent,
                stamp_ns: monotonic_ns(),
                set_heading_deg: 0.0,
                alarm: u32::from(number),
                origin: pilot_event::origin::NMEA,
                route: 0,
            });
        }
    }
}
