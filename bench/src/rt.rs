//! The real-time options every latency binary takes, applied per process or
//! thread through rt-shell (each privilege not permitted falls back with a warning).

/// Real-time options of a benchmark.
#[derive(Debug, Clone, Copy, Default, clap::Args, serde::Serialize)]
pub struct RtArgs {
    /// Pin the measuring side to CPU 0 and its peer to CPU 1.
    #[arg(long)]
    pub pin: bool,
    /// SCHED_FIFO at this priority (1-99) for every measuring thread.
    #[arg(long)]
    pub fifo_priority: Option<u8>,
    /// mlockall in every process.
    #[arg(long)]
    pub mlockall: bool,
    /// Hold /dev/cpu_dma_latency at 0 while measuring.
    #[arg(long)]
    pub dma_latency_zero: bool,
    /// Timer slack of the measuring threads (ns; kernel default 50,000).
    #[arg(long)]
    pub timer_slack_ns: Option<u64>,
}

impl RtArgs {
    /// Applies the options for a thread that belongs on `cpu`; keep the report
    /// alive while measuring (it holds /dev/cpu_dma_latency).
    pub fn apply(&self, cpu: usize) -> rt_shell::RtReport {
        let report = rt_shell::RtOptions {
            fifo_priority: self.fifo_priority,
            cpu: self.pin.then_some(cpu),
            mlockall: self.mlockall,
            dma_latency_zero: self.dma_latency_zero,
            timer_slack_ns: self.timer_slack_ns,
        }
        .apply();
        for w in &report.warnings {
            eprintln!("bench: warning: {w}");
        }
        report
    }

    /// The options as command-line arguments, for a child process.
    pub fn to_args(&self) -> Vec<String> {
        let mut v = Vec::new();
        if self.pin {
            v.push("--pin".to_string());
        }
        if let Some(p) = self.fifo_priority {
            v.extend(["--fifo-priority".to_string(), p.to_string()]);
        }
        if self.mlockall {
            v.push("--mlockall".to_string());
        }
        if self.dma_latency_zero {
            v.push("--dma-latency-zero".to_string());
        }
        if let Some(ns) = self.timer_slack_ns {
            v.extend(["--timer-slack-ns".to_string(), ns.to_string()]);
        }
        v
    }
}
