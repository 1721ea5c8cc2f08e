#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The loop told to chart plotters as NMEA 0183 over TCP, with real processes:
//! what a plotter reads is the ship of the run's trajectory, a client that
//! reads nothing is cut off without holding up the others, and what cannot
//! work is refused before anything starts.

mod common;

use std::io::Read;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{finish_ok, free_tcp_port, prefix, start_run, supervisor, temp_dir};
use scenario::Scenario;
use sensor_bridge::LocalFrame;

/// Connects once the server listens (it starts with the loop), and returns
/// once its first byte has come: the server listens before the loop's topics
/// are up.
fn connect(port: u16) -> TcpStream {
    let t = Instant::now();
    let s = loop {
        match TcpStream::connect(("127.0.0.1", port)) {
            Ok(s) => break s,
            Err(_) if t.elapsed() < Duration::from_secs(20) => {
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("the server never listened on {port}: {e}"),
        }
    };
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let mut first = [0u8; 1];
    assert_eq!(s.peek(&mut first).unwrap(), 1, "the server never spoke");
    s
}

/// The lines a client reads in `for_s`.
fn read_for(mut s: TcpStream, for_s: f64) -> Vec<String> {
    s.set_read_timeout(Some(Duration::from_millis(200)))
        .unwrap();
    let until = Instant::now() + Duration::from_secs_f64(for_s);
    let mut bytes = Vec::new();
    let mut buf = [0u8; 4096];
    while Instant::now() < until {
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => bytes.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    let text = String::from_utf8(bytes).unwrap();
    // The last line may be cut where the reading stopped.
    let whole = text.rfind('\n').map_or("", |i| &text[..=i]);
    whole.lines().map(str::to_string).collect()
}

fn checksum_ok(line: &str) -> bool {
    let Some((body, sum)) = line.trim_start_matches('$').split_once('*') else {
        return false;
    };
    let x = body.bytes().fold(0u8, |a, b| a ^ b);
    format!("{x:02X}") == sum.trim_end()
}

fn kind(line: &str) -> &str {
    &line[3..6]
}

fn fields(line: &str) -> Vec<&str> {
    line.split('*').next().unwrap().split(',').collect()
}

fn degrees(ddmm: &str, hemisphere: &str) -> f64 {
    let v: f64 = ddmm.parse().unwrap();
    let d = (v / 100.0).trunc();
    let deg = d + (v - 100.0 * d) / 60.0;
    if hemisphere == "S" || hemisphere == "W" {
        -deg
    } else {
        deg
    }
}

/// (x, y, e_y) of every row of the run's trajectory.
fn track(out: &Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (x, y, e) = (col("x_m"), col("y_m"), col("e_y_m"));
    lines
        .map(|l| {
            let c: Vec<f64> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            [c[x], c[y], c[e]]
        })
        .collect()
}

#[test]
fn a_chart_plotter_sees_the_ship_of_the_trajectory_and_its_track() {
    let port = free_tcp_port();
    let out = temp_dir("nmea-plotter");
    let addr = format!("127.0.0.1:{port}");
    let child = start_run(
        &[
            "--scenario",
            "scenarios/north-sea-route.toml",
            "--controller",
            "helm",
            "--duration-s",
            "14",
            "--realtime-factor",
            "1",
            "--nmea-tcp",
            &addr,
        ],
        &out,
        &prefix("nmeaplot"),
    );
    let lines = read_for(connect(port), 8.0);
    finish_ok(child, Duration::from_secs(90));
    assert!(
        lines.iter().all(|l| checksum_ok(l) && l.len() <= 80),
        "{lines:#?}"
    );
    let count = |k: &str| lines.iter().filter(|l| kind(l) == k).count();
    for k in ["RMC", "GGA", "VTG", "HDT", "ROT", "RSA", "XTE", "APB"] {
        assert!(count(k) >= 4, "{k}: {} in {lines:#?}", count(k));
    }
    assert!(count("RMC") <= 10, "one round a second: {}", count("RMC"));
    let s = Scenario::load(&common::root().join("scenarios/north-sea-route.toml")).unwrap();
    let (lat0, lon0) = s.chart_origin().unwrap();
    let frame = LocalFrame::new(lat0, lon0);
    let rows = track(&out);
    for pair in lines.windows(7).filter(|w| kind(&w[0]) == "RMC") {
        let f = fields(&pair[0]);
        assert_eq!(
            (f[2], f[12]),
            ("A", "S"),
            "a simulated ship says so: {}",
            pair[0]
        );
        let (n, e) = frame.to_north_east(degrees(f[3], f[4]), degrees(f[5], f[6]));
        // The row of the trajectory the ship was at (within a tick's travel).
        let near = rows
            .iter()
            .min_by(|a, b| {
                let d = |r: &[f64; 3]| (r[0] - n).hypot(r[1] - e);
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        assert!(
            (near[0] - n).hypot(near[1] - e) < 2.0,
            "{}: {n} {e}",
            pair[0]
        );
        let Some(xte) = pair.iter().find(|l| kind(l) == "XTE") else {
            continue;
        };
        let x = fields(xte);
        let told = x[3].parse::<f64>().unwrap() * 1852.0;
        assert!(
            (told - near[2].abs()).abs() < 3.0,
            "{xte}: row e_y {}",
            near[2]
        );
        assert_eq!(x[4], if near[2] > 0.0 { "L" } else { "R" }, "{xte}");
    }
    let apb = lines.iter().find(|l| kind(l) == "APB").unwrap();
    assert_eq!(fields(apb)[10], "WP2", "{apb}");
    let log = std::fs::read_to_string(out.join("processes.log")).unwrap();
    assert!(log.contains("1 clients served"), "{log}");
}

/// `supervisor run` of north-sea-route in real time for `seconds`, with `extra`.
fn real_time_run(out: &Path, p: &str, seconds: &str, extra: &[&str]) -> std::process::Child {
    let mut args = vec![
        "--scenario",
        "scenarios/north-sea-route.toml",
        "--duration-s",
        seconds,
        "--realtime-factor",
        "1",
    ];
    args.extend_from_slice(extra);
    start_run(&args, out, p)
}

/// `supervisor nmea-server` on the run under `p`, listening on `port`.
fn server(p: &str, port: u16, extra: &[&str]) -> std::process::Child {
    supervisor()
        .args(["nmea-server", "--prefix", p, "--listen"])
        .arg(format!("127.0.0.1:{port}"))
        .args(extra)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

/// The arrival time of each `RMC` a client reads in `for_s`.
fn rmc_arrivals(s: &mut TcpStream, for_s: f64) -> Vec<Instant> {
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let until = Instant::now() + Duration::from_secs_f64(for_s);
    let mut seen = Vec::new();
    let mut buf = [0u8; 4096];
    while Instant::now() < until {
        if let Ok(n) = s.read(&mut buf) {
            let text = String::from_utf8_lossy(&buf[..n]);
            seen.extend(text.matches("RMC,").map(|_| Instant::now()));
        }
    }
    seen
}

#[test]
fn a_plotter_sees_the_data_stop_when_the_loop_stops_not_an_old_position_as_new() {
    use nix::sys::signal::{kill, Signal};
    use nix::unistd::Pid;
    let port = free_tcp_port();
    let out = temp_dir("nmea-stale");
    let p = prefix("nmeastale");
    // The supervisor waits out the frozen plant instead of ending the run.
    let wait = [
        "--hang-periods",
        "100000",
        "--heartbeat-timeout-ms",
        "60000",
    ];
    let run = real_time_run(&out, &p, "14", &wait);
    let server = server(&p, port, &["--rate-hz", "10", "--stale-s", "0.5"]);
    let mut c = connect(port);
    assert!(rmc_arrivals(&mut c, 2.0).len() >= 2, "never spoke");
    // Frozen for less than the loop's own peer timeout (5 s), so it carries on.
    let plant = Pid::from_raw(common::pid_when_running("plant-proc", &p));
    kill(plant, Signal::SIGSTOP).unwrap();
    let stopped = Instant::now();
    let during = rmc_arrivals(&mut c, 3.0);
    kill(plant, Signal::SIGCONT).unwrap();
    let after = rmc_arrivals(&mut c, 2.0);
    finish_ok(run, Duration::from_secs(90));
    let o = common::watchdog(server, Duration::from_secs(30));
    let said = String::from_utf8_lossy(&o.stderr);
    // Within --stale-s of the last state's stamp and a round, then silence
    // where 17 rounds would have been.
    let late: Vec<f64> = during
        .iter()
        .map(|t| t.duration_since(stopped).as_secs_f64())
        .filter(|s| *s > 1.3)
        .collect();
    assert!(
        late.is_empty(),
        "RMC went on {late:?} s after the loop stopped"
    );
    assert!(after.len() >= 2, "never spoke again: {}", after.len());
    assert!(
        said.contains("no state from the loop for 0.5 s") && said.contains("from the loop again"),
        "{said}"
    );
}

/// A client socket whose receive buffer is as small as the kernel allows, so
/// that reading nothing fills it at once.
fn small_client(port: u16) -> TcpStream {
    use nix::sys::socket::{connect, setsockopt, socket, sockopt, AddressFamily};
    use nix::sys::socket::{SockFlag, SockType, SockaddrIn};
    let fd = socket(
        AddressFamily::Inet,
        SockType::Stream,
        SockFlag::empty(),
        None,
    )
    .unwrap();
    setsockopt(&fd.as_fd(), sockopt::RcvBuf, &1024).unwrap();
    let to: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let SocketAddr::V4(v4) = to else {
        unreachable!()
    };
    connect(std::os::fd::AsRawFd::as_raw_fd(&fd), &SockaddrIn::from(v4)).unwrap();
    TcpStream::from(fd)
}

#[test]
fn a_client_that_reads_nothing_is_cut_off_and_holds_up_nobody() {
    let port = free_tcp_port();
    let out = temp_dir("nmea-stuck");
    let p = prefix("nmeastuck");
    let run = real_time_run(&out, &p, "16", &[]);
    let server = server(
        &p,
        port,
        &[
            "--rate-hz",
            "20",
            "--client-buffer-bytes",
            "1024",
            "--stall-s",
            "2",
            "--max-clients",
            "3",
        ],
    );
    let good = connect(port);
    let good_port = good.local_addr().unwrap().port();
    let mut stuck = small_client(port);
    // A client that sends without end (nothing it sends is read as a command).
    let mut chatty = TcpStream::connect(("127.0.0.1", port)).unwrap();
    let flood = std::thread::spawn(move || {
        let junk = [b'$'; 4096];
        let until = Instant::now() + Duration::from_secs(6);
        while Instant::now() < until && std::io::Write::write_all(&mut chatty, &junk).is_ok() {}
    });
    // One more than --max-clients (the three above) is closed at once.
    let mut extra = TcpStream::connect(("127.0.0.1", port)).unwrap();
    extra
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let mut nothing = Vec::new();
    assert_eq!(extra.read_to_end(&mut nothing).unwrap(), 0);
    let lines = read_for(good, 7.0);
    flood.join().unwrap();
    // The server runs at idle priority: a loaded machine gives it fewer
    // rounds, but the client that reads loses none of them.
    let rounds = lines.iter().filter(|l| kind(l) == "RMC").count();
    assert!(rounds >= 10, "{rounds} rounds in 7 s");
    // The stuck client gets what was in its buffers, then the end.
    stuck
        .set_read_timeout(Some(Duration::from_secs(3)))
        .unwrap();
    let mut got = Vec::new();
    let end = stuck.read_to_end(&mut got);
    assert!(
        end.is_ok(),
        "never cut off: {end:?} after {} bytes",
        got.len()
    );
    assert!(
        got.len() < 16_384,
        "{} bytes reached a client that read nothing",
        got.len()
    );
    finish_ok(run, Duration::from_secs(90));
    let o = common::watchdog(server, Duration::from_secs(30));
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{said}");
    assert!(said.contains("took nothing for 2 s"), "{said}");
    let good_left = said
        .lines()
        .find(|l| l.contains(&format!(":{good_port} left")))
        .unwrap_or_else(|| panic!("{said}"));
    assert!(good_left.contains("; 0 lines lost)"), "{good_left}");
    // The stuck client, and the chatty one if it too filled its buffers.
    assert!(
        said.contains("3 clients served")
            && (said.contains("1 disconnected") || said.contains("2 disconnected"))
            && said.contains("1 refused as too many"),
        "{said}"
    );
}

/// `supervisor run` on `scenario` with `--nmea-tcp addr`: refused, and what it said.
fn refused_run(scenario: &str, addr: &str, out: &Path) -> String {
    let o = supervisor()
        .args(["run", "--scenario", scenario, "--nmea-tcp", addr])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(!out.join("summary.json").exists());
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn what_cannot_be_served_is_refused_before_anything_starts() {
    let port = free_tcp_port();
    let out = temp_dir("nmea-refused");
    let addr = format!("127.0.0.1:{port}");
    // A simulated ship without a route file is nowhere on a chart.
    let said = refused_run("scenarios/paper-retuned.toml", &addr, &out.join("a"));
    assert!(said.contains("--nmea-origin LAT,LON"), "{said}");
    // An address already taken.
    let _taken = TcpListener::bind(&addr).unwrap();
    let said = refused_run("scenarios/north-sea-route.toml", &addr, &out.join("b"));
    assert!(said.contains("cannot listen there"), "{said}");
    let o = supervisor()
        .args(["nmea-server", "--rate-hz", "100", "--wait-s", "0"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && said.contains("--rate-hz"), "{said}");
}
