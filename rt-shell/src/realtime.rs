//! Optional real-time privileges. Each is tried when asked for and, when not
//! permitted, reported with one warning; nothing here is required to run.

use std::io::Write as _;

use serde::Serialize;

/// What to ask for.
#[derive(Debug, Clone, Default, clap::Args, Serialize)]
pub struct RtOptions {
    /// Run under SCHED_FIFO at this priority (1-99).
    #[arg(long)]
    pub fifo_priority: Option<u8>,
    /// Pin to this CPU.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Lock all current and future memory (mlockall).
    #[arg(long)]
    pub mlockall: bool,
    /// Hold /dev/cpu_dma_latency at 0 while running (idle CPUs poll instead of halting).
    #[arg(long)]
    pub dma_latency_zero: bool,
    /// Timer slack of the thread (ns): the kernel may fire a timer this late to
    /// batch wake-ups (default 50,000 ns for normal threads; unprivileged).
    #[arg(long)]
    pub timer_slack_ns: Option<u64>,
}

/// What is in force, and the warnings for what is not. Holds the
/// /dev/cpu_dma_latency file open: dropping it releases the request.
#[derive(Debug, Default, Serialize)]
pub struct RtReport {
    /// SCHED_FIFO priority in force.
    pub fifo_priority: Option<u8>,
    /// CPU pinned to.
    pub cpu: Option<usize>,
    /// mlockall in force.
    pub mlockall: bool,
    /// /dev/cpu_dma_latency held at 0.
    pub dma_latency_zero: bool,
    /// Timer slack set (ns).
    pub timer_slack_ns: Option<u64>,
    /// One line per privilege asked for and not obtained.
    pub warnings: Vec<String>,
    #[serde(skip)]
    dma_file: Option<std::fs::File>,
}

impl RtReport {
    /// The privileges in force as [`ipc_types::rt_flags`] bits.
    pub fn flags(&self) -> u32 {
        use ipc_types::rt_flags::*;
        let mut f = 0;
        if self.fifo_priority.is_some() {
            f |= FIFO;
        }
        if self.cpu.is_some() {
            f |= PINNED;
        }
        if self.mlockall {
            f |= MLOCKALL;
        }
        if self.dma_latency_zero {
            f |= DMA_LATENCY_ZERO;
        }
        if self.timer_slack_ns.is_some() {
            f |= TIMER_SLACK;
        }
        f
    }
}

impl RtOptions {
    /// Applies the options to the calling thread and process.
    pub fn apply(&self) -> RtReport {
        let mut r = RtReport::default();
        if let Some(cpu) = self.cpu {
            if core_affinity::set_for_current(core_affinity::CoreId { id: cpu }) {
                r.cpu = Some(cpu);
            } else {
                r.warnings
                    .push(format!("could not pin to CPU {cpu}; running unpinned"));
            }
        }
        if let Some(p) = self.fifo_priority {
            use thread_priority::unix::{
                set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
                ThreadSchedulePolicy,
            };
            use thread_priority::{ThreadPriority, ThreadPriorityValue};
            let result = ThreadPriorityValue::try_from(p.clamp(1, 99))
                .map_err(|e| e.to_string())
                .and_then(|v| {
                    set_thread_priority_and_policy(
                        thread_native_id(),
                        ThreadPriority::Crossplatform(v),
                        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
                    )
                    .map_err(|e| format!("{e:?}"))
                });
            match result {
                Ok(()) => r.fifo_priority = Some(p),
                Err(e) => r.warnings.push(format!(
                    "SCHED_FIFO {p} not permitted ({e}); running under the default scheduler"
                )),
            }
        }
        if let Some(ns) = self.timer_slack_ns {
            match nix::sys::prctl::set_timerslack(ns.max(1)) {
                Ok(()) => r.timer_slack_ns = Some(ns.max(1)),
                Err(e) => r.warnings.push(format!(
                    "timer slack {ns} ns not set ({e}); kernel default kept"
                )),
            }
        }
        if self.mlockall {
            use nix::sys::mman::{mlockall, MlockAllFlags};
            match mlockall(MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE) {
                Ok(()) => r.mlockall = true,
                Err(e) => r
                    .warnings
                    .push(format!("mlockall not permitted ({e}); memory may be paged")),
            }
        }
        if self.dma_latency_zero {
            match std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/cpu_dma_latency")
                .and_then(|mut f| {
                    f.write_all(&0i32.to_ne_bytes())?;
                    Ok(f)
                }) {
                Ok(f) => {
                    r.dma_file = Some(f);
                    r.dma_latency_zero = true;
                }
                Err(e) => r.warnings.push(format!(
                    "cannot hold /dev/cpu_dma_latency at 0 ({e}); idle CPUs may halt"
                )),
            }
        }
        r
    }
}

/// Puts the calling thread (and the threads it starts later, which inherit it)
/// under SCHED_IDLE: it runs only when nothing else wants the CPU, so an observer
/// of the loop (`supervisor watch`) never delays the loop's processes. Needs no
/// privilege.
pub fn run_only_when_idle() -> Result<(), String> {
    use thread_priority::unix::{
        set_thread_priority_and_policy, thread_native_id, NormalThreadSchedulePolicy,
        ThreadSchedulePolicy,
    };
    set_thread_priority_and_policy(
        thread_native_id(),
        thread_priority::ThreadPriority::Min,
        ThreadSchedulePolicy::Normal(NormalThreadSchedulePolicy::Idle),
    )
    .map_err(|e| format!("{e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_name_exactly_the_privileges_in_force() {
        use ipc_types::rt_flags::*;
        assert_eq!(RtReport::default().flags(), 0);
        let r = RtReport {
            fifo_priority: Some(50),
            mlockall: true,
            ..RtReport::default()
        };
        assert_eq!(r.flags(), FIFO | MLOCKALL);
    }

    #[test]
    fn asking_for_nothing_changes_nothing_and_warns_of_nothing() {
        let r = RtOptions::default().apply();
        assert_eq!(r.flags(), 0);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    }
}
