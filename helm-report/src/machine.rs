//! The machine a measurement was taken on, for `summary.json` and the benchmarks'
//! results: latency numbers mean little without the CPU, the kernel, the
//! virtualisation and the load beside them.

use serde::Serialize;

/// What the run was measured on.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// `model name` from /proc/cpuinfo.
    pub cpu_model: Option<String>,
    /// CPUs online (`processor` entries of /proc/cpuinfo; not this thread's
    /// affinity, which pinning narrows).
    pub cores: usize,
    /// Kernel release (`uname -r`).
    pub kernel: Option<String>,
    /// `systemd-detect-virt` (kvm, docker, none, ...), or `hypervisor` when only the
    /// CPU flag says so.
    pub virtualisation: Option<String>,
    /// /proc/loadavg (1, 5, 15 min) when the run started.
    pub load_average_start: Option<[f64; 3]>,
    /// /proc/loadavg when it ended.
    pub load_average_end: Option<[f64; 3]>,
}

impl Machine {
    /// Reads the machine at the start of a run.
    pub fn at_start() -> Self {
        let cpuinfo = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        Machine {
            cpu_model: cpuinfo
                .lines()
                .find_map(|l| l.strip_prefix("model name"))
                .and_then(|rest| rest.split_once(':'))
                .map(|(_, v)| v.trim().to_string()),
            cores: cpuinfo
                .lines()
                .filter(|l| l.starts_with("processor"))
                .count()
                .max(1),
            kernel: std::fs::read_to_string("/proc/sys/kernel/osrelease")
                .ok()
                .map(|k| k.trim().to_string()),
            virtualisation: virtualisation(&cpuinfo),
            load_average_start: load_average(),
            load_average_end: None,
        }
    }

    /// The machine in one line, for the header of a results table.
    pub fn describe(&self) -> String {
        let or = |v: &Option<String>| v.clone().unwrap_or_else(|| "unknown".into());
        let load = self.load_average_start.map_or("unknown".into(), |l| {
            format!("{:.2} {:.2} {:.2}", l[0], l[1], l[2])
        });
        format!(
            "{}, {} cores, Linux {}, virtualisation {}, load average {load} at the start",
            or(&self.cpu_model),
            self.cores,
            or(&self.kernel),
            or(&self.virtualisation)
        )
    }

    /// Adds the load average at the end.
    pub fn at_end(mut self) -> Self {
        self.load_average_end = load_average();
        self
    }
}

fn virtualisation(cpuinfo: &str) -> Option<String> {
    let detected = std::process::Command::new("systemd-detect-virt")
        .stderr(std::process::Stdio::null())
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty());
    detected.or_else(|| {
        let flags = cpuinfo.lines().find(|l| l.starts_with("flags"))?;
        Some(if flags.split_whitespace().any(|f| f == "hypervisor") {
            "hypervisor".to_string()
        } else {
            "none".to_string()
        })
    })
}

fn load_average() -> Option<[f64; 3]> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    let mut it = text.split_whitespace().map(|x| x.parse::<f64>().ok());
    Some([it.next()??, it.next()??, it.next()??])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_machine_is_described_with_what_linux_tells() {
        let m = Machine::at_start().at_end();
        assert!(m.cores >= 1);
        assert!(m.kernel.is_some());
        let load = m.load_average_end.unwrap();
        assert!(load.iter().all(|x| x.is_finite() && *x >= 0.0));
    }
}
