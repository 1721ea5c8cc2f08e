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
            orders.push(plant_proc::bridge::order::parse_order(d.lines().next().unwrap()).unwrap());
        }
    }
    sup.kill().unwrap();
    sup.wait().unwrap();
    while let Ok(n) = sock.recv(&mut buf) {
        let d = String::from_utf8_lossy(&buf[..n]).into_owned();
        orders.push(plant_proc::bridge::order::parse_order(d.lines().next().unwrap()).unwrap());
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
