//! `--write-docs FILE`: a command's tables also written as a page of
//! `docs/results/`, under the command, the commit and the machine.

use std::path::PathBuf;

use anyhow::Context;
use helm_report::machine::Machine;
use helm_report::results::Provenance;

/// The option, flattened into a subcommand's arguments.
#[derive(clap::Args)]
pub(crate) struct DocsPage {
    /// Also write the tables, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

/// A page to be written, with what made it taken when the command started.
pub(crate) struct Started {
    page: PathBuf,
    provenance: Provenance,
}

impl DocsPage {
    /// Call first: the code measured is the checkout's as the command starts.
    pub(crate) fn start(&self) -> Option<Started> {
        let page = self.write_docs.clone()?;
        let machine = Machine::at_start();
        Some(Started {
            page,
            provenance: Provenance::here(super::command_line(), &machine),
        })
    }
}

impl Started {
    /// Writes the page: `title` over the provenance and `body`.
    pub(crate) fn write(&self, title: &str, body: &str) -> anyhow::Result<()> {
        helm_report::results::write(&self.page, title, &self.provenance, body)
            .with_context(|| format!("writing {}", self.page.display()))
    }
}
