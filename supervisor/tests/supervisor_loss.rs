#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The supervisor killed with SIGKILL mid-run: its processes stop within a bounded
//! time (the kernel tells them, `PR_SET_PDEATHSIG`), the records up to then are on
//! disk, the bridge leaves the steering system on the safe rudder, and the next
//! supervisor removes what the dead one left in /dev/shm.

mod common;

use std::net::UdpSocket;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use common::{supervisor, temp_dir};

fn bin_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// A run with an automatic prefix (the kind the sweep cleans), writing into `out`.
fn start(out: &Path, extra: &[&str]) -> Child {
    supervisor()
        .arg("run")
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(["--duration-s", "600"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The loop processes still running for `out`, as their command lines.
fn children_of(out: &Path) -> Vec<String> {
    common::processes_of_run(out)
        .into_iter()
        .map(|(_, args)| args.join(" "))
        .collect()
}

fn wait_for(what: &str, limit: Duration, mut ok: impl FnMut() -> bool) {
    let t = Instant::now();
    while !ok() {
        assert!(t.elapsed() < limit, "{what} within {limit:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("trajectory.csv"))
        .map_or(0, |t| t.lines().count().saturating_sub(1))
}

#[test]
fn a_killed_supervisor_stops_its_processes_keeps_its_records_and_is_swept() {
    let out = temp_dir("killed");
    let mut sup = start(&out, &[]);
    let pid = sup.id();
    // The journal writes rows a few times a second.
    wait_for("rows on disk", Duration::from_secs(20), || rows(&out) > 200);
    assert_eq!(children_of(&out).len(), 3, "{:?}", children_of(&out));
    sup.kill().unwrap();
    sup.wait().unwrap();
    let killed = Instant::now();
    wait_for("the children to end", Duration::from_secs(3), || {
        children_of(&out).is_empty()
    });
    eprintln!("children ended {:?} after the SIGKILL", killed.elapsed());
    // Every row written is whole, and the events so far parse.
    let text = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let width = text.lines().next().unwrap().split(',').count();
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == width));
    for l in std::fs::read_to_string(out.join("events.jsonl"))
        .unwrap()
        .lines()
    {
        serde_json::from_str::<serde_json::Value>(l).unwrap();
    }
    // What it left in /dev/shm goes with the next run.
    let dead = format!("hm{pid}x");
    assert!(
        !common::shm_files(&dead).is_empty(),
        "the dead run left its management segment"
    );
    let next = temp_dir("after-killed");
    let o = common::finish_ok(
        common::start_run(&["--duration-s", "1"], &next, &common::prefix("afterkill")),
        Duration::from_secs(60),
    );
    assert!(
        common::shm_files(&dead).is_empty(),
        "{:?}",
        common::shm_files(&dead)
    );
    assert!(
        String::from_utf8_lossy(&o.stderr).contains(&dead),
        "the sweep is reported"
    );
}

#[test]
fn a_killed_supervisor_leaves_the_steering_system_on_the_safe_rudder() {
    let Some(log) = common::nmea_log("bundg_zeus_9.log", "the bridge's safe rudder") else {
        return;
    };
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(800)))
        .unwrap();
    let port = sock.local_addr().unwrap().port();
    let out = temp_dir("killed-bridge");
    let output = format!("bridge.output=\"udp:127.0.0.1:{port}\"");
    let input = format!("bridge.input=\"replay:{}\"", log.display());
    let mut sup = start(
        &out,
        &[
            "--scenario",
            "scenarios/bridge-replay.toml",
            "--set",
            &output,
            "--set",
            &input,
        ],
    );
    let mut buf = [0u8; 512];
    let mut orders = Vec::new();
    // Wait until it steers away from midships, then kill the supervisor.
    let t = Instant::now();
    while orders.last().is_none_or(|o: &f64| *o == 0.0) {
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "no steering order: {orders:?}"
        );
        if let Ok(n) = sock.recv(&mut buf) {
            let d = String::from_utf8_lossy(&buf[..n]).into_owned();
            orders.push(sensor_bridge::order::parse_order(d.lines().next().unwrap()).unwrap());
        }
    }
    sup.kill().unwrap();
    sup.wait().unwrap();
    while let Ok(n) = sock.recv(&mut buf) {
        let d = String::from_utf8_lossy(&buf[..n]).into_owned();
        orders.push(sensor_bridge::order::parse_order(d.lines().next().unwrap()).unwrap());
    }
    assert_eq!(
        orders.last(),
        Some(&0.0),
        "the last order is the safe rudder: {orders:?}"
    );
    wait_for("the bridge to end", Duration::from_secs(3), || {
        children_of(&out).is_empty()
    });
}

/// The supervisor stopped (SIGSTOP) for longer than its subscriber buffer holds:
/// the states published meanwhile are lost to it. The rows that come after the
/// gap are written to the end of the run, the gap is an event at the ship time it
/// ends, and rows plus lost states are the periods planned.
#[test]
fn a_supervisor_that_lost_states_writes_the_rows_after_the_gap() {
    let out = temp_dir("overflow");
    let p = common::prefix("overflow");
    // 20,000 periods of 1 ms; the stop spans 12,000 of them, the buffer holds 8,192.
    let child = common::start_run(&["--period-ms", "1", "--duration-s", "2000"], &out, &p);
    let supervisor = nix::unistd::Pid::from_raw(child.id() as i32);
    common::pid_when_running("plant-proc", &p);
    std::thread::sleep(Duration::from_millis(1500));
    nix::sys::signal::kill(supervisor, nix::sys::signal::Signal::SIGSTOP).unwrap();
    std::thread::sleep(Duration::from_millis(12_000));
    nix::sys::signal::kill(supervisor, nix::sys::signal::Signal::SIGCONT).unwrap();
    let o = common::watchdog(child, Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(5), "{stdout}");
    assert!(stdout.contains("NOT COMPLETED"), "{stdout}");
    let s = common::summary(&out);
    let lost = s["lost_states"].as_u64().unwrap();
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    assert!(lost > 1000, "{lost} states lost");
    assert_eq!(s["periods_completed"].as_u64(), Some(rows.len() as u64));
    assert_eq!(
        rows.len() as u64 + lost,
        s["periods_planned"].as_u64().unwrap()
    );
    // One gap in the rows, and it reaches the end of the run after it.
    let dt = 0.1;
    let gaps: Vec<(f64, f64)> = rows
        .windows(2)
        .filter(|w| w[1].t_s - w[0].t_s > 1.5 * dt)
        .map(|w| (w[0].t_s, w[1].t_s))
        .collect();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    assert!(rows.last().unwrap().t_s > 2000.0 - 2.0 * dt);
    let (before, after) = gaps[0];
    assert!(((after - before) / dt - 1.0 - lost as f64).abs() < 0.5);
    // The event marks where the gap ends and says how many states it took.
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let gap = events
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .find(|e| e["kind"] == "bad_state")
        .unwrap_or_else(|| panic!("no bad_state event: {events}"));
    assert!(
        (gap["ship_s"].as_f64().unwrap() - after).abs() < 1e-6,
        "{gap}"
    );
    assert!(
        gap["detail"]
            .as_str()
            .unwrap()
            .contains(&format!("{lost} state(s) never seen")),
        "{gap}"
    );
    assert!(stdout.contains("in no histogram"), "{stdout}");
}
