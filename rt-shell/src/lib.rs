//! # rt-shell
//!
//! The part of a real-time process that is not its algorithm: the iceoryx2 node
//! under a run's prefix, opening the run's services, the monotonic clock with
//! absolute-deadline sleeps, and the optional real-time privileges (SCHED_FIFO,
//! pinning, mlockall, /dev/cpu_dma_latency) that fall back with one warning each.
//! Used by the three process binaries and by the supervisor; no process library
//! depends on it.

pub mod clock;
pub mod ipc;
pub mod parent;
pub mod realtime;
pub mod startup;
pub mod tick;

pub use clock::{monotonic_ns, sleep_until_ns};
pub use ipc::{IpcError, Receiver, Sender, WaitMode, WaitStrategy};
pub use realtime::{RtOptions, RtReport};
pub use startup::{exit_with, start, ShellSpec, Started, StartupError};
pub use tick::{TickStrategy, Ticker};

/// Command-line options every process shell takes.
#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// iceoryx2 prefix isolating this run's services (set by the supervisor).
    #[arg(long)]
    pub prefix: String,
    /// The process's own configuration file (TOML, written by the supervisor).
    #[arg(long)]
    pub config: std::path::PathBuf,
    /// Real-time options.
    #[command(flatten)]
    pub rt: RtOptions,
}

/// The command line of the controller and observer shells (the plant's is
/// `plant-proc run` with the same options).
#[derive(Debug, Clone, clap::Parser)]
#[command(
    version,
    about = "a helmsman loop process, started by `supervisor run`"
)]
pub struct ProcessArgs {
    /// Prefix, configuration and real-time options.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Schedule and timing.
    #[command(flatten)]
    pub timing: TimingArgs,
}

/// How the processes are scheduled.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// The plant ticks; the controller wakes on the state, the observer on the command.
    Event,
    /// Every process wakes at its own offset in the period and takes the latest sample.
    Time,
    /// The plant does not advance until command k has arrived (reproduces `simulate`).
    Lockstep,
}

/// Timing options every process shell takes (the supervisor passes the same to all).
#[derive(Debug, Clone, clap::Args)]
pub struct TimingArgs {
    /// Schedule.
    #[arg(long, value_enum)]
    pub schedule: Schedule,
    /// Wall-clock period (ns).
    #[arg(long)]
    pub period_ns: u64,
    /// Monotonic time of tick 0 (ns), shared by all processes.
    #[arg(long)]
    pub epoch_ns: u64,
    /// Offset of this process's wake-up inside the period (time schedule) (ns).
    #[arg(long, default_value_t = 0)]
    pub offset_ns: u64,
    /// Give up when a needed sample has not come for this long (ms).
    #[arg(long, default_value_t = 5000)]
    pub peer_timeout_ms: u64,
    /// How the receivers wait for a sample.
    #[arg(long, value_enum, default_value_t = WaitStrategy::Event)]
    pub wait: WaitStrategy,
    /// With `--wait hybrid`: spin this long before sleeping on the event (us).
    #[arg(long, default_value_t = 50)]
    pub spin_us: u64,
    /// How the loop waits for its period's deadlines.
    #[arg(long, value_enum, default_value_t = TickStrategy::Sleep)]
    pub tick: TickStrategy,
}

impl TimingArgs {
    /// The wait of this process's receivers.
    pub fn wait_mode(&self) -> WaitMode {
        WaitMode {
            strategy: self.wait,
            spin: std::time::Duration::from_micros(self.spin_us),
        }
    }

    /// The deadlines `epoch + k * period + offset` of this process, by
    /// `--tick`; a fallback to sleeping is said once on stderr (start-up, not
    /// the loop).
    pub fn ticker(&self, name: &str) -> Ticker {
        let (ticker, warning) =
            Ticker::new(self.epoch_ns + self.offset_ns, self.period_ns, self.tick);
        if let Some(w) = warning {
            eprintln!("{name}: warning: {w}");
        }
        ticker
    }
}
