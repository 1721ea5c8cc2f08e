//! What the loop's processes say: each child's stderr comes to the supervisor
//! through a pipe, every line goes to `out/processes.log` under the process's
//! name, and a copy goes to the terminal when it keeps up.
//!
//! A child that inherited the supervisor's stderr wrote to the terminal itself:
//! a stopped terminal then blocked the child's last words at its exit (and the
//! stop ladder killed it), and a closed one (SIGHUP) made them fail. Now a child
//! only ever writes into its pipe, which a reader thread empties at once; the
//! reader appends to the file and hands the terminal copy to its own thread
//! through a bounded queue, dropping (and counting) lines it has no room for.
//! Nothing a child says is lost while the disk takes it.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;

/// Lines waiting for the terminal: a start-up's or an exit's worth from every
/// process at once.
const TERMINAL_QUEUE: usize = 256;
/// Longest line kept; a longer one is cut (a child never writes one).
const MAX_LINE_BYTES: usize = 4096;

/// The run's `processes.log` and the threads that fill it.
#[derive(Clone)]
pub struct Voices {
    file: Arc<File>,
    terminal: SyncSender<String>,
    dropped: Arc<AtomicU64>,
    open_pipes: Arc<AtomicUsize>,
}

impl Voices {
    /// Creates `out/processes.log` and starts the terminal thread.
    pub fn create(out: &Path) -> anyhow::Result<Voices> {
        let p = out.join("processes.log");
        let file = File::create(&p).with_context(|| format!("creating {}", p.display()))?;
        let (terminal, lines) = sync_channel::<String>(TERMINAL_QUEUE);
        std::thread::Builder::new()
            .name("voices-terminal".into())
            .spawn(move || {
                let mut err = std::io::stderr();
                for l in lines {
                    let _ = err.write_all(l.as_bytes());
                }
            })
            .context("starting the terminal thread")?;
        Ok(Voices {
            file: Arc::new(file),
            terminal,
            dropped: Arc::new(AtomicU64::new(0)),
            open_pipes: Arc::new(AtomicUsize::new(0)),
        })
    }

    /// Follows the stderr of the process called `name` until it closes.
    pub fn follow(&self, name: &'static str, pipe: impl std::io::Read + Send + 'static) {
        let me = self.clone();
        me.open_pipes.fetch_add(1, Ordering::SeqCst);
        let started = std::thread::Builder::new()
            .name(format!("voices-{name}"))
            .spawn(move || {
                me.read(name, pipe);
                me.open_pipes.fetch_sub(1, Ordering::SeqCst);
            });
        if let Err(e) = started {
            self.open_pipes.fetch_sub(1, Ordering::SeqCst);
            self.say(&format!(
                "supervisor: warning: the {name}'s messages are lost: no thread to read them ({e})\n"
            ));
        }
    }

    fn read(&self, name: &str, pipe: impl std::io::Read) {
        let mut r = BufReader::new(pipe);
        let mut line = Vec::new();
        loop {
            line.clear();
            match std::io::Read::take(&mut r, MAX_LINE_BYTES as u64).read_until(b'\n', &mut line) {
                Ok(0) | Err(_) => return,
                Ok(_) => {}
            }
            let text = String::from_utf8_lossy(&line);
            let text = text.trim_end_matches('\n');
            // One write a line, so lines of two processes never interleave.
            let _ = (&*self.file).write_all(format!("{name}: {text}\n").as_bytes());
            self.say(&format!("{text}\n"));
        }
    }

    fn say(&self, text: &str) {
        if self.terminal.try_send(text.to_string()).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// Lines that did not reach the terminal (all are in the file).
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// Waits at most `limit` for the pipes of the processes that have exited to
    /// be read to their end (what they said last may still be in them), and says
    /// so if they were not.
    pub fn settle(&self, limit: Duration) -> bool {
        let until = Instant::now() + limit;
        while self.open_pipes.load(Ordering::SeqCst) > 0 {
            if Instant::now() > until {
                eprintln!("supervisor: warning: a process's last messages may be missing from processes.log");
                return false;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_line_reaches_the_file_under_its_process_name() {
        let dir = std::env::temp_dir().join(format!("voices-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let v = Voices::create(&dir).unwrap();
        v.follow("plant", &b"first\nsecond without newline"[..]);
        let long = vec![b'x'; MAX_LINE_BYTES * 2 + 1];
        v.follow("controller", std::io::Cursor::new(long));
        assert!(v.settle(Duration::from_secs(10)));
        let text = std::fs::read_to_string(dir.join("processes.log")).unwrap();
        assert!(text.contains("plant: first\n"), "{text}");
        assert!(text.contains("plant: second without newline\n"), "{text}");
        // A line longer than the limit is cut into pieces, none lost.
        let xs: usize = text
            .lines()
            .filter_map(|l| l.strip_prefix("controller: "))
            .map(str::len)
            .sum();
        assert_eq!(xs, MAX_LINE_BYTES * 2 + 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
