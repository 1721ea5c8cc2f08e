//! The processes that live beside the loop (the NMEA ship, the NMEA server,
//! the telemetry, the recorder): started by the launcher, and ended asked
//! first, killed if they do not listen, so a
//! companion stuck on a dead network or a full pipe can never keep the
//! supervisor from exiting after the run.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

use nix::sys::signal::{killpg, Signal};
use nix::unistd::Pid;

use crate::run::launch::Launcher;
use crate::run::process::Process;

/// How long a companion has after SIGTERM before it is killed: the telemetry
/// gives its queue 2 s and then closes its session, which needs well under this.
pub const COMPANION_GRACE_MS: u64 = 10_000;

/// How a companion ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ended {
    /// It exited on SIGTERM (or had exited already).
    Asked,
    /// It was still there after the grace and was killed (SIGKILL).
    Killed,
}

/// Sends SIGTERM to `child`'s process group (every companion leads its own),
/// waits up to `grace` for it, then SIGKILLs the group and reaps it.
pub fn end(child: &mut Child, grace: Duration) -> Ended {
    let group = Pid::from_raw(child.id() as i32);
    if matches!(child.try_wait(), Ok(Some(_))) {
        return Ended::Asked;
    }
    let _ = killpg(group, Signal::SIGTERM);
    let until = Instant::now() + grace;
    while Instant::now() < until {
        match child.try_wait() {
            Ok(Some(_)) | Err(_) => return Ended::Asked,
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    let _ = killpg(group, Signal::SIGKILL);
    let _ = child.wait();
    Ended::Killed
}

/// [`end`] with the standing grace, saying on stderr when `name` had to be killed.
pub fn end_named(child: &mut Child, name: &str) {
    if end(child, Duration::from_millis(COMPANION_GRACE_MS)) == Ended::Killed {
        eprintln!(
            "supervisor: warning: {name} did not end within {} s of SIGTERM and was killed",
            COMPANION_GRACE_MS / 1000
        );
    }
}

/// A process beside the loop, named as its warnings say it: ended (SIGTERM,
/// then killed if still there after the grace) when dropped. The NMEA ship
/// is dropped after the loop; the NMEA server with it; the telemetry and the
/// recorder after the run's summary is written, so that it goes out too.
pub struct Companion {
    child: Child,
    name: &'static str,
}

impl Drop for Companion {
    fn drop(&mut self) {
        end_named(&mut self.child, self.name);
    }
}

impl Launcher {
    /// Starts `plant-proc nmea-ship` with `config`, its ship time 0 at tick 0
    /// (the simulated NMEA ship of a hardware-in-the-loop run).
    pub fn spawn_ship(&self, config: &Path) -> anyhow::Result<Companion> {
        let mut cmd = Command::new(&self.binaries[Process::Plant]);
        cmd.arg("nmea-ship")
            .arg("--config")
            .arg(config)
            .arg("--epoch-ns")
            .arg(self.epoch_ns.to_string());
        let child = self.start(cmd, "nmea-ship", &self.binaries[Process::Plant])?;
        Ok(Companion {
            child,
            name: "nmea-ship",
        })
    }

    /// The supervisor itself as the companion `subcommand` of this run: told
    /// the run's prefix and this supervisor's pid.
    fn supervisor_companion(&self, subcommand: &str) -> anyhow::Result<(Command, PathBuf)> {
        let me = std::env::current_exe().context("finding the supervisor's own program")?;
        let mut cmd = Command::new(&me);
        cmd.arg(subcommand)
            .arg("--prefix")
            .arg(&self.prefix)
            .arg("--supervisor-pid")
            .arg(std::process::id().to_string());
        Ok((cmd, me))
    }

    /// Starts `supervisor nmea-server` on `addr` for this run, serving the
    /// loop to chart plotters.
    pub fn spawn_nmea_server(
        &self,
        addr: std::net::SocketAddr,
        origin: Option<(f64, f64)>,
    ) -> anyhow::Result<Companion> {
        let (mut cmd, me) = self.supervisor_companion("nmea-server")?;
        cmd.arg("--listen").arg(addr.to_string());
        if let Some((lat, lon)) = origin {
            cmd.arg("--origin").arg(format!("{lat},{lon}"));
        }
        let child = self.start(cmd, "nmea-server", &me)?;
        Ok(Companion {
            child,
            name: "nmea-server",
        })
    }

    /// Starts `supervisor telemetry` for this run on `link`, telling the
    /// shore about the loop.
    pub(crate) fn spawn_telemetry(
        &self,
        t: &super::setup::TelemetryPlan,
        summary: &Path,
    ) -> anyhow::Result<Companion> {
        let (mut cmd, _) = self.supervisor_companion("telemetry")?;
        cmd.arg("--rate-hz")
            .arg(t.rate_hz.to_string())
            .arg("--summary")
            .arg(summary)
            .arg("--ship")
            .arg(&t.ship)
            .arg("--command-log")
            .arg(summary.with_file_name("remote-commands.jsonl"));
        for e in &t.link.listen {
            cmd.arg("--listen").arg(e);
        }
        for e in &t.link.connect {
            cmd.arg("--connect").arg(e);
        }
        if let Some(k) = &t.command_key {
            cmd.arg("--command-key").arg(k);
        }
        let child = spawn_logged(cmd, &summary.with_file_name("telemetry.log"))?;
        Ok(Companion {
            child,
            name: "telemetry",
        })
    }

    /// Starts `supervisor record` for this run into `file`.
    pub(crate) fn spawn_recorder(&self, file: &Path, summary: &Path) -> anyhow::Result<Companion> {
        let (mut cmd, _) = self.supervisor_companion("record")?;
        cmd.arg("--out").arg(file).arg("--summary").arg(summary);
        let child = spawn_logged(cmd, &summary.with_file_name("record.log"))?;
        Ok(Companion {
            child,
            name: "record",
        })
    }
}

/// Starts `cmd` (the supervisor itself as a companion) in a process group of
/// its own, its output into its own log beside the summary: it outlives the
/// loop's processes, whose voices are settled before the summary is written.
fn spawn_logged(mut cmd: Command, log_path: &Path) -> anyhow::Result<Child> {
    let log = std::fs::File::create(log_path)
        .with_context(|| format!("creating {}", log_path.display()))?;
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(log);
    let what = format!("{cmd:?}");
    cmd.spawn().with_context(|| format!("starting {what}"))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)]
    use super::*;
    use std::os::unix::process::CommandExt;
    use std::process::Command;

    fn companion(script: &str) -> Child {
        let mut cmd = Command::new("sh");
        cmd.arg("-c").arg(script).process_group(0);
        cmd.spawn().expect("sh")
    }

    #[test]
    fn a_companion_that_listens_is_asked_and_not_killed() {
        let mut c = companion("sleep 60");
        assert_eq!(end(&mut c, Duration::from_secs(20)), Ended::Asked);
        assert!(c.try_wait().unwrap().is_some());
    }

    #[test]
    fn a_companion_deaf_to_sigterm_is_killed_after_the_grace() {
        // Ignores SIGTERM, as a process blocked in a send might in effect.
        let mut c = companion("trap '' TERM; while :; do sleep 1; done");
        // Let the shell set its trap before it is asked.
        std::thread::sleep(Duration::from_millis(300));
        let t = Instant::now();
        assert_eq!(end(&mut c, Duration::from_millis(500)), Ended::Killed);
        assert!(t.elapsed() >= Duration::from_millis(500));
        let status = c.try_wait().unwrap().expect("reaped");
        assert_eq!(
            std::os::unix::process::ExitStatusExt::signal(&status),
            Some(9)
        );
    }
}
