//! The signals that end a run: SIGINT (Ctrl-C), SIGTERM and SIGHUP (the
//! terminal or the ssh session went away).
//!
//! They are taken from the first instruction of `supervisor run`, so a signal at
//! any moment of the start (the sweep, the services, the children's spawn) ends
//! the run the same way as one during the loop: the children stopped by the
//! ladder, a summary written, nothing left in `/dev/shm`. iceoryx2 would install
//! its own handler only once a node first waits, and it knows no SIGHUP; the
//! supervisor's node is made without it, so these handlers are the only ones.
//! A handler only stores the signal's number; the supervising thread looks at it.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use nix::sys::signal::Signal;

/// The signals that end a run.
pub const ENDING: [Signal; 3] = [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP];

/// The first ending signal that has arrived, if one has.
#[derive(Clone)]
pub struct Signals {
    first: Arc<AtomicUsize>,
}

impl Signals {
    /// Installs the handlers. A signal the supervisor was started with ignored
    /// (SIGHUP under `nohup`) stays ignored.
    pub fn install() -> std::io::Result<Signals> {
        let first = Arc::new(AtomicUsize::new(0));
        let ignored = ignored_at_start();
        for sig in ENDING {
            if ignored.contains(&sig) {
                continue;
            }
            signal_hook::flag::register_usize(sig as i32, first.clone(), sig as usize)?;
        }
        Ok(Signals { first })
    }

    /// The ending signal received, if any (the first of them if several).
    pub fn received(&self) -> Option<Signal> {
        match self.first.load(Ordering::Relaxed) {
            0 => None,
            n => Signal::try_from(n as i32).ok(),
        }
    }
}

impl Signals {
    /// An error if an ending signal has arrived: for the start, while nothing
    /// runs that would need stopping.
    pub fn not_yet(&self) -> Result<(), InterruptedBeforeStart> {
        self.received()
            .map_or(Ok(()), |s| Err(InterruptedBeforeStart(s)))
    }
}

/// Points stdout and stderr, where they are a terminal, at `/dev/null`: after
/// SIGHUP the terminal is gone (a pipe or a file still takes what is said).
pub fn detach_from_terminal() {
    use std::io::IsTerminal;
    use std::os::fd::AsRawFd;
    let ttys = [
        (1, std::io::stdout().is_terminal()),
        (2, std::io::stderr().is_terminal()),
    ];
    if let Ok(null) = std::fs::OpenOptions::new().write(true).open("/dev/null") {
        for (fd, _) in ttys.iter().filter(|(_, tty)| *tty) {
            let _ = nix::unistd::dup2(null.as_raw_fd(), *fd);
        }
    }
}

/// What the signal means, for the event and the message.
pub fn describe(sig: Signal) -> &'static str {
    match sig {
        Signal::SIGINT => "SIGINT (Ctrl-C)",
        Signal::SIGHUP => "SIGHUP (the terminal or session closed)",
        Signal::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}

/// The ending signals this process was started with ignored, from the kernel's
/// own account (`SigIgn` in `/proc/self/status`, a mask with bit n-1 for signal n).
fn ignored_at_start() -> Vec<Signal> {
    ignored_in(&std::fs::read_to_string("/proc/self/status").unwrap_or_default())
}

fn ignored_in(status: &str) -> Vec<Signal> {
    let mask = status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .unwrap_or(0);
    ENDING
        .into_iter()
        .filter(|s| mask & (1u64 << (*s as i32 - 1)) != 0)
        .collect()
}

/// The supervisor was interrupted before any process of the loop started: there
/// is no loop to stop and no summary to write.
#[derive(Debug)]
pub struct InterruptedBeforeStart(pub Signal);

impl std::fmt::Display for InterruptedBeforeStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} before the loop started: no process was started, nothing is left in /dev/shm",
            describe(self.0)
        )
    }
}

impl std::error::Error for InterruptedBeforeStart {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mask_reads_the_ignored_signals() {
        // As `nohup` leaves it: SIGHUP (bit 0) ignored, with SIGPIPE (bit 12).
        let status = "Name:\tsupervisor\nSigBlk:\t0000000000000000\nSigIgn:\t0000000000001001\n";
        assert_eq!(ignored_in(status), vec![Signal::SIGHUP]);
        // SIGINT (2) and SIGTERM (15) ignored, as a background job of some shells.
        let status = "SigIgn:\t0000000000004002\n";
        assert_eq!(ignored_in(status), vec![Signal::SIGINT, Signal::SIGTERM]);
        assert!(ignored_in("no such line").is_empty());
    }
}
