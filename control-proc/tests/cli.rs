//! The controller binary starts, and refuses a missing configuration clearly.

use std::process::Command;

#[test]
fn missing_config_is_named_and_exits_with_the_config_code() {
    let out = Command::new(env!("CARGO_BIN_EXE_control-proc"))
        .args([
            "--prefix",
            "hmclitest",
            "--config",
            "/nonexistent/controller.toml",
            "--schedule",
            "event",
            "--period-ns",
            "1000000",
            "--epoch-ns",
            "0",
        ])
        .output()
        .expect("control-proc runs");
    assert_eq!(out.status.code(), Some(ipc_types::exit_code::CONFIG));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/controller.toml") && err.contains("cannot read"),
        "{err}"
    );
}
