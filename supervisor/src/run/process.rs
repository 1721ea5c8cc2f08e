//! The processes of a loop as a type: which binary, which subcommand, which
//! heartbeat id and which CPU each has, and a map with one slot per process.

use std::ops::{Index, IndexMut};

use ipc_types::process_id;
use serde::Serialize;

/// One process of the loop. The sensor bridge will be a fourth kind: a variant
/// here, its row in each `match`, and a slot in [`PerProcess`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Process {
    /// The simulated ship (`plant-proc run`).
    Plant,
    /// The controller (`control-proc`).
    Controller,
    /// The observer (`observer-proc`).
    Observer,
}

impl Process {
    /// Every process, in start order.
    pub const ALL: [Process; 3] = [Process::Plant, Process::Controller, Process::Observer];

    /// The name in events, summaries and file names.
    pub fn name(self) -> &'static str {
        match self {
            Process::Plant => "plant",
            Process::Controller => "controller",
            Process::Observer => "observer",
        }
    }

    /// The executable, found next to the supervisor.
    pub fn binary(self) -> &'static str {
        match self {
            Process::Plant => "plant-proc",
            Process::Controller => "control-proc",
            Process::Observer => "observer-proc",
        }
    }

    /// The subcommand that runs it as a loop process, if its binary has several.
    pub fn subcommand(self) -> Option<&'static str> {
        match self {
            Process::Plant => Some("run"),
            Process::Controller | Process::Observer => None,
        }
    }

    /// Its id in heartbeats ([`ipc_types::process_id`]).
    pub fn heartbeat_id(self) -> u32 {
        match self {
            Process::Plant => process_id::PLANT,
            Process::Controller => process_id::CONTROLLER,
            Process::Observer => process_id::OBSERVER,
        }
    }

    /// The process a heartbeat id belongs to; `None` for an id no process has.
    pub fn from_heartbeat_id(id: u32) -> Option<Process> {
        Process::ALL.into_iter().find(|p| p.heartbeat_id() == id)
    }

    /// The CPU it is pinned to when pinning is asked for: plant and controller
    /// share CPU 0, the observer has CPU 1 (spec: a hop on one core avoids waking
    /// a halted vCPU).
    pub fn cpu(self) -> usize {
        match self {
            Process::Plant | Process::Controller => 0,
            Process::Observer => 1,
        }
    }

    /// Its wake-up offset inside the period in the time schedule, in thirds.
    pub fn time_slot(self) -> u64 {
        self as u64
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One value per process.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PerProcess<T>(pub [T; 3]);

impl<T> PerProcess<T> {
    /// Every process with its value.
    pub fn iter(&self) -> impl Iterator<Item = (Process, &T)> {
        Process::ALL.into_iter().zip(self.0.iter())
    }

    /// Every process with its value, mutable.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (Process, &mut T)> {
        Process::ALL.into_iter().zip(self.0.iter_mut())
    }
}

impl<T> Index<Process> for PerProcess<T> {
    type Output = T;
    fn index(&self, p: Process) -> &T {
        &self.0[p.index()]
    }
}

impl<T> IndexMut<Process> for PerProcess<T> {
    fn index_mut(&mut self, p: Process) -> &mut T {
        &mut self.0[p.index()]
    }
}

/// A count a process reports from its own start (misses, refusals), kept over
/// its restarts: a restarted process counts from 0 again.
#[derive(Debug, Default, Clone, Copy)]
pub struct RestartTally {
    /// The count over all the process's runs.
    total: u64,
    /// What its earlier runs counted.
    before_restart: u64,
}

impl RestartTally {
    /// The count over all runs.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Takes the process's own count; returns how much the total grew.
    pub fn update(&mut self, reported: u64) -> u64 {
        let total = self.before_restart + reported;
        let grew = total.saturating_sub(self.total);
        self.total = self.total.max(total);
        grew
    }

    /// The process was restarted: its own count starts from 0 again.
    pub fn restarted(&mut self) {
        self.before_restart = self.total;
    }
}

/// Whether process `pid` is alive: it exists and has not exited. A zombie (an
/// exited process its parent has not reaped yet, as a test harness or a script
/// holding the supervisor's handle leaves it) counts as gone.
pub fn alive(pid: i32) -> bool {
    if nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid), None).is_err() {
        return false;
    }
    // The state follows the command name, which is in parentheses and may hold any
    // character: take the text after the last ')'.
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let state = stat
        .rsplit(')')
        .next()
        .and_then(|r| r.split_whitespace().next());
    !matches!(state, Some("Z" | "X"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heartbeat_ids_map_back_to_their_process() {
        for p in Process::ALL {
            assert_eq!(Process::from_heartbeat_id(p.heartbeat_id()), Some(p));
        }
        assert_eq!(Process::from_heartbeat_id(0), None);
        assert_eq!(Process::from_heartbeat_id(99), None);
    }

    #[test]
    fn per_process_slots_are_indexed_by_process() {
        let mut m = PerProcess([0u32; 3]);
        m[Process::Observer] = 7;
        assert_eq!(m.0, [0, 0, 7]);
        let names: Vec<_> = m.iter().map(|(p, _)| p.name()).collect();
        assert_eq!(names, ["plant", "controller", "observer"]);
    }

    #[test]
    fn an_exited_child_not_yet_reaped_is_not_alive() {
        assert!(alive(std::process::id() as i32));
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let pid = child.id() as i32;
        // Not reaped: a zombie until `wait`, which `kill(pid, 0)` still finds.
        let t = std::time::Instant::now();
        while alive(pid) && t.elapsed() < std::time::Duration::from_secs(20) {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        assert!(nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid), None).is_ok());
        assert!(!alive(pid));
        child.wait().unwrap();
        assert!(!alive(pid));
    }
}
