//! A CPU load on every core while measuring: `stress-ng --cpu N` where Debian's
//! stress-ng is installed (`scripts/setup` installs it as root), otherwise busy
//! threads of our own.

use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A running load; dropping it stops it.
pub struct Load {
    child: Option<Child>,
    stop: Arc<AtomicBool>,
    threads: Vec<std::thread::JoinHandle<()>>,
    /// What generates it.
    pub kind: &'static str,
}

impl Load {
    /// Starts a load of one busy worker per CPU.
    pub fn start() -> Load {
        let cpus = std::thread::available_parallelism().map_or(1, usize::from);
        let stop = Arc::new(AtomicBool::new(false));
        let child = Command::new("stress-ng")
            .args(["--cpu", &cpus.to_string(), "--quiet"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok();
        if child.is_some() {
            return Load {
                child,
                stop,
                threads: Vec::new(),
                kind: "stress-ng --cpu",
            };
        }
        let threads = (0..cpus)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let mut x = 1u64;
                    while !stop.load(Ordering::Relaxed) {
                        x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                        std::hint::black_box(x);
                    }
                })
            })
            .collect();
        Load {
            child: None,
            stop,
            threads,
            kind: "busy threads (stress-ng not installed)",
        }
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        if let Some(c) = &mut self.child {
            let _ = c.kill();
            let _ = c.wait();
        }
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
