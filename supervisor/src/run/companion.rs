//! Ending the processes that live beside the loop (the NMEA ship, the NMEA
//! server, the telemetry): asked first, killed if they do not listen, so a
//! companion stuck on a dead network or a full pipe can never keep the
//! supervisor from exiting after the run.

use std::process::Child;
use std::time::{Duration, Instant};

use nix::sys::signal::{killpg, Signal};
use nix::unistd::Pid;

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
