//! The subcommands of `supervisor`, one file each with its own arguments; `main.rs`
//! is the command line and a dispatch. `run` and `watch` start the runtime
//! (`supervisor::run`, `supervisor::live`); the others are offline and call the
//! studies.

pub mod campaign;
pub mod ftdo_convergence;
pub mod identify_nomoto;
pub mod manoeuvre;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod sensitivity;
pub mod simulate;
pub mod validate;

mod ship;

use std::path::{Path, PathBuf};

use anyhow::Context;

pub use ship::ShipArgs;

/// A file named on the command line, found wherever the program is started
/// (`helm_config::shipped`: as given, `$HELMSMAN_HOME`, the checkout, built in).
pub fn found(path: &Path) -> anyhow::Result<PathBuf> {
    Ok(helm_config::shipped::locate(path)?)
}

/// Creates the folder `path` will be written into.
pub fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}
