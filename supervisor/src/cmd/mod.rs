//! The subcommands of `supervisor`, one file each with its own arguments; `main.rs`
//! is the command line and a dispatch. `run` and `watch` start the runtime
//! (`supervisor::run`, `supervisor::live`); the others are offline and call the
//! studies.

pub(crate) mod campaign;
pub(crate) mod ftdo_convergence;
pub(crate) mod identify_nomoto;
pub(crate) mod manoeuvre;
pub(crate) mod pilot;
pub(crate) mod plot;
pub(crate) mod route;
pub(crate) mod run;
pub(crate) mod scenario;
pub(crate) mod sensitivity;
pub(crate) mod sensors;
pub(crate) mod simulate;
pub(crate) mod validate;

mod docs_page;
mod ship;

use std::path::{Path, PathBuf};

use anyhow::Context;

pub(crate) use docs_page::DocsPage;
pub(crate) use ship::ShipArgs;

/// A file named on the command line, found wherever the program is started
/// (`helm_config::shipped`: as given, `$HELMSMAN_HOME`, the checkout, built in).
pub(crate) fn found(path: &Path) -> anyhow::Result<PathBuf> {
    Ok(helm_config::shipped::locate(path)?)
}

/// For a results page's title: the scenario values a command line changed, so
/// two pages of one scenario say how they differ.
pub(crate) fn with_overrides(overrides: &[String]) -> String {
    if overrides.is_empty() {
        String::new()
    } else {
        format!(", with {}", overrides.join(", "))
    }
}

/// Creates the folder `path` will be written into.
pub(crate) fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    Ok(())
}
