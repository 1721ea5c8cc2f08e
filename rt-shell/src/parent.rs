//! The supervisor's death, noticed at once: the kernel sends a shell SIGTERM when
//! its parent dies (`PR_SET_PDEATHSIG`), `kill -9` of the supervisor included, and
//! every loop stops on that as on any SIGTERM (iceoryx2's node reports it). Nothing
//! is polled, so the loops' hot paths are unchanged. [`supervisor_gone`] tells the
//! two causes apart at exit.

use std::sync::OnceLock;

use nix::sys::signal::Signal;
use nix::unistd::getppid;

/// The parent this process was started by.
static PARENT: OnceLock<i32> = OnceLock::new();

/// Asks for SIGTERM when the parent dies. Fails if it already has: a parent that
/// died between the fork and this call would otherwise never be noticed.
pub fn watch_parent() -> Result<(), String> {
    let parent = getppid().as_raw();
    let _ = PARENT.set(parent);
    nix::sys::prctl::set_pdeathsig(Signal::SIGTERM)
        .map_err(|e| format!("cannot ask to be told of the supervisor's death: {e}"))?;
    if getppid().as_raw() != parent {
        return Err("the supervisor that started this process is gone".into());
    }
    Ok(())
}

/// Whether the parent this process was started by has died (this process has
/// been handed to another).
pub fn supervisor_gone() -> bool {
    PARENT.get().is_some_and(|p| getppid().as_raw() != *p)
}
