//! What supervisors that died (`kill -9`, a crash) left behind, found by the
//! automatic prefix of their runs and removed by the next supervisor.

/// The prefix a `/dev/shm` file name starts with, and its supervisor's pid, when
/// it is one of [`crate::run::launch::unique_prefix`]'s.
fn auto_prefix(name: &str) -> Option<(String, i32)> {
    let (pid, rest) = name.strip_prefix("hm")?.split_once('x')?;
    let clock = rest.get(..12)?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !(digits(pid) && digits(clock) && rest.get(12..13) == Some("_")) {
        return None;
    }
    Some((format!("hm{pid}x{clock}_"), pid.parse().ok()?))
}

/// Every automatic prefix in `/dev/shm`, with its supervisor's pid.
fn auto_prefixes() -> std::collections::BTreeMap<String, i32> {
    let names: Vec<String> = std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.iter().filter_map(|n| auto_prefix(n)).collect()
}

/// The automatic prefixes of runs whose supervisor is alive, with its pid.
pub fn live_runs() -> Vec<(String, i32)> {
    auto_prefixes()
        .into_iter()
        .filter(|(_, pid)| crate::run::process::alive(*pid))
        .collect()
}

/// The arguments process `pid` was started with (`/proc/PID/cmdline`, program
/// first), or `None` when it is gone or unreadable.
pub fn args_of(pid: i32) -> Option<Vec<String>> {
    let raw = std::fs::read(format!("/proc/{pid}/cmdline")).ok()?;
    let raw = raw.strip_suffix(&[0]).unwrap_or(&raw);
    Some(
        raw.split(|b| *b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect(),
    )
}

/// Every process with its arguments, or `None` when /proc cannot be read.
pub fn processes() -> Option<Vec<(i32, Vec<String>)>> {
    let procs = std::fs::read_dir("/proc").ok()?;
    Some(
        procs
            .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
            .filter_map(|pid| Some((pid, args_of(pid)?)))
            .collect(),
    )
}

/// Whether any live process was started with `--prefix prefix`.
fn prefix_in_use(prefix: &str) -> bool {
    let Some(procs) = processes() else {
        return true;
    };
    procs
        .iter()
        .any(|(_, args)| args.iter().any(|a| a == prefix))
}

/// What the sweep did with one dead run's prefix.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Swept {
    /// Its iceoryx2 state was removed.
    Cleaned(String),
    /// It was left alone, and why.
    Skipped(String, String),
}

/// How long the sweep waits for iceoryx2 to clean one dead run: a segment that
/// passed the checks but still does not answer is given up on, never waited for.
const SWEEP_WAIT: std::time::Duration = std::time::Duration::from_secs(2);

/// Removes what supervisors that died (`kill -9`, a crash) left behind: the
/// iceoryx2 state of every automatic prefix whose supervisor is gone and whose
/// processes are all gone too (they end with it: `PR_SET_PDEATHSIG`). It never
/// blocks: a prefix whose files are not plain, non-empty files of this user is
/// left alone without being opened (an empty or foreign management segment made
/// iceoryx2 wait for ever), and the cleaning itself runs on a thread given
/// `SWEEP_WAIT` (2 s). Says on stderr what it did with each prefix.
pub fn sweep_and_say() {
    for swept in sweep_dead_runs() {
        match swept {
            Swept::Cleaned(dead) => {
                eprintln!("supervisor: removed what the dead run {dead} left in /dev/shm")
            }
            Swept::Skipped(dead, why) => {
                eprintln!("supervisor: warning: dead run {dead}: {why}")
            }
        }
    }
}

/// Sweeps the dead runs (see [`sweep_and_say`]) and returns what it did with
/// each prefix.
pub fn sweep_dead_runs() -> Vec<Swept> {
    let mut done = Vec::new();
    for (prefix, pid) in auto_prefixes() {
        let alive = crate::run::process::alive(pid);
        if alive || prefix_in_use(&prefix) {
            continue;
        }
        if let Some(why) = unsafe_files(&prefix) {
            done.push(Swept::Skipped(prefix, why));
            continue;
        }
        let (tx, rx) = std::sync::mpsc::channel();
        let p = prefix.clone();
        let started = std::thread::Builder::new()
            .name("sweep".into())
            .spawn(move || {
                if let Ok(n) = rt_shell::ipc::node_without_signal_handling(&p, "sweeper") {
                    rt_shell::ipc::cleanup_dead_nodes(&n);
                }
                let _ = tx.send(rt_shell::ipc::remove_domain_segment(&p));
            });
        let outcome = match started.map(|_| rx.recv_timeout(SWEEP_WAIT)) {
            Ok(Ok(Ok(_))) => Swept::Cleaned(prefix),
            Ok(Ok(Err(e))) => Swept::Skipped(prefix, e.to_string()),
            Ok(Err(_)) => Swept::Skipped(
                prefix,
                format!(
                    "iceoryx2 did not answer within {} s; left as it is",
                    SWEEP_WAIT.as_secs()
                ),
            ),
            Err(e) => Swept::Skipped(prefix, format!("no thread for it: {e}")),
        };
        done.push(outcome);
    }
    done
}

/// Why the files of `prefix` in `/dev/shm` must not be handed to iceoryx2: one
/// that is a link or not a plain file, belongs to another user (anyone can create
/// a file of a dead run's name), or is empty (iceoryx2 waits for ever for an empty
/// segment to be initialised). `None`: they look like what a dead run leaves. Age
/// is no test: a run killed a moment ago has segments its processes touched as
/// they ended, and a live run's segment is as old as the run.
fn unsafe_files(prefix: &str) -> Option<String> {
    use std::os::unix::fs::MetadataExt;
    let me = nix::unistd::geteuid().as_raw();
    for path in rt_shell::ipc::shm_files(prefix) {
        let Ok(m) = std::fs::symlink_metadata(&path) else {
            continue;
        };
        let why = if !m.file_type().is_file() {
            "is not a plain file".to_string()
        } else if m.uid() != me {
            format!("belongs to user {}, not this one", m.uid())
        } else if m.len() == 0 {
            "is empty".to_string()
        } else {
            continue;
        };
        return Some(format!(
            "{} {why}; left alone (remove it by hand if no run of yours uses it)",
            path.display()
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::launch::unique_prefix;

    #[test]
    fn an_automatic_prefix_is_read_back_from_its_files() {
        let p = unique_prefix();
        let file = format!("{p}9204dd183d1c4d8e1ff592a30766ffa6765aa8b5_node.0_10_0.global_mgmt");
        assert_eq!(auto_prefix(&file), Some((p, std::process::id() as i32)));
        assert_eq!(auto_prefix("hmt123tag9204dd_node"), None);
        assert_eq!(auto_prefix("hm12x12345_"), None);
    }
}
