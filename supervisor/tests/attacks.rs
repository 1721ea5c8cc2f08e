#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! Regression tests of attacks on a running loop from the same machine: a second
//! run into the same output folder, a terminal or pipe that stops taking output,
//! and planted management segments that once made the start-up sweep wait for ever.

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{prefix, start_run, temp_dir};

/// Waits until `out/trajectory.csv` has `rows` lines.
fn wait_for_rows(out: &std::path::Path, rows: usize) {
    let t = Instant::now();
    while std::fs::read_to_string(out.join("trajectory.csv")).map_or(0, |t| t.lines().count())
        < rows
    {
        assert!(t.elapsed() < Duration::from_secs(20), "no rows");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_second_run_into_the_same_folder_is_refused() {
    let out = temp_dir("out-lock");
    let first = start_run(&["--duration-s", "200"], &out, &prefix("lock1"));
    wait_for_rows(&out, 20);
    let second = start_run(&["--duration-s", "200"], &out, &prefix("lock2"));
    let o = common::watchdog(second, Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("is being written by another run"),
        "{stderr}"
    );
    common::finish_ok(first, Duration::from_secs(60));
    // The first run's records are whole: one header, one row per period, in order.
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    assert_eq!(rows.len(), 2000);
    assert!(rows.windows(2).all(|w| w[1].t_s > w[0].t_s));
}

/// A pipe whose buffer is already full and that nobody reads: every write to it
/// blocks, as a terminal stopped with Ctrl-S or a stalled ssh session does. A
/// thread fills it through its own copy of the write end, until its writes stop
/// going through (it then waits there until the reader is closed).
fn full_pipe() -> (std::os::fd::OwnedFd, std::os::fd::OwnedFd) {
    use std::io::Write;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Arc;
    let (r, w) = nix::unistd::pipe().unwrap();
    let mut filler = std::fs::File::from(w.try_clone().unwrap());
    let written = Arc::new(AtomicUsize::new(0));
    let counter = written.clone();
    std::thread::spawn(move || {
        let block = [b'x'; 512];
        while filler.write_all(&block).is_ok() {
            counter.fetch_add(block.len(), Ordering::Relaxed);
        }
    });
    let mut last = usize::MAX;
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let now = written.load(Ordering::Relaxed);
        if now == last && now > 0 {
            return (r, w);
        }
        last = now;
    }
}

/// Supervision goes on while stderr takes nothing: the run ends on its own with
/// every row written, and the progress lines it could not write are counted. Before
/// the fix the supervisor stopped at its first status line.
#[test]
fn a_stopped_terminal_does_not_stop_supervision() {
    let out = temp_dir("full-stderr");
    let (reader, writer) = full_pipe();
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap();
    let child = common::supervisor()
        .args([
            "run",
            "--duration-s",
            "200",
            "--status-every-s",
            "0.01",
            "--bin-dir",
        ])
        .arg(bin_dir)
        .arg("--out")
        .arg(&out)
        .args(["--prefix", &prefix("fullerr")])
        .stdout(Stdio::piped())
        .stderr(Stdio::from(writer))
        .spawn()
        .unwrap();
    // The summary is written once the loop has been stopped and its records are
    // on disk; the process itself may then wait on stderr for its last words.
    let t = Instant::now();
    while !out.join("summary.json").is_file() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "supervision stopped: no summary after 60 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Closing the reader lets those last writes fail instead of wait.
    drop(reader);
    common::watchdog(child, Duration::from_secs(30));
    let s = common::summary(&out);
    assert_eq!(s["periods_completed"], 2000, "{s}");
    assert!(s["status_lines_dropped"].as_u64().unwrap() > 0, "{s}");
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    assert_eq!(rows.len(), 2000);
}

/// A pid no process has now: an automatic prefix with it belongs to a dead run.
fn dead_pid() -> u32 {
    let max: u32 = std::fs::read_to_string("/proc/sys/kernel/pid_max")
        .map_or(32768, |t| t.trim().parse().unwrap_or(32768));
    (1000..max)
        .rev()
        .find(|p| !std::path::Path::new(&format!("/proc/{p}")).exists())
        .unwrap()
}

/// Management segments planted under a dead run's name (anyone can create one):
/// an empty one of this user, and, as root, one of another user. The next run's
/// start-up sweep leaves both alone without opening them, says so, and the run
/// goes on; before the fix the empty one made it wait inside iceoryx2 for ever.
#[test]
fn planted_management_segments_never_block_the_next_run() {
    let pid = dead_pid();
    let name = |digits: &str| {
        format!("/dev/shm/hm{pid}x{digits}_9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt")
    };
    let empty = name("100000000001");
    std::fs::write(&empty, b"").unwrap();
    let foreign = name("100000000002");
    std::fs::write(&foreign, [0u8; 64]).unwrap();
    let as_other_user = std::os::unix::fs::chown(&foreign, Some(65534), Some(65534)).is_ok();
    if !as_other_user {
        eprintln!("SKIP: not root, the segment of another user is not planted");
        let _ = std::fs::remove_file(&foreign);
    }
    let out = temp_dir("planted-sweep");
    let run = start_run(&["--duration-s", "10"], &out, &prefix("plsweep"));
    let o = common::watchdog(run, Duration::from_secs(60));
    let _ = std::fs::remove_file(&empty);
    let _ = std::fs::remove_file(&foreign);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("{empty} is empty; left alone")),
        "{stderr}"
    );
    if as_other_user {
        assert!(
            stderr.contains(&format!("{foreign} belongs to user 65534")),
            "{stderr}"
        );
    }
}

/// SIGTERM is a stop for every process (exit code 1, as docs/faults.md says), not a
/// lost peer (4): iceoryx2 reports a signal once, and the controller asked twice.
#[test]
fn sigterm_stops_the_controller_and_the_observer_with_exit_code_1() {
    use nix::sys::signal::{kill, Signal};
    use nix::unistd::Pid;
    let out = temp_dir("sigterm-codes");
    let p = prefix("sigterm");
    let run = start_run(&["--duration-s", "300"], &out, &p);
    let controller = common::pid_when_running("control-proc", &p);
    let observer = common::pid_when_running("observer-proc", &p);
    wait_for_rows(&out, 100);
    kill(Pid::from_raw(controller), Signal::SIGTERM).unwrap();
    kill(Pid::from_raw(observer), Signal::SIGTERM).unwrap();
    let o = common::watchdog(run, Duration::from_secs(60));
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s = common::summary(&out);
    assert_eq!(s["exit_codes"]["controller"], 1, "{s}");
    assert_eq!(s["exit_codes"]["observer"], 1, "{s}");
}
