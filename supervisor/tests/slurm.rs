#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The campaign on a real Slurm: a one-node cluster brought up from Debian's
//! packages (`contrib/slurm/one-node`), a sharded campaign submitted through
//! `sbatch` as users do (`contrib/slurm/submit`), and the merged result equal
//! to one unsharded run byte for byte. Skips, saying so, without root or the
//! packages (`scripts/setup` installs them).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{root, supervisor, temp_dir};

/// The one-node cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("scancel")
            .args(["--user", "root"])
            .env("SLURM_CONF", &self.conf)
            .status();
        let _ = Command::new(root().join("contrib/slurm/one-node"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// Brings the cluster up, or says why the test skips.
fn cluster(dir: &Path) -> Option<Cluster> {
    if !nix::unistd::Uid::effective().is_root() {
        eprintln!("SKIP: slurmd must run as root to run jobs");
        return None;
    }
    let missing: Vec<&str> = ["munged", "slurmctld", "slurmd", "sbatch", "squeue"]
        .into_iter()
        .filter(|b| {
            Command::new("which")
                .arg(b)
                .output()
                .map_or(true, |o| !o.status.success())
        })
        .collect();
    if !missing.is_empty() {
        eprintln!(
            "SKIP: {} not installed (Debian: slurmctld slurmd slurm-client munge; scripts/setup installs them)",
            missing.join(", ")
        );
        return None;
    }
    let o = Command::new(root().join("contrib/slurm/one-node"))
        .arg("start")
        .arg(dir)
        .env(
            "SLURM_PORTS",
            format!("{} {}", common::free_tcp_port(), common::free_tcp_port()),
        )
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "the one-node Slurm did not come up: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(Cluster {
        dir: dir.to_path_buf(),
        conf: dir.join("slurm.conf"),
    })
}

#[test]
fn a_campaign_sharded_through_sbatch_merges_into_the_unsharded_campaign() {
    let t = temp_dir("slurm");
    let Some(c) = cluster(&t.join("cluster")) else {
        return;
    };
    let exe = Path::new(env!("CARGO_BIN_EXE_supervisor"));
    let campaign = ["--runs", "9", "--seed", "5", "--controllers", "smc,helm"];
    let out = t.join("sharded");
    let o = Command::new(root().join("contrib/slurm/submit"))
        .arg("3")
        .arg(&out)
        .args(campaign)
        .env("SLURM_CONF", &c.conf)
        .env("SUPERVISOR", exe)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let merged = out.join("campaign/runs.csv");
    let t0 = Instant::now();
    while !(merged.is_file() && out.join("campaign/summary.json").is_file()) {
        let logs = std::fs::read_dir(out.join("logs")).map_or(0, Iterator::count);
        assert!(
            t0.elapsed() < Duration::from_secs(240),
            "no merged campaign after 240 s ({logs} logs); slurmctld.log:\n{}",
            std::fs::read_to_string(c.dir.join("slurmctld.log")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    // The merge job wrote its files; let it end.
    std::thread::sleep(Duration::from_secs(1));
    let whole = t.join("whole");
    let o = supervisor()
        .arg("campaign")
        .args(campaign)
        .arg("--no-figures")
        .arg("--out")
        .arg(&whole)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = std::fs::read(&merged).unwrap();
    let b = std::fs::read(whole.join("runs.csv")).unwrap();
    assert!(a == b, "the merged runs.csv differs from one unsharded run");
    // Each shard sailed on the one CPU Slurm gave its task, not the node's.
    for k in 0..3 {
        let log = std::fs::read_to_string(out.join(format!("logs/shard-{k}.out"))).unwrap();
        assert!(
            log.contains(&format!(
                "3 of 9 draws (shard {k}/3), 2 controllers, 1 threads"
            )),
            "{log}"
        );
    }
}

/// One shard `k` of 3 of a small campaign into `out`, with `extra` options.
fn shard(k: u64, out: &Path, extra: &[&str]) {
    let o = supervisor()
        .args([
            "campaign",
            "--runs",
            "6",
            "--controllers",
            "smc",
            "--no-figures",
        ])
        .arg("--shard")
        .arg(format!("{k}/3"))
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `campaign merge` of `shards` into `out`, with `extra` options.
fn merge(shards: &[PathBuf], out: &Path, extra: &[&str]) -> std::process::Output {
    supervisor()
        .args(["campaign", "merge"])
        .args(shards)
        .args(["--no-figures", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_merge_with_a_shard_missing_fails_unless_told_it_is_partial() {
    let t = temp_dir("partial");
    let dirs: Vec<PathBuf> = (0..3).map(|k| t.join(format!("shards/{k}"))).collect();
    shard(0, &dirs[0], &[]);
    shard(2, &dirs[2], &[]);
    let two = [dirs[0].clone(), dirs[2].clone()];
    let o = merge(&two, &t.join("merged"), &[]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && said.contains("shards [1] of 3 missing"),
        "{said}"
    );
    assert!(!t.join("merged/runs.csv").exists());
    let o = merge(&two, &t.join("merged"), &["--partial"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Shards of campaigns with different overrides do not merge.
    shard(
        1,
        &dirs[1],
        &["--set", "control.helm.crab_rate_feed_forward=true"],
    );
    let o = merge(&dirs, &t.join("merged2"), &[]);
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && said.contains("--set differ"),
        "{said}"
    );
}

/// `contrib/parallel/campaign-ssh` with this machine as its one host (`:`);
/// over ssh the same command line runs on each host.
#[test]
fn gnu_parallel_over_its_hosts_gives_the_unsharded_campaign() {
    if Command::new("parallel").arg("--version").output().is_err() {
        eprintln!(
            "SKIP: GNU parallel is not installed (Debian: parallel; scripts/setup installs it)"
        );
        return;
    }
    let t = temp_dir("parallel");
    std::fs::write(t.join("hosts"), ":\n").unwrap();
    let campaign = ["--runs", "6", "--seed", "2", "--controllers", "smc,helm"];
    let o = Command::new(root().join("contrib/parallel/campaign-ssh"))
        .arg(t.join("hosts"))
        .arg("2")
        .arg(t.join("out"))
        .args(campaign)
        .env("SUPERVISOR", env!("CARGO_BIN_EXE_supervisor"))
        .env("THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = supervisor()
        .arg("campaign")
        .args(campaign)
        .args(["--no-figures", "--out"])
        .arg(t.join("whole"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = std::fs::read(t.join("out/campaign/runs.csv")).unwrap();
    let b = std::fs::read(t.join("whole/runs.csv")).unwrap();
    assert!(a == b, "the merged runs.csv differs from one unsharded run");
}
