#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! The summary's CPU use is the loop's: what the supervisor's own build step
//! (`cargo run` makes it build the process binaries) burnt before the loop is not
//! in it, and the figure never exceeds the machine's cores.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::process::Stdio;
use std::time::Duration;

use common::{root, supervisor, temp_dir};

/// Seconds in a `times` field such as `0m1.234s`.
fn seconds(field: &str) -> f64 {
    let (m, s) = field.trim_end_matches('s').split_once('m').unwrap();
    m.parse::<f64>().unwrap() * 60.0 + s.parse::<f64>().unwrap()
}

#[test]
fn the_build_before_the_loop_is_not_the_loops_cpu_use() {
    let dir = temp_dir("cpu-use");
    let burnt = dir.join("burnt");
    // A stand-in for cargo that keeps one core busy for 2 s and says how much
    // CPU time that took (its children's line of `times`).
    let cargo = dir.join("cargo");
    std::fs::write(
        &cargo,
        format!(
            "#!/bin/sh\ntimeout 2 sh -c 'while :; do :; done'\ntimes > {}\n",
            burnt.display()
        ),
    )
    .unwrap();
    std::fs::set_permissions(&cargo, std::fs::Permissions::from_mode(0o755)).unwrap();
    let out = dir.join("out");
    let child = supervisor()
        .args(["run", "--duration-s", "20", "--prefix"])
        .arg(common::prefix("cpuuse"))
        .arg("--out")
        .arg(&out)
        .env("CARGO", &cargo)
        .env("CARGO_MANIFEST_DIR", root().join("supervisor"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = common::watchdog(child, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("building the process binaries"), "{stderr}");
    let times = std::fs::read_to_string(&burnt).unwrap();
    let children = times.lines().nth(1).unwrap();
    let build_s: f64 = children.split_whitespace().map(seconds).sum();
    assert!(
        build_s > 0.3,
        "the stand-in build burnt only {build_s} s: {times}"
    );
    let cpu = &common::summary(&out)["cpu"];
    let loop_s = cpu["user_s"].as_f64().unwrap() + cpu["system_s"].as_f64().unwrap();
    assert!(
        loop_s < build_s / 2.0,
        "the loop's CPU {loop_s} s includes the build's {build_s} s"
    );
    let cores = std::thread::available_parallelism().unwrap().get() as f64;
    assert!(cpu["cores_busy"].as_f64().unwrap() <= cores, "{cpu}");
}
