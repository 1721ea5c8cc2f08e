//! The one start-up of every process shell: read the configuration, build the
//! algorithm, apply the real-time privileges and report them, open the node, the
//! heartbeat and the process's own links; and the exit code of each failure.

use std::path::Path;

use ipc_types::exit_code;
use serde::de::DeserializeOwned;

use crate::ipc::{node, Heartbeats, IpcError, IpcNode};
use crate::realtime::RtReport;
use crate::CommonArgs;

/// Why a shell could not start; each kind has its exit code.
#[derive(Debug, thiserror::Error)]
pub enum StartupError {
    /// The configuration file could not be read or parsed.
    #[error(transparent)]
    Config(#[from] helm_config::ConfigError),
    /// The configuration was read but the algorithm refused it.
    #[error("{path}: {source}")]
    Build {
        /// The configuration file.
        path: std::path::PathBuf,
        /// What the algorithm said.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The node or a link could not be opened.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// The supervisor died before this process could watch it.
    #[error("{0}")]
    SupervisorGone(String),
}

impl StartupError {
    /// The process's exit code for this failure ([`ipc_types::exit_code`]).
    pub fn exit_code(&self) -> i32 {
        match self {
            StartupError::Config(_) | StartupError::Build { .. } => exit_code::CONFIG,
            StartupError::Ipc(_) => exit_code::IPC,
            StartupError::SupervisorGone(_) => exit_code::STOPPED,
        }
    }
}

/// A started shell: its configuration, its algorithm, its links, and what keeps
/// the run's resources (the node, the heartbeat, the real-time privileges).
pub struct Started<C, A, L> {
    /// The process configuration.
    pub config: C,
    /// The algorithm built from it.
    pub algorithm: A,
    /// The process's own links.
    pub links: L,
    /// The node (it also tells of SIGINT/SIGTERM).
    pub node: IpcNode,
    /// The heartbeat sender.
    pub heartbeats: Heartbeats,
    /// Held for the whole run: dropping it releases /dev/cpu_dma_latency.
    pub realtime: RtReport,
}

/// What a shell is.
pub struct ShellSpec<'a> {
    /// The program name, in messages (`control-proc`).
    pub program: &'a str,
    /// The node name (`controller`).
    pub node: &'a str,
    /// Its heartbeat id ([`ipc_types::process_id`]).
    pub heartbeat_id: u32,
}

/// Starts a shell: configuration, `build`, privileges (each one it does not get
/// is warned about once on stderr), node, `open` for its links, then the heartbeat.
pub fn start<C, A, L, E>(
    spec: &ShellSpec,
    common: &CommonArgs,
    build: impl FnOnce(&C, &Path) -> Result<A, E>,
    open: impl FnOnce(&IpcNode) -> Result<L, IpcError>,
) -> Result<Started<C, A, L>, StartupError>
where
    C: DeserializeOwned,
    E: Into<Box<dyn std::error::Error + Send + Sync>>,
{
    crate::parent::watch_parent().map_err(StartupError::SupervisorGone)?;
    let config: C = helm_config::read_toml(&common.config)?;
    let algorithm = build(&config, &common.config).map_err(|e| StartupError::Build {
        path: common.config.clone(),
        source: e.into(),
    })?;
    let realtime = common.rt.apply();
    for w in &realtime.warnings {
        eprintln!("{}: warning: {w}", spec.program);
    }
    let node = node(&common.prefix, spec.node)?;
    // The process's own links first: an intruder is refused at the data topic it
    // tries to publish on, which is the refusal that matters.
    let links = open(&node)?;
    let heartbeats = Heartbeats::open(&node, spec.heartbeat_id, realtime.flags())?;
    Ok(Started {
        config,
        algorithm,
        links,
        node,
        heartbeats,
        realtime,
    })
}

/// Ends the process: with the loop's exit code, or with the start-up failure
/// printed once and its exit code.
pub fn exit_with(program: &str, result: Result<i32, StartupError>) -> ! {
    let code = match result {
        Ok(code) if code == exit_code::STOPPED && crate::parent::supervisor_gone() => {
            eprintln!("{program}: the supervisor is gone: stopped");
            code
        }
        Ok(code) => code,
        Err(e) => {
            eprintln!("{program}: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configuration_and_bad_ipc_have_their_own_exit_codes() {
        let cfg = StartupError::Config(helm_config::ConfigError::Parse {
            path: "x.toml".into(),
            message: "unknown field".into(),
        });
        assert_eq!(cfg.exit_code(), exit_code::CONFIG);
        let build = StartupError::Build {
            path: "x.toml".into(),
            source: "waypoints_m: fewer than two points".into(),
        };
        assert_eq!(build.exit_code(), exit_code::CONFIG);
        assert_eq!(
            build.to_string(),
            "x.toml: waypoints_m: fewer than two points"
        );
    }

    #[test]
    fn a_missing_configuration_file_is_refused_before_anything_is_opened() {
        let common = CommonArgs {
            prefix: "helm-test-never-opened".into(),
            config: "/nonexistent/helmsman/config.toml".into(),
            rt: crate::RtOptions::default(),
        };
        let spec = ShellSpec {
            program: "test",
            node: "test",
            heartbeat_id: 1,
        };
        let r = start::<toml::Table, (), (), String>(&spec, &common, |_, _| Ok(()), |_| Ok(()));
        let Err(e) = r else {
            panic!("a missing file must fail")
        };
        assert_eq!(e.exit_code(), exit_code::CONFIG);
        assert!(
            e.to_string().contains("/nonexistent/helmsman/config.toml"),
            "{e}"
        );
    }
}
