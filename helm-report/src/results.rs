//! Measured tables for the docs (`docs/results/`), each written whole by the
//! command that measured it, under a header that says that command, the commit
//! of the code and the machine: a table is never older than its header says, and
//! nobody edits one by hand.

use std::path::{Path, PathBuf};

use crate::machine::Machine;

/// The first line of every results file: the test that keeps them honest looks
/// for it.
pub const MARK: &str = "<!-- written by the command below; do not edit by hand -->";

/// Where a table came from.
#[derive(Debug, Clone)]
pub struct Provenance {
    /// The command line that made it, as a user would type it.
    pub command: String,
    /// `git describe`-like: the commit, with `-dirty` when the work tree had
    /// changes the commit does not hold.
    pub commit: String,
    /// The machine, in one line.
    pub machine: String,
}

impl Provenance {
    /// The command given, the checkout's commit (`unknown` outside a checkout)
    /// and `machine` as it was at the start of the measurement.
    pub fn here(command: String, machine: &Machine) -> Provenance {
        Provenance {
            command,
            commit: commit(),
            machine: machine.describe(),
        }
    }
}

/// This program's command line as a user would type it, under the name
/// `program` (not the path it was started by), quoted for a POSIX shell: an
/// argument such as `guidance.law="los"` pastes back as it was given.
pub fn command_line(program: &str) -> String {
    let args: Vec<String> = std::iter::once(program.to_string())
        .chain(std::env::args().skip(1))
        .collect();
    shell_words::join(args)
}

fn git(args: &[&str]) -> Option<String> {
    let o = std::process::Command::new("git")
        .args(args)
        .stderr(std::process::Stdio::null())
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// The checkout's commit, `-dirty` when its code has uncommitted changes. Changes
/// to the docs and to Markdown files do not count: they change no measurement, and
/// the results pages themselves are among them (`scripts/results` rewrites one
/// after the other).
pub fn commit() -> String {
    match git(&["rev-parse", "--short=12", "HEAD"]) {
        Some(c) => {
            let dirty = git(&[
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                ":(exclude)docs",
                ":(exclude,glob)**/*.md",
            ])
            .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{c}-dirty")
            } else {
                c
            }
        }
        None => "unknown".to_string(),
    }
}

/// The text of a results file: the mark, a title, the provenance, then `body`
/// (Markdown: the table and what it needs said beside it). The title is the
/// page's one top heading: a body with headings of its own (a report written
/// for its own file) has them moved one level down.
pub fn text(title: &str, p: &Provenance, body: &str) -> String {
    format!(
        "{MARK}\n# {title}\n\n- command: `{}`\n- commit: `{}`\n- machine: {}\n\n{}\n",
        p.command,
        p.commit,
        p.machine,
        below_title(body.trim_end())
    )
}

/// `body` with every heading one level down if it has a top-level one; lines in
/// fenced code (a shell comment is no heading) are left as they are.
fn below_title(body: &str) -> String {
    let headings = || {
        let mut fenced = false;
        body.lines().map(move |l| {
            if l.starts_with("```") {
                fenced = !fenced;
            }
            (l, !fenced && l.starts_with('#'))
        })
    };
    if !headings().any(|(l, h)| h && l.starts_with("# ")) {
        return body.to_string();
    }
    let lines: Vec<String> = headings()
        .map(|(l, h)| if h { format!("#{l}") } else { l.to_string() })
        .collect();
    lines.join("\n")
}

/// A results page a command was asked to write (`--write-docs FILE`): where,
/// and what made it, taken when the command starts, since the code measured is
/// the checkout's at that moment.
#[derive(Debug, Clone)]
pub struct Page {
    path: PathBuf,
    provenance: Provenance,
}

impl Page {
    /// Call before measuring: `program`'s command line, the commit and `machine`.
    pub fn start(program: &str, path: &Path, machine: &Machine) -> Page {
        Page {
            path: path.to_path_buf(),
            provenance: Provenance::here(command_line(program), machine),
        }
    }

    /// Writes [`text`] to the page; an error names the file.
    pub fn write(&self, title: &str, body: &str) -> std::io::Result<()> {
        let written = || {
            if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)?;
            }
            std::fs::write(&self.path, text(title, &self.provenance, body))
        };
        written().map_err(|e| {
            std::io::Error::new(e.kind(), format!("writing {}: {e}", self.path.display()))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_says_command_commit_and_machine() {
        let p = Provenance {
            command: "loop-sweep --quick".into(),
            commit: "abc".into(),
            machine: "a CPU, 2 cores".into(),
        };
        let t = text("Loop", &p, "| a |\n|---|\n| 1 |\n\n");
        assert!(t.starts_with(MARK));
        assert!(t.contains(
            "- command: `loop-sweep --quick`\n- commit: `abc`\n- machine: a CPU, 2 cores"
        ));
        assert!(t.ends_with("| 1 |\n"));
    }

    #[test]
    fn a_body_with_its_own_title_goes_below_the_page_title() {
        let p = Provenance {
            command: "campaign".into(),
            commit: "abc".into(),
            machine: "m".into(),
        };
        let body = "# Campaign\n\n## Medians\n\n```sh\n# a comment\n```\n";
        let t = text("The campaign", &p, body);
        assert_eq!(t.lines().filter(|l| l.starts_with("# ")).count(), 2, "{t}");
        assert!(t.contains("\n## Campaign\n\n### Medians\n\n```sh\n# a comment\n```"));
        // A body without a top heading is left as it is.
        assert!(text("T", &p, "## A\n").ends_with("\n## A\n"));
    }
}
