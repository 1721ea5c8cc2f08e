//! The bridge in a loop: publishes state k at tick k from the latest sensor data,
//! takes command k until tick k+1 and sends it to the steering system, heartbeats
//! every tick, exactly like the simulated plant (`sim.rs`) but with the ship real.
//! The input and the orders run on their own threads; this loop only drains and
//! fills lock-free rings, so it makes no call but IPC and the clock.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use ipc_types::exit_code;
use plant_proc::process::BridgeProcessConfig;
use rt_shell::ipc::{termination_requested, Heartbeats, IpcNode};
use rt_shell::{monotonic_ns, sleep_until_ns, CommonArgs, Schedule, StartupError, TimingArgs};
use sensor_bridge::{ship_state, Fusion};

use super::{input, output};
use crate::inbox::{Book, Inbox, Links};
use crate::sim::SPEC;

/// Fixes buffered between the input thread and the loop: at 100 sentences per
/// second and a 0.1 s period, 40x what one period brings.
const INPUT_RING: usize = 4096;
/// Orders buffered for the order thread.
const ORDER_RING: usize = 256;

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
    let started = input::start(&cfg.bridge, timing.epoch_ns, fix_tx)
        .and_then(|i| Ok((i, output::start(&cfg.bridge, order_rx)?)));
    let (inp, out) = match started {
        Ok(t) => t,
        Err(e) => {
            eprintln!("plant-proc bridge: {e}");
            return Ok(exit_code::CONFIG);
        }
    };
    let mut ctx = Loop {
        cfg: &cfg,
        links: &links,
        node: &node,
        beats: &heartbeats,
        timing,
        order_tx,
        orders: out.as_ref().map(|o| (o.sent.clone(), o.failed.clone())),
    };
    let code = ctx.run(&mut fusion, &mut fix_rx);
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

struct Loop<'a> {
    cfg: &'a BridgeProcessConfig,
    links: &'a Links,
    node: &'a IpcNode,
    beats: &'a Heartbeats,
    timing: &'a TimingArgs,
    order_tx: rtrb::Producer<f64>,
    /// The order thread's counts (sent, failed), reported in every state so the
    /// supervisor knows whether the steering system is being reached.
    orders: Option<(Arc<AtomicU64>, Arc<AtomicU64>)>,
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
        book.lateness_ns = sleep_until_ns(timing.epoch_ns);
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
            let tick = timing.epoch_ns + (k + 1) * timing.period_ns;
            inbox.wait_until(command_rx, k, tick, timing.wait_mode());
            book.lateness_ns = sleep_until_ns(tick);
            book.settle(&mut inbox);
            // Every period, even a held one: steering systems drop to their own
            // safe mode when orders stop coming, which is what a dead loop should get.
            let _ = self.order_tx.push(book.rudder_rad().to_degrees());
            // The command holds from tick k + 1 on, in bridge time.
            fusion.rudder_command((tick - timing.epoch_ns) as f64 * 1e-9, book.rudder_rad());
        }
        // Whatever ended the loop, the ship is no longer steered: the safe order is
        // the last one the steering system gets.
        let _ = self.order_tx.push(self.cfg.safe_order_rad.to_degrees());
        book.exit_code()
    }
}
