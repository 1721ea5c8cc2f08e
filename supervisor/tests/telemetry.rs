#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The ship told to the shore over zenoh, with real processes: `supervisor run
//! --telemetry` beside `supervisor watch --connect`, on this machine's loopback
//! and across two network namespaces joined by a virtual cable that is cut and
//! mended while the loop runs.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{
    finish_ok, free_tcp_port, prefix, start_run, summary, supervisor, temp_dir, watchdog,
};

/// The lines of `child`'s standard output as they come, each with its arrival.
fn lines_of(child: &mut Child) -> mpsc::Receiver<(Instant, String)> {
    let out = child.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines().map_while(Result::ok) {
            if tx.send((Instant::now(), line)).is_err() {
                break;
            }
        }
    });
    rx
}

/// (states, lost, p99 age in ms) from a plain line's remote part.
fn remote_counts(line: &str) -> Option<(u64, u64, Option<f64>)> {
    let rest = &line[line.find("remote ")?..];
    let (_, rest) = rest.split_once(": ")?;
    let mut words = rest.split_whitespace();
    let states = words.next()?.parse().ok()?;
    let lost = rest
        .split_once("lost ")?
        .1
        .split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()?;
    let p99 = rest
        .split_once(" p99 ")
        .and_then(|(_, r)| r.split_whitespace().next()?.parse().ok());
    Some((states, lost, p99))
}

/// The loop's deadline misses a plain line shows.
fn misses(line: &str) -> Option<u64> {
    line.split_once("  misses ")?
        .1
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn shore(wait_s: &str, args: &[&str]) -> Child {
    supervisor()
        .arg("watch")
        .args(["--plain", "--every-s", "0.25", "--wait-s", wait_s])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

#[test]
fn the_shore_sees_the_ship_over_zenoh_and_its_summary_at_the_end() {
    let port = free_tcp_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = temp_dir("telemetry-loopback");
    let p = prefix("tlo");
    let mut view = shore("60", &["--connect", &endpoint, "--ship", "loopback-1"]);
    let lines = lines_of(&mut view);
    // Asked for by the scenario's [telemetry] table, not the command line.
    let table = format!("telemetry = {{ listen = [\"{endpoint}\"], ship = \"loopback-1\" }}");
    let run = start_run(
        &[
            "--duration-s",
            "120",
            "--realtime-factor",
            "10",
            "--set",
            &table,
        ],
        &out,
        &p,
    );
    finish_ok(run, Duration::from_secs(120));
    let v = watchdog(view, Duration::from_secs(60));
    let text: Vec<String> = lines.try_iter().map(|(_, l)| l).collect();
    let all = text.join("\n");
    assert!(
        v.status.success(),
        "{all}\n{}",
        String::from_utf8_lossy(&v.stderr)
    );
    // The view ends because the run's summary came, and says so.
    assert!(all.contains("the ship's run has ended"), "{all}");
    let last = text.iter().rev().find_map(|l| remote_counts(l)).unwrap();
    // 12 s of wall time at 10 states a second, none lost on loopback.
    assert!(last.0 >= 80, "{} states: {all}", last.0);
    assert_eq!(last.1, 0, "{all}");
    // It showed the run's own numbers: the state's time and the pilot-less run.
    assert!(text.iter().any(|l| l.contains("watch: t ")), "{all}");
    let log = std::fs::read_to_string(out.join("telemetry.log")).unwrap();
    assert!(log.contains("as helmsman/loopback-1/"), "{log}");
    assert!(log.contains("dropped at the queue"), "{log}");
    assert_eq!(summary(&out)["stop_reason"]["reason"], "finished");
}

#[test]
fn a_telemetry_that_cannot_work_is_refused_before_the_run_starts() {
    let out = temp_dir("telemetry-refused");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    for (args, says) in [
        (vec!["--telemetry", "nonsense"], "is not a zenoh endpoint"),
        (
            vec![
                "--telemetry",
                "tcp/127.0.0.1:7447",
                "--telemetry-ship",
                "a/b",
            ],
            "--telemetry-ship",
        ),
        (
            vec![
                "--telemetry",
                "tcp/127.0.0.1:7447",
                "--telemetry-rate-hz",
                "0",
            ],
            "--telemetry-rate-hz",
        ),
        (
            vec!["--telemetry", &*format!("tcp/127.0.0.1:{port}")],
            "cannot listen there",
        ),
        (vec!["--set", "telemetry = { rate_hz = 5.0 }"], "telemetry.listen"),
        (
            vec![
                "--set",
                "telemetry = { listen = [\"tcp/127.0.0.1:7447\"], remote_command_key_file = \"nowhere.key\" }",
            ],
            "telemetry.remote_command_key_file",
        ),
    ] {
        let mut a = vec!["--duration-s", "5"];
        a.extend(args.iter().map(|s| &**s));
        let o = watchdog(start_run(&a, &out, &prefix("tre")), Duration::from_secs(30));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(says), "{args:?}: {err}");
    }
    let v = watchdog(
        shore("1", &["--connect", "tcp/127.0.0.1:1"]),
        Duration::from_secs(30),
    );
    let err = String::from_utf8_lossy(&v.stderr);
    assert!(
        !v.status.success() && err.contains("no ship's telemetry came"),
        "{err}"
    );
    drop(taken);
}

/// A key file only its owner may read.
fn key_file(dir: &Path, name: &str, key: &str) -> std::path::PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let f = dir.join(name);
    std::fs::write(&f, key).unwrap();
    std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
    f
}

/// `supervisor pilot` from shore to the ship `ship` at `endpoint`.
fn from_shore(endpoint: &str, ship: &str, args: &[&str]) -> std::process::Output {
    let child = supervisor()
        .args([
            "pilot",
            "--connect",
            endpoint,
            "--ship",
            ship,
            "--wait-s",
            "20",
        ])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    watchdog(child, Duration::from_secs(60))
}

fn said(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_command_from_shore_is_taken_only_under_the_ship_key_and_recorded_with_its_sender() {
    let port = free_tcp_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let out = temp_dir("telemetry-command");
    let keys = temp_dir("telemetry-keys");
    let ship_key = key_file(&keys, "ship.key", "a-shared-secret-of-the-ship-1\n");
    let wrong = key_file(&keys, "wrong.key", "a-guessed-secret-of-the-ship-2");
    let run = start_run(
        &[
            "--scenario",
            "scenarios/north-sea-pilot.toml",
            "--set",
            "pilot.actions = []",
            "--duration-s",
            "300",
            "--realtime-factor",
            "10",
            "--telemetry",
            &endpoint,
            "--telemetry-ship",
            "mv-cmd",
            "--telemetry-command-key",
            &ship_key.to_string_lossy(),
        ],
        &out,
        &prefix("tcm"),
    );
    let status = from_shore(&endpoint, "mv-cmd", &["status"]);
    assert!(
        status.status.success() && said(&status).contains("mode: standby"),
        "{}",
        said(&status)
    );
    // No key, the wrong key: nothing reaches the pilot.
    let o = from_shore(&endpoint, "mv-cmd", &["heading", "90"]);
    assert!(
        !o.status.success() && said(&o).contains("needs the ship's access key"),
        "{}",
        said(&o)
    );
    let k = wrong.to_string_lossy();
    let o = from_shore(
        &endpoint,
        "mv-cmd",
        &["--key", &k, "--from", "intruder", "heading", "90"],
    );
    assert!(
        !o.status.success() && said(&o).contains("tag does not match"),
        "{}",
        said(&o)
    );
    // The right key: the pilot's own answer, and its refusals as they are.
    let k = ship_key.to_string_lossy();
    let o = from_shore(
        &endpoint,
        "mv-cmd",
        &["--key", &k, "--from", "office", "heading", "90"],
    );
    assert!(
        o.status.success() && said(&o).contains("accepted"),
        "{}",
        said(&o)
    );
    let o = from_shore(
        &endpoint,
        "mv-cmd",
        &["--key", &k, "--from", "office", "heading", "400"],
    );
    assert!(
        !o.status.success() && said(&o).contains("[0, 360)"),
        "{}",
        said(&o)
    );
    let status = from_shore(&endpoint, "mv-cmd", &["status"]);
    assert!(
        said(&status).contains("heading control, set 90.0 deg"),
        "{}",
        said(&status)
    );
    finish_ok(run, Duration::from_secs(120));
    let record = std::fs::read_to_string(out.join("remote-commands.jsonl")).unwrap();
    let lines: Vec<serde_json::Value> = record
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{record}");
    assert_eq!(lines[0]["from"], "intruder", "{record}");
    assert_eq!(lines[0]["passed"], false, "{record}");
    assert!(
        lines[1..]
            .iter()
            .all(|l| l["from"] == "office" && l["passed"] == true),
        "{record}"
    );
    // The loop's own record names where each command came from.
    let events = std::fs::read_to_string(out.join("events.jsonl")).unwrap();
    let remote = events
        .lines()
        .filter(|l| l.contains("a shore client over the telemetry's link"))
        .count();
    assert_eq!(remote, 2, "{events}");
}

/// Two network namespaces and the cable between them, removed when dropped.
struct Cable {
    ship: String,
    shore: String,
}

/// The ship's and the shore's addresses: TEST-NET-1, which no network routes.
const SHIP_IP: &str = "192.0.2.1";
const SHORE_IP: &str = "192.0.2.2";

fn ip(args: &[&str]) -> Result<(), String> {
    let o = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| e.to_string())?;
    if o.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&o.stderr).trim().to_string())
    }
}

impl Cable {
    fn lay() -> Result<Cable, String> {
        let id = std::process::id();
        let c = Cable {
            ship: format!("hmship{id}"),
            shore: format!("hmshore{id}"),
        };
        ip(&["netns", "add", &c.ship])?;
        ip(&["netns", "add", &c.shore])?;
        let (a, b) = (format!("hms{id}"), format!("hmr{id}"));
        ip(&["link", "add", &a, "type", "veth", "peer", "name", &b])?;
        ip(&["link", "set", &a, "netns", &c.ship])?;
        ip(&["link", "set", &b, "netns", &c.shore])?;
        for (ns, dev, addr) in [(&c.ship, &a, SHIP_IP), (&c.shore, &b, SHORE_IP)] {
            ip(&["-n", ns, "addr", "add", &format!("{addr}/24"), "dev", dev])?;
            ip(&["-n", ns, "link", "set", dev, "up"])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        Ok(c)
    }

    /// The ship's end of the cable up or down.
    fn set(&self, up: bool) {
        let dev = format!("hms{}", std::process::id());
        ip(&[
            "-n",
            &self.ship,
            "link",
            "set",
            &dev,
            if up { "up" } else { "down" },
        ])
        .unwrap();
    }

    /// `supervisor` with `args` inside namespace `ns`.
    fn supervisor_in(ns: &str, args: &[&str]) -> Child {
        let exe = Path::new(env!("CARGO_BIN_EXE_supervisor"));
        Command::new("ip")
            .args(["netns", "exec", ns])
            .arg(exe)
            .args(args)
            .current_dir(common::root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    }
}

impl Drop for Cable {
    fn drop(&mut self) {
        // The veth pair goes with the namespaces.
        let _ = ip(&["netns", "del", &self.ship]);
        let _ = ip(&["netns", "del", &self.shore]);
    }
}

#[test]
fn across_a_cut_cable_the_shore_view_comes_back_and_the_loop_misses_nothing_more() {
    let cable = match Cable::lay() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("SKIP: no network namespaces here ({e}): the cable test needs root");
            return;
        }
    };
    let endpoint = format!("tcp/{SHIP_IP}:7447");
    let out = temp_dir("telemetry-cable");
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let mut view = Cable::supervisor_in(
        &cable.shore,
        &[
            "watch",
            "--plain",
            "--every-s",
            "0.25",
            "--wait-s",
            "60",
            "--connect",
            &endpoint,
        ],
    );
    let lines = lines_of(&mut view);
    let p = prefix("tca");
    let run = Cable::supervisor_in(
        &cable.ship,
        &[
            "run",
            "--bin-dir",
            &bin_dir.to_string_lossy(),
            // In real time, 100 ms periods: a miss here would be the link's
            // doing, not a loaded test machine's.
            "--duration-s",
            "40",
            "--realtime-factor",
            "1",
            "--telemetry",
            &endpoint,
            "--out",
            &out.to_string_lossy(),
            "--prefix",
            &p,
        ],
    );
    let mut seen: Vec<(Instant, String)> = Vec::new();
    let mut wait_for = |what: &dyn Fn(&str) -> bool, limit_s: u64| -> (Instant, String) {
        let until = Instant::now() + Duration::from_secs(limit_s);
        while let Ok(l) = lines.recv_timeout(until.saturating_duration_since(Instant::now())) {
            seen.push(l.clone());
            if what(&l.1) {
                return l;
            }
        }
        let all: Vec<&str> = seen.iter().map(|l| l.1.as_str()).collect();
        panic!("not seen in {limit_s} s:\n{}", all.join("\n"));
    };
    // Ten seconds of a connected link: at the rate, nothing lost.
    let first = wait_for(&|l| remote_counts(l).is_some_and(|c| c.0 > 0), 60).0;
    let (_, before) = wait_for(&|_| first.elapsed() > Duration::from_secs(10), 20);
    let (states, lost, p99) = remote_counts(&before).unwrap();
    assert!(states >= 80, "{before}");
    assert_eq!(lost, 0, "lost while the link was up: {before}");
    eprintln!("link up 10 s: {states} states, p99 age {p99:?} ms");
    let misses_before = misses(&before).unwrap();
    cable.set(false);
    std::thread::sleep(Duration::from_secs(10));
    cable.set(true);
    let mended = Instant::now();
    let (back, note) = wait_for(&|l| l.contains("states again after"), 20);
    let recovery = back.duration_since(mended);
    eprintln!(
        "{note}; the view back {:.2} s after the cable",
        recovery.as_secs_f64()
    );
    // The view prints every 0.25 s, which is part of what is measured.
    assert!(recovery < Duration::from_secs(3), "{note}: {recovery:?}");
    let o = finish_ok(run, Duration::from_secs(120));
    drop(o);
    let v = watchdog(view, Duration::from_secs(60));
    assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
    let s = summary(&out);
    assert_eq!(s["stop_reason"]["reason"], "finished", "{s}");
    // The cut cost the loop nothing: no miss from just before it to the end.
    assert_eq!(s["deadline_misses"].as_u64(), Some(misses_before), "{s}");
}
