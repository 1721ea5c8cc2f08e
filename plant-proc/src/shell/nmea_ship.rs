//! `plant-proc nmea-ship`: the simulated MMG ship speaking only NMEA 0183, for
//! hardware-in-the-loop runs: it sails in real time on the last rudder order it
//! received (HTC or ROR) and sends its sensors' sentences (`sensor_bridge::sensors`)
//! to every TCP client, or to a UDP address. It is the ship, not a loop process:
//! it has no iceoryx2 node, and a SIGTERM simply ends it.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream, UdpSocket};
use std::path::PathBuf;

use ipc_types::exit_code;
use plant_proc::process::NmeaShipConfig;
use plant_proc::process::{run_period, state_sample, PeriodOutcome};
use rt_shell::{monotonic_ns, sleep_until_ns};
use sensor_bridge::order::parse_order;
use sensor_bridge::sensors::Sensors;

/// `plant-proc nmea-ship` arguments.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct NmeaShipArgs {
    /// Configuration (TOML: `plant`, `sensors`, `serve`, `duration_s`).
    #[arg(long)]
    pub config: PathBuf,
    /// Monotonic time of ship time 0 (ns); default: now.
    #[arg(long)]
    pub epoch_ns: Option<u64>,
}

/// Where the sentences go and the orders come from.
enum Port {
    Tcp {
        listener: TcpListener,
        clients: Vec<(TcpStream, Vec<u8>)>,
    },
    Udp {
        out: UdpSocket,
        to: String,
        orders: Option<UdpSocket>,
    },
}

impl Port {
    fn open(cfg: &NmeaShipConfig) -> std::io::Result<Port> {
        let bad = || {
            std::io::Error::other(format!(
                "serve = {:?}: expected tcp:HOST:PORT or udp:HOST:PORT",
                cfg.serve
            ))
        };
        let (kind, addr) = cfg.serve.split_once(':').ok_or_else(bad)?;
        match kind {
            "tcp" => {
                let listener = TcpListener::bind(addr)?;
                listener.set_nonblocking(true)?;
                Ok(Port::Tcp {
                    listener,
                    clients: Vec::new(),
                })
            }
            "udp" => {
                let orders = match cfg.orders_udp_port {
                    Some(p) => {
                        let s = UdpSocket::bind(("0.0.0.0", p))?;
                        s.set_nonblocking(true)?;
                        Some(s)
                    }
                    None => None,
                };
                Ok(Port::Udp {
                    out: UdpSocket::bind("0.0.0.0:0")?,
                    to: addr.to_string(),
                    orders,
                })
            }
            _ => Err(bad()),
        }
    }

    /// New clients, and the last rudder order any of them sent (deg).
    fn poll_orders(&mut self) -> Option<f64> {
        let mut order = None;
        let mut take = |bytes: &[u8]| {
            for line in String::from_utf8_lossy(bytes).lines() {
                if let Some(o) = parse_order(line) {
                    order = Some(o);
                }
            }
        };
        match self {
            Port::Tcp { listener, clients } => {
                while let Ok((c, _)) = listener.accept() {
                    if c.set_nonblocking(true).is_ok() {
                        clients.push((c, Vec::new()));
                    }
                }
                let mut buf = [0u8; 4096];
                clients.retain_mut(|(c, pending)| loop {
                    match c.read(&mut buf) {
                        Ok(0) => return false,
                        Ok(n) => pending.extend_from_slice(&buf[..n]),
                        Err(e) if e.kind() == ErrorKind::WouldBlock => {
                            // Whole lines only; a partial one waits for its end.
                            if let Some(end) = pending.iter().rposition(|b| *b == b'\n') {
                                take(&pending[..=end]);
                                pending.drain(..=end);
                            }
                            return true;
                        }
                        Err(_) => return false,
                    }
                });
            }
            Port::Udp {
                orders: Some(s), ..
            } => {
                let mut buf = [0u8; 4096];
                while let Ok(n) = s.recv(&mut buf) {
                    take(&buf[..n]);
                }
            }
            Port::Udp { orders: None, .. } => {}
        }
        order
    }

    fn send(&mut self, line: &str) {
        match self {
            // A client that cannot keep up loses the sentence, as on a real
            // multiplexer, and never slows the ship down.
            Port::Tcp { clients, .. } => {
                clients.retain_mut(|(c, _)| match c.write(line.as_bytes()) {
                    Ok(_) => true,
                    Err(e) => e.kind() == ErrorKind::WouldBlock,
                })
            }
            Port::Udp { out, to, .. } => {
                let _ = out.send_to(line.as_bytes(), to.as_str());
            }
        }
    }
}

/// Runs the ship; the exit code.
pub(crate) fn main(args: &NmeaShipArgs) -> i32 {
    let cfg: NmeaShipConfig = match helm_config::read_toml(&args.config) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("plant-proc nmea-ship: {e}");
            return exit_code::CONFIG;
        }
    };
    let built = cfg
        .plant
        .build(&args.config)
        .map_err(|e| e.to_string())
        .and_then(|p| {
            Ok((
                p,
                Sensors::new(cfg.sensors.clone())
                    .map_err(|e| format!("{}: sensors.{e}", args.config.display()))?,
            ))
        });
    let (mut plant, mut sensors) = match built {
        Ok(b) => b,
        Err(e) => {
            eprintln!("plant-proc nmea-ship: {e}");
            return exit_code::CONFIG;
        }
    };
    let mut port = match Port::open(&cfg) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("plant-proc nmea-ship: {}: {e}", cfg.serve);
            return exit_code::IPC;
        }
    };
    let dt = cfg.plant.integration.step_s;
    let epoch = args.epoch_ns.unwrap_or_else(monotonic_ns);
    let steps = cfg.duration_s.map_or(u64::MAX, |d| (d / dt).round() as u64);
    let mut order_rad = cfg.plant.initial.rudder_rad;
    let mut queue: VecDeque<(f64, String)> = VecDeque::new();
    let mut last = PeriodOutcome::default();
    for k in 0..=steps {
        let t = k as f64 * dt;
        sleep_until_ns(epoch + (t * 1e9) as u64);
        if let Some(deg) = port.poll_orders() {
            order_rad = deg.to_radians();
        }
        let s = state_sample(&plant, k, last);
        queue.extend(sensors.measure(t, &s));
        while queue.front().is_some_and(|(at, _)| *at <= t + 1e-9) {
            if let Some((_, line)) = queue.pop_front() {
                port.send(&line);
            }
        }
        last = run_period(&mut plant, order_rad, 1);
    }
    exit_code::OK
}
