#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The bridge's live inputs, each with a real socket or terminal: sentences sent
//! by UDP, by a TCP server, and through a pseudo-terminal as a serial port reach
//! the states (`plant-proc bridge --input ... --dump-csv`).

use std::io::{Read, Write};
use std::net::{TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn framed(body: &str) -> String {
    format!("${body}*{:02X}\r\n", body.bytes().fold(0u8, |a, b| a ^ b))
}

/// One second of a ship at 52.85 N 5.31 E heading 230 deg: GGA, VTG and ten HDT.
fn second() -> Vec<String> {
    let mut v = vec![
        framed("GPGGA,120000,5251.0000,N,00518.6000,E,1,12,0.6,0,M,0,M,,"),
        framed("GPVTG,231.0,T,,M,5.0,N,9.3,K,A"),
    ];
    v.extend((0..10).map(|_| framed("HEHDT,230.0,T")));
    v
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("helmsman-input-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bridge(input: &str, csv: &Path, extra: &[&str]) -> Child {
    bridge_for("3", input, csv, extra)
}

fn bridge_for(seconds: &str, input: &str, csv: &Path, extra: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_plant-proc"))
        .args([
            "bridge",
            "--input",
            input,
            "--duration-s",
            seconds,
            "--dump-csv",
        ])
        .arg(csv)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(mut child: Child) -> Output {
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("watchdog: the bridge did not stop");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The states heard a ship: some row has the position and the heading sent.
fn heard(csv: &Path, o: &Output) {
    let text = std::fs::read_to_string(csv).unwrap();
    let hit = text.lines().skip(1).any(|l| {
        let c: Vec<&str> = l.split(',').collect();
        c[1].parse::<f64>().is_ok_and(|a| (a - 52.85).abs() < 1e-6)
            && c[2].parse::<f64>().is_ok_and(|o| (o - 5.31).abs() < 1e-6)
            && c[5].parse::<f64>().is_ok_and(|h| (h - 230.0).abs() < 1e-3)
    });
    assert!(
        hit,
        "{text}\nstdout: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("lines"),
        "a status line every second"
    );
}

#[test]
fn udp_datagrams_reach_the_states() {
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = temp("udp");
    let csv = dir.join("udp.csv");
    let child = bridge(&format!("udp:{port}"), &csv, &[]);
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    for _ in 0..20 {
        // Several sentences per datagram, as multiplexers send them.
        tx.send_to(second().concat().as_bytes(), ("127.0.0.1", port))
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    heard(&csv, &finish(child));
}

#[test]
fn a_tcp_server_is_greeted_and_read() {
    let server = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = server.local_addr().unwrap().port();
    let dir = temp("tcp");
    let settings = dir.join("settings.toml");
    std::fs::write(
        &settings,
        "tcp_greeting = '?WATCH={\"enable\":true,\"nmea\":true}'\n",
    )
    .unwrap();
    let csv = dir.join("tcp.csv");
    let child = bridge(
        &format!("tcp:127.0.0.1:{port}"),
        &csv,
        &["--settings", settings.to_str().unwrap()],
    );
    let (mut conn, _) = server.accept().unwrap();
    let mut greeting = [0u8; 64];
    conn.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let n = conn.read(&mut greeting).unwrap();
    assert!(
        String::from_utf8_lossy(&greeting[..n]).starts_with("?WATCH={"),
        "gpsd's watch"
    );
    for _ in 0..20 {
        for l in second() {
            conn.write_all(l.as_bytes()).unwrap();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    heard(&csv, &finish(child));
}

#[test]
fn a_serial_port_is_read_through_a_pseudo_terminal() {
    let pty = nix::pty::openpty(None, None).unwrap();
    let slave = std::fs::read_link(format!(
        "/proc/self/fd/{}",
        std::os::fd::AsRawFd::as_raw_fd(&pty.slave)
    ))
    .unwrap();
    let dir = temp("serial");
    let csv = dir.join("serial.csv");
    let child = bridge(&format!("serial:{}@4800", slave.display()), &csv, &[]);
    let mut master = std::fs::File::from(pty.master);
    std::thread::sleep(Duration::from_millis(300));
    for _ in 0..20 {
        for l in second() {
            master.write_all(l.as_bytes()).unwrap();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    heard(&csv, &finish(child));
}

/// The peak resident memory of process `pid` (kB), from `/proc/PID/status`.
fn peak_rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// A TCP sender that streams 128 MiB without a newline, then good sentences: the
/// line is cut and counted as too long, the bridge's memory stays far below what
/// it was sent, and the sentences after it are read.
#[test]
fn a_stream_without_newlines_is_cut_and_memory_stays_bounded() {
    let server = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = server.local_addr().unwrap().port();
    let dir = temp("no-newlines");
    let csv = dir.join("tcp.csv");
    // Long enough to still be reading when a loaded machine has sent it all.
    let child = bridge_for("8", &format!("tcp:127.0.0.1:{port}"), &csv, &[]);
    let (mut conn, _) = server.accept().unwrap();
    let block = vec![b'A'; 1 << 20];
    for _ in 0..128 {
        conn.write_all(&block).unwrap();
    }
    conn.write_all(b"\r\n").unwrap();
    for _ in 0..10 {
        for l in second() {
            conn.write_all(l.as_bytes()).unwrap();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let peak_kb = peak_rss_kb(child.id());
    let o = finish(child);
    assert!(peak_kb < 48 * 1024, "peak resident {peak_kb} kB");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("1 too long"), "{stdout}");
    heard(&csv, &o);
}

/// The local address a UDP socket on `port` is bound to, from `/proc/net/udp`
/// (hex, as the kernel writes it).
fn udp_bound_address(port: u16) -> Option<String> {
    let table = std::fs::read_to_string("/proc/net/udp").unwrap();
    let needle = format!(":{port:04X}");
    table.lines().skip(1).find_map(|l| {
        let local = l.split_whitespace().nth(1)?;
        local.ends_with(&needle).then(|| local.to_string())
    })
}

/// By default a UDP input listens on loopback only, and with `allowed_senders`
/// it takes datagrams from those senders only: a second loopback address's are
/// dropped and counted, and the allowed sender's reach the states.
#[test]
fn udp_listens_on_loopback_and_takes_only_the_allowed_senders() {
    let port = UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = temp("udp-senders");
    let settings = dir.join("settings.toml");
    std::fs::write(&settings, "allowed_senders = [\"127.0.0.1\"]\n").unwrap();
    let csv = dir.join("udp.csv");
    let child = bridge(
        &format!("udp:{port}"),
        &csv,
        &["--settings", settings.to_str().unwrap()],
    );
    let t = Instant::now();
    let bound = loop {
        if let Some(a) = udp_bound_address(port) {
            break a;
        }
        assert!(t.elapsed() < Duration::from_secs(10), "no socket on {port}");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(bound, format!("0100007F:{port:04X}"), "127.0.0.1 only");
    let good = UdpSocket::bind("127.0.0.1:0").unwrap();
    let stranger = UdpSocket::bind("127.0.0.2:0").unwrap();
    for _ in 0..20 {
        let lie = framed("GPGGA,120000,1000.0000,N,01000.0000,E,1,12,0.6,0,M,0,M,,");
        stranger
            .send_to(lie.as_bytes(), ("127.0.0.1", port))
            .unwrap();
        good.send_to(second().concat().as_bytes(), ("127.0.0.1", port))
            .unwrap();
        std::thread::sleep(Duration::from_millis(100));
    }
    let o = finish(child);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("; 20 datagrams from senders not allowed"),
        "{stdout}"
    );
    heard(&csv, &o);
}

/// A device or a folder given as a replay is refused at once: a replay is read
/// whole, and `/dev/zero` never ends (it grew the bridge to 5.3 GB in 20 s).
#[test]
fn a_device_or_a_folder_as_a_replay_is_refused_at_once() {
    let dir = temp("replay-devices");
    for file in [Path::new("/dev/zero"), dir.as_path()] {
        let csv = dir.join("out.csv");
        let child = Command::new(env!("CARGO_BIN_EXE_plant-proc"))
            .args(["bridge", "--speed", "max", "--replay"])
            .arg(file)
            .arg("--dump-csv")
            .arg(&csv)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t = Instant::now();
        let mut child = child;
        while child.try_wait().unwrap().is_none() {
            if t.elapsed() > Duration::from_secs(20) {
                let _ = child.kill();
                panic!("watchdog: the bridge kept reading {}", file.display());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("not a regular file"), "{stderr}");
    }
}

/// A real log with one sentence whose time of day is six hours ahead: the replay
/// says its clock jumped and stays as long as the log is (143 s of bundg), where it
/// once became six hours of states (a 546 MB dump).
#[test]
fn a_replay_whose_clock_jumps_stays_as_long_as_the_log() {
    let Some(dir) = std::env::var_os("HELMSMAN_NMEA_DIR")
        .map(PathBuf::from)
        .or_else(|| Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/nmea")))
        .filter(|d| d.join("bundg_zeus_9.log").is_file())
    else {
        eprintln!(
            "SKIP: no ../shared/data/nmea/bundg_zeus_9.log; the clock-jump replay is not tested"
        );
        return;
    };
    let text = std::fs::read_to_string(dir.join("bundg_zeus_9.log")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with("$GPGGA,0948"))
        .unwrap();
    let f: Vec<&str> = lines[at].split('*').next().unwrap().split(',').collect();
    let hour: u32 = f[1][..2].parse().unwrap();
    let body = format!("GPGGA,{:02}{},{}", hour + 6, &f[1][2..], f[2..].join(","));
    lines.insert(at + 1, framed(&body).trim_end().to_string());
    let d = temp("clock-jump");
    let log = d.join("jump.log");
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let csv = d.join("jump.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_plant-proc"))
        .args(["bridge", "--speed", "max", "--replay"])
        .arg(&log)
        .arg("--dump-csv")
        .arg(&csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("the log's clock jumped 2 time(s)"),
        "{stdout}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert!(rows < 1600, "{rows} rows for a 143 s log");
}
