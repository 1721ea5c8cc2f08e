//! `--write-docs FILE`: a command's tables also written as a page of
//! `docs/results/`, under the command, the commit and the machine.

use std::path::PathBuf;

use helm_report::machine::Machine;
use helm_report::results::Page;

/// The option, flattened into a subcommand's arguments.
#[derive(clap::Args)]
pub(crate) struct DocsPage {
    /// Also write the tables, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
}

impl DocsPage {
    /// Call first: the code measured is the checkout's as the command starts.
    pub(crate) fn start(&self) -> Option<Page> {
        let path = self.write_docs.as_deref()?;
        Some(Page::start("supervisor", path, &Machine::at_start()))
    }
}
