//! The input thread: reads lines from the configured source, decodes them, stamps
//! them with the bridge clock and hands the fixes to the loop through a lock-free
//! ring. All blocking, allocation and parsing happen here, off the loop's thread.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpStream, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use rt_shell::{monotonic_ns, sleep_until_ns};
use sensor_bridge::lines::{Line, Lines};
use sensor_bridge::replay::LogReader;
use sensor_bridge::{BridgeConfig, Decoded, Decoder, Fix, Input, LineCounts, Reject, Speed};

/// How long a blocking read waits before it looks at the stop flag.
const POLL: Duration = Duration::from_millis(200);
/// Wait before reconnecting a TCP or serial source that went away.
const RECONNECT: Duration = Duration::from_secs(1);

/// A fix and its bridge time (s since the epoch).
pub(super) type Stamped = (f64, Fix);

/// A route a plotter sent (`WPL` + `RTE`), for the loop to put in its frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlottedRoute {
    /// Waypoints used.
    pub count: usize,
    /// [latitude, longitude] of each (deg).
    pub lat_lon_deg: [[f64; 2]; ipc_types::MAX_ROUTE_WAYPOINTS],
    /// Its name, UTF-8, cut to 32 bytes.
    pub name: [u8; 32],
}

/// What the input hands the loop besides fixes: `ACK` numbers and routes.
pub(super) struct Asides {
    /// The alarm numbers of the `ACK` sentences that came in.
    pub acks: rtrb::Producer<u16>,
    /// The routes that came in whole.
    pub routes: rtrb::Producer<PlottedRoute>,
}

/// Line counts, shared with whoever reports them. Only the input thread writes,
/// and the loop reads them once it has ended (the monitor once a second), so the
/// lock is never on the loop's path.
#[derive(Debug, Default)]
pub(super) struct SharedCounts {
    lines: Mutex<LineCounts>,
    dropped: AtomicU64,
    foreign: AtomicU64,
}

impl SharedCounts {
    fn lines(&self) -> std::sync::MutexGuard<'_, LineCounts> {
        // A panicked writer leaves counts that are still counts.
        self.lines.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn add(&self, outcome: &Result<Decoded, Reject>) {
        self.lines().add(outcome);
    }

    /// Fixes dropped because the loop did not take them in time.
    pub(super) fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Datagrams dropped because their sender is not in `allowed_senders`.
    pub(super) fn foreign(&self) -> u64 {
        self.foreign.load(Ordering::Relaxed)
    }

    /// The counts so far.
    pub(super) fn snapshot(&self) -> LineCounts {
        *self.lines()
    }
}

/// The running input.
pub(super) struct InputThread {
    /// Set to stop the thread.
    pub stop: Arc<AtomicBool>,
    /// Its counts.
    pub counts: Arc<SharedCounts>,
    /// The thread.
    pub handle: JoinHandle<()>,
}

/// Starts reading `cfg.input`; bridge time 0 is `epoch_ns`.
pub(super) fn start(
    cfg: &BridgeConfig,
    epoch_ns: u64,
    tx: rtrb::Producer<Stamped>,
    asides: Asides,
) -> std::io::Result<InputThread> {
    let input = cfg.input.clone();
    let stop = Arc::new(AtomicBool::new(false));
    let counts = Arc::new(SharedCounts::default());
    let reader = Reader {
        cfg: cfg.clone(),
        decoder: Decoder::new(cfg.format, cfg.rudder_sign),
        epoch_ns,
        tx,
        asides,
        routes: sensor_bridge::route::RouteAssembler::default(),
        stop: stop.clone(),
        counts: counts.clone(),
    };
    let handle = std::thread::Builder::new()
        .name("bridge-input".into())
        .spawn(move || reader.run(input))?;
    Ok(InputThread {
        stop,
        counts,
        handle,
    })
}

struct Reader {
    cfg: BridgeConfig,
    decoder: Decoder,
    epoch_ns: u64,
    tx: rtrb::Producer<Stamped>,
    asides: Asides,
    /// A route being put together from its sentences.
    routes: sensor_bridge::route::RouteAssembler,
    stop: Arc<AtomicBool>,
    counts: Arc<SharedCounts>,
}

impl Reader {
    fn now_s(&self) -> f64 {
        monotonic_ns().saturating_sub(self.epoch_ns) as f64 * 1e-9
    }

    fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn push(&mut self, t_s: f64, fix: Fix) {
        if self.tx.push((t_s, fix)).is_err() {
            self.counts.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    fn line(&mut self, bytes: &[u8]) {
        // An alarm panel or a plotter acknowledging one of the pilot's alarms.
        let text = std::str::from_utf8(bytes).ok();
        if let Some(n) = text.and_then(sensor_bridge::alert::parse_ack) {
            let _ = self.asides.acks.push(n);
            return;
        }
        // A plotter sending a route: WPL and RTE sentences.
        if let Some(t) = text.filter(|t| t.get(3..7).is_some_and(|k| k == "WPL," || k == "RTE,")) {
            self.route_line(t);
            return;
        }
        let outcome = text
            .ok_or(Reject::NotNmea)
            .and_then(|l| self.decoder.line(l));
        self.counts.add(&outcome);
        if let Ok(Decoded::Used(fix)) = outcome {
            let t = self.now_s();
            self.push(t, fix);
        }
    }

    fn route_line(&mut self, line: &str) {
        let route = match self.routes.feed(line) {
            Ok(Some(r)) => r,
            Ok(None) => return,
            Err(e) => {
                eprintln!("plant-proc bridge: a route sentence refused: {e}");
                return;
            }
        };
        let n = route.points.len();
        if n > ipc_types::MAX_ROUTE_WAYPOINTS {
            eprintln!(
                "plant-proc bridge: route {:?} has {n} waypoints, more than the {} a loop takes: not offered",
                route.name,
                ipc_types::MAX_ROUTE_WAYPOINTS
            );
            return;
        }
        let mut p = PlottedRoute {
            count: n,
            lat_lon_deg: [[0.0; 2]; ipc_types::MAX_ROUTE_WAYPOINTS],
            name: [0; 32],
        };
        for (slot, w) in p.lat_lon_deg.iter_mut().zip(&route.points) {
            *slot = [w.lat_deg, w.lon_deg];
        }
        let name = route.name.as_bytes();
        let cut = name.len().min(32);
        p.name[..cut].copy_from_slice(&name[..cut]);
        eprintln!(
            "plant-proc bridge: route {:?} of {n} waypoints received from the input",
            route.name
        );
        let _ = self.asides.routes.push(p);
    }

    fn run(mut self, input: Input) {
        let result = match input {
            Input::Udp(port) => self.udp(port),
            Input::Tcp(addr) => {
                let greeting = self.cfg.tcp_greeting.clone();
                self.reconnecting(&addr, |a| {
                    let mut s = TcpStream::connect(a)?;
                    s.set_read_timeout(Some(POLL))?;
                    if let Some(g) = &greeting {
                        s.write_all(format!("{g}\r\n").as_bytes())?;
                    }
                    Ok(Box::new(s) as Box<dyn Read>)
                })
            }
            Input::Serial(dev, baud) => {
                let name = dev.display().to_string();
                self.reconnecting(&name, |d| {
                    let p = serialport::new(d, baud).timeout(POLL).open()?;
                    Ok(Box::new(p) as Box<dyn Read>)
                })
            }
            Input::Replay(path) => self.replay(&path),
        };
        if let Err(e) = result {
            eprintln!("plant-proc bridge: input {}: {e}", self.cfg.input);
        }
    }

    /// Datagrams on `listen_address:port`; those from a sender not allowed are
    /// dropped and counted.
    fn udp(&mut self, port: u16) -> std::io::Result<()> {
        let address = self.cfg.listen().map_err(std::io::Error::other)?;
        let allowed = self.cfg.senders().map_err(std::io::Error::other)?;
        let sock = UdpSocket::bind((address, port))?;
        sock.set_read_timeout(Some(POLL))?;
        let mut buf = [0u8; 65_536];
        while !self.stopped() {
            match sock.recv_from(&mut buf) {
                Ok((_, from)) if !allowed.is_empty() && !allowed.contains(&from.ip()) => {
                    self.counts.foreign.fetch_add(1, Ordering::Relaxed);
                }
                // A datagram may carry several sentences.
                Ok((n, _)) => buf[..n]
                    .split(|b| *b == b'\n')
                    .filter(|l| !l.is_empty())
                    .for_each(|l| self.line(l)),
                Err(e) if is_timeout(&e) => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }

    /// Reads a stream source line by line, reconnecting when it ends or fails.
    fn reconnecting(
        &mut self,
        addr: &str,
        open: impl Fn(&str) -> Result<Box<dyn Read>, Box<dyn std::error::Error>>,
    ) -> std::io::Result<()> {
        let mut warned = false;
        while !self.stopped() {
            match open(addr) {
                Ok(stream) => {
                    warned = false;
                    self.lines(BufReader::new(stream));
                }
                Err(e) if !warned => {
                    eprintln!(
                        "plant-proc bridge: {addr}: {e}; retrying every {} s",
                        RECONNECT.as_secs()
                    );
                    warned = true;
                }
                Err(_) => {}
            }
            std::thread::sleep(RECONNECT);
        }
        Ok(())
    }

    /// Reads lines until the stream ends, each at most
    /// [`sensor_bridge::lines::MAX_LINE_BYTES`]: a
    /// longer one (a stream without newlines, a hostile sender) is cut, skipped up
    /// to its newline and counted as too long, so memory stays bounded whatever
    /// comes in.
    fn lines(&mut self, mut r: impl BufRead) {
        let mut lines = Lines::default();
        while !self.stopped() {
            let chunk = match r.fill_buf() {
                Ok([]) => return,
                Ok(c) => c,
                // A partial line before a timeout: kept, and read on.
                Err(e) if is_timeout(&e) => continue,
                Err(_) => return,
            };
            let used = chunk.len();
            lines.push(chunk, &mut |l| match l {
                Line::Kept(bytes) => self.line(bytes),
                Line::TooLong(_) => self.counts.add(&Err(Reject::TooLong)),
            });
            r.consume(used);
        }
    }

    /// A log replayed as it streams in: each fix at its log time divided by the
    /// speed-up.
    fn replay(&mut self, path: &std::path::Path) -> std::io::Result<()> {
        let file = super::open_replay(path)?;
        let factor = match self.cfg.replay_speed {
            Speed::Factor(f) => f,
            Speed::Max => {
                return Err(std::io::Error::other(
                    "replay_speed = max has no meaning in a loop; give a factor",
                ))
            }
        };
        let mut log = LogReader::new(&self.cfg);
        // The log's first line at the loop's tick 0.
        let start = monotonic_ns().max(self.epoch_ns);
        let mut jumps = 0;
        let read = super::stream_log(file, &mut log, |log| {
            *self.counts.lines() = log.counts();
            if log.broken_clock().is_some() {
                return false;
            }
            if log.clock_jumps() > jumps {
                jumps = log.clock_jumps();
                eprintln!(
                    "plant-proc bridge: {}: the log's clock jumped by more than {} s ({jumps} so far); taken as one second",
                    path.display(),
                    self.cfg.max_clock_step_s
                );
            }
            while let Some(e) = log.pop() {
                if self.stopped() {
                    return false;
                }
                sleep_until_ns(start + (e.t_s / factor * 1e9) as u64);
                let t = self.now_s();
                self.push(t, e.fix);
            }
            !self.stopped()
        });
        match log.broken_clock() {
            // No more fixes come: the fields go stale and the loop stops steering
            // on them, as it does when a sensor falls silent.
            Some(b) => Err(std::io::Error::other(b.to_string())),
            None => read,
        }
    }
}

fn is_timeout(e: &std::io::Error) -> bool {
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
    )
}
