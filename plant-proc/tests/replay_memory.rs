#![allow(clippy::expect_used, clippy::unwrap_used)] // tests may panic on broken fixtures
//! A replay streams: the memory of `plant-proc bridge --replay` does not grow with
//! the log. Alone in its file so that the largest child this test process
//! waited for is one of these replays.

use std::path::PathBuf;
use std::process::Command;

const MIB: u64 = 1 << 20;

fn max_child_rss_bytes() -> u64 {
    let u = nix::sys::resource::getrusage(nix::sys::resource::UsageWho::RUSAGE_CHILDREN).unwrap();
    // Linux reports kilobytes.
    u.max_rss() as u64 * 1024
}

fn replay(log: &std::path::Path, csv: &std::path::Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_plant-proc"))
        .args(["bridge", "--speed", "max", "--replay"])
        .arg(log)
        .arg("--dump-csv")
        .arg(csv)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    stdout
}

/// 512 MiB without a newline, and 150 copies of a real log (clocks that jump back
/// at every copy): each replayed in a few MiB. Before, a replay was read whole
/// (the first took 512 MiB of memory, and a larger file was refused).
#[test]
fn a_replay_streams_in_bounded_memory() {
    let dir = std::env::temp_dir().join(format!("helmsman-replay-mem-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let zeros = dir.join("zeros.log");
    // Sparse: nothing is written to the disk.
    std::fs::File::create(&zeros)
        .unwrap()
        .set_len(512 * MIB)
        .unwrap();
    let out = replay(&zeros, &dir.join("zeros.csv"));
    assert!(
        out.contains("1 lines") && out.contains("1 too long"),
        "{out}"
    );
    let real =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/nmea/bundg_zeus_9.log");
    match std::fs::read(&real) {
        Ok(one) => {
            let big = dir.join("big.log");
            std::fs::write(&big, one.repeat(150)).unwrap();
            let out = replay(&big, &dir.join("big.csv"));
            assert!(out.contains("clock jumped 149 time(s)"), "{out}");
        }
        Err(_) => eprintln!(
            "SKIP: {} absent; only the log without newlines was replayed",
            real.display()
        ),
    }
    let rss = max_child_rss_bytes();
    assert!(rss < 64 * MIB, "a replay took {} MiB", rss / MIB);
    let _ = std::fs::remove_dir_all(&dir);
}
