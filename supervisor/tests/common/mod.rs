#![allow(dead_code, clippy::expect_used, clippy::unwrap_used)] // shared by several test files
//! Helpers for the tests that run the real process set: each test has its own
//! iceoryx2 prefix and output folder, and every child runs under a watchdog.

use std::net::{TcpListener, UdpSocket};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use control_proc::ControllerKind;
use plant_proc::Environment;
use scenario::Scenario;

pub(crate) fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Tests started in the background of a non-interactive shell (`cmd &`) inherit
/// SIGINT ignored, and so would every supervisor they start, which keeps an
/// ignored signal ignored as it keeps SIGHUP under `nohup`: a test that sends
/// SIGINT would then wait for nothing. A handler in this process, which exec
/// resets to the default in each child, undoes that, and is set only then (a
/// terminal's Ctrl-C still stops the tests).
fn sigint_reaches_the_children() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let ignored = status
            .lines()
            .find_map(|l| l.strip_prefix("SigIgn:"))
            .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
            .unwrap_or(0);
        let sigint = signal_hook::consts::SIGINT;
        if ignored & (1 << (sigint - 1)) != 0 {
            let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
            signal_hook::flag::register(sigint, flag).expect("a SIGINT handler");
        }
    });
}

pub(crate) fn supervisor() -> Command {
    sigint_reaches_the_children();
    let exe = Path::new(env!("CARGO_BIN_EXE_supervisor"));
    for b in ["plant-proc", "control-proc", "observer-proc"] {
        let p = exe.parent().unwrap().join(b);
        assert!(
            p.is_file(),
            "{} is missing: run the tests with `cargo test --workspace`",
            p.display()
        );
    }
    let mut c = Command::new(exe);
    c.current_dir(root());
    c
}

pub(crate) fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("helmsman-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A TCP port nobody listens on now.
pub(crate) fn free_tcp_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

pub(crate) fn prefix(tag: &str) -> String {
    format!("hmt{}{tag}", std::process::id())
}

/// Waits for `child` at most `limit`, killing it (and failing) past that.
pub(crate) fn watchdog(mut child: Child, limit: Duration) -> Output {
    let t = Instant::now();
    loop {
        if let Some(_status) = child.try_wait().unwrap() {
            return child.wait_with_output().unwrap();
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "watchdog: killed after {limit:?}\nstderr: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Starts `supervisor run` with `args`, writing into `out` under `prefix`.
pub(crate) fn start_run(args: &[&str], out: &Path, prefix: &str) -> Child {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap()
        .to_path_buf();
    supervisor()
        .arg("run")
        // Explicit: the test harness sets CARGO, which would otherwise make the
        // supervisor run a nested cargo build.
        .arg("--bin-dir")
        .arg(bin_dir)
        .args(args)
        .arg("--out")
        .arg(out)
        .args(["--prefix", prefix])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits for `child` under the watchdog and requires a successful exit.
pub(crate) fn finish_ok(child: Child, limit: Duration) -> Output {
    let o = watchdog(child, limit);
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The retuned scenario run offline for `duration_s`, through the same library code.
pub(crate) fn offline_rows(duration_s: f64) -> Vec<scenario::Row> {
    let scn = Scenario::load_with(
        &root().join("scenarios/paper-retuned.toml"),
        &[format!("duration_s = {duration_s:?}")],
    )
    .unwrap();
    let env = Environment::new(&scn.file.environment, &scn.ship, &scn.path).unwrap();
    scenario::closed_loop::simulate(
        &scn,
        ControllerKind::AfsmcFtdo,
        env,
        Default::default(),
        |_| {},
    )
    .unwrap()
}

pub(crate) fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The names of `prefix`'s files in `/dev/shm`.
pub(crate) fn shm_files(prefix: &str) -> Vec<String> {
    rt_shell::ipc::shm_files(prefix)
        .iter()
        .filter_map(|p| Some(p.file_name()?.to_string_lossy().into_owned()))
        .collect()
}

/// Every live process: its pid and its command-line arguments.
pub(crate) fn processes() -> Vec<(i32, Vec<String>)> {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    dir.filter_map(|e| e.ok())
        .filter_map(|e| {
            let pid = e.file_name().to_str()?.parse().ok()?;
            let cmd = std::fs::read(e.path().join("cmdline")).ok()?;
            let args = cmd
                .split(|b| *b == 0)
                .filter(|a| !a.is_empty())
                .map(|a| String::from_utf8_lossy(a).into_owned())
                .collect();
            Some((pid, args))
        })
        .collect()
}

/// The loop processes of the run writing into `out`: their `--config` lies in
/// `out/config/`.
pub(crate) fn processes_of_run(out: &Path) -> Vec<(i32, Vec<String>)> {
    let needle = format!("{}/config/", out.display());
    processes()
        .into_iter()
        .filter(|(_, args)| args.iter().any(|a| a.contains(&needle)))
        .collect()
}

/// The pid of the process whose program ends with `binary` and that was given
/// `arg` as a whole argument (a prefix: one test's may begin another's).
pub(crate) fn pid_with_arg(binary: &str, arg: &str) -> Option<i32> {
    processes().into_iter().find_map(|(pid, args)| {
        let is_binary = args.first().is_some_and(|a| a.ends_with(binary));
        (is_binary && args.iter().skip(1).any(|a| a == arg)).then_some(pid)
    })
}

/// The pid of this run's `binary` (the process given `prefix` as an argument)
/// once it runs, waiting for it at most 20 s.
pub(crate) fn pid_when_running(binary: &str, prefix: &str) -> i32 {
    let t = Instant::now();
    loop {
        if let Some(pid) = pid_with_arg(binary, prefix) {
            return pid;
        }
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "{binary} never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The recorded NMEA log `name` (`HELMSMAN_NMEA_DIR`, or `../shared/data/nmea`
/// beside the project), or `None` after saying plainly that `what` is not tested.
pub(crate) fn nmea_log(name: &str, what: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("HELMSMAN_NMEA_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/data/nmea"));
    let p = dir.join(name);
    if !p.is_file() {
        eprintln!("SKIP: {} is absent; {what} is not tested", p.display());
        return None;
    }
    Some(p)
}

/// A UDP listener on loopback handing over every datagram as it comes, until
/// the sender has been silent for 30 s.
pub(crate) fn listener() -> (u16, mpsc::Receiver<String>) {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    let port = sock.local_addr().unwrap().port();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 4096];
        while let Ok(n) = sock.recv(&mut buf) {
            if tx
                .send(String::from_utf8_lossy(&buf[..n]).into_owned())
                .is_err()
            {
                return;
            }
        }
    });
    (port, rx)
}

/// `log` without its compass after line 200 (about 6 s in), written into a
/// folder of its own named by `tag`.
pub(crate) fn without_compass_after_6_s(log: &Path, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(log).unwrap();
    let cut: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, l)| *i < 200 || !l.contains("HDG,"))
        .map(|(_, l)| l)
        .collect();
    let p = temp_dir(tag).join("no-heading-after-6s.log");
    std::fs::write(&p, cut.join("\n") + "\n").unwrap();
    p
}

/// `supervisor pilot ARGS` for the run under `p`, under a watchdog.
pub(crate) fn pilot(p: &str, args: &[&str]) -> Output {
    let child = supervisor()
        .args(["pilot", "--prefix", p, "--wait-s", "20"])
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    watchdog(child, Duration::from_secs(40))
}

/// Everything a command said, stdout then stderr.
pub(crate) fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// SIGKILL for this run's `binary`, 1.5 s after it has started.
pub(crate) fn kill_when_running(binary: &str, prefix: &str) {
    let pid = pid_when_running(binary, prefix);
    std::thread::sleep(Duration::from_millis(1500));
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(pid),
        nix::sys::signal::Signal::SIGKILL,
    )
    .unwrap();
}
