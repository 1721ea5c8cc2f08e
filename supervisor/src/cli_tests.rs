//! The command line against what users type and what the docs say: negative
//! numbers reach the range checks, and every `supervisor ...` command the README
//! shows names options that exist.

use super::cli_command;

/// Every subcommand path with its command.
fn commands() -> Vec<(Vec<String>, clap::Command)> {
    fn walk(path: Vec<String>, c: &clap::Command, all: &mut Vec<(Vec<String>, clap::Command)>) {
        all.push((path.clone(), c.clone()));
        for s in c.get_subcommands() {
            let mut p = path.clone();
            p.push(s.get_name().to_string());
            walk(p, s, all);
        }
    }
    let mut all = Vec::new();
    let mut root = cli_command();
    root.build();
    walk(Vec::new(), &root, &mut all);
    all
}

#[test]
fn every_option_that_takes_a_value_takes_a_negative_number() {
    let mut checked = 0;
    for (path, c) in commands() {
        for a in c.get_arguments() {
            let (Some(long), true) = (a.get_long(), a.get_action().takes_values()) else {
                continue;
            };
            if a.is_positional() {
                continue;
            }
            let mut argv = vec!["supervisor".to_string()];
            argv.extend(path.iter().cloned());
            argv.extend([format!("--{long}"), "-5".into()]);
            if let Err(e) = cli_command().try_get_matches_from(&argv) {
                let msg = e.to_string();
                assert!(
                    !msg.contains("unexpected argument '-5'")
                        && !msg.contains("a value is required"),
                    "{}: -5 was not taken as a value:\n{msg}",
                    argv.join(" ")
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} options found");
}

/// The `supervisor ...` commands in a text: in code spans and code blocks, from
/// the word `supervisor` (a path ending in it too) to the end of the command.
fn shown_commands(text: &str) -> Vec<Vec<String>> {
    let mut pieces: Vec<&str> = Vec::new();
    let mut in_block = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if in_block {
            pieces.push(line);
        } else {
            pieces.extend(line.split('`').skip(1).step_by(2));
        }
    }
    let mut found = Vec::new();
    for p in pieces {
        let words: Vec<&str> = p.split_whitespace().collect();
        for (i, w) in words.iter().enumerate() {
            if w.rsplit('/').next() != Some("supervisor") {
                continue;
            }
            let cmd: Vec<String> = words[i + 1..]
                .iter()
                .take_while(|w| !matches!(**w, "|" | "&&" | ";" | "||" | ">" | "2>&1"))
                .map(|w| w.to_string())
                .collect();
            found.push(cmd);
        }
    }
    found
}

/// The options of the `supervisor ...` commands in `text` that their
/// subcommand does not have, each as a sentence.
fn unknown_options(text: &str) -> Vec<String> {
    let all = commands();
    let mut unknown = Vec::new();
    for words in shown_commands(text) {
        // The subcommand path: the longest run of words that names one.
        let mut path: Vec<String> = Vec::new();
        for w in words.iter().filter(|w| *w != "--") {
            let mut longer = path.clone();
            longer.push(w.clone());
            if all.iter().any(|(p, _)| *p == longer) {
                path = longer;
            } else if !w.starts_with('-') {
                break;
            }
        }
        let Some((_, c)) = all.iter().find(|(p, _)| *p == path) else {
            continue;
        };
        for w in words.iter().filter(|w| w.starts_with("--") && w.len() > 2) {
            let name = w[2..]
                .split('=')
                .next()
                .unwrap_or_default()
                .trim_end_matches(|ch: char| !ch.is_ascii_alphanumeric());
            // Placeholders (`--OPTION`, `--x.y`) are not option names.
            if name.is_empty()
                || name.contains('.')
                || name.chars().any(|ch| ch.is_ascii_uppercase())
            {
                continue;
            }
            let exists = name == "help"
                || name == "version"
                || c.get_arguments().any(|a| a.get_long() == Some(name));
            if !exists {
                unknown.push(format!(
                    "`supervisor {}` has --{name}, which `supervisor {}` does not have",
                    words.join(" "),
                    path.join(" ")
                ));
            }
        }
    }
    unknown
}

/// The README and every page of the docs.
const PAGES: [(&str, &str); 19] = [
    ("README.md", include_str!("../../README.md")),
    (
        "docs/user-guide.md",
        include_str!("../../docs/user-guide.md"),
    ),
    (
        "docs/ship-model.md",
        include_str!("../../docs/ship-model.md"),
    ),
    ("docs/paper.md", include_str!("../../docs/paper.md")),
    (
        "docs/beyond-the-paper.md",
        include_str!("../../docs/beyond-the-paper.md"),
    ),
    (
        "docs/real-time-loop.md",
        include_str!("../../docs/real-time-loop.md"),
    ),
    ("docs/faults.md", include_str!("../../docs/faults.md")),
    (
        "docs/sensor-bridge.md",
        include_str!("../../docs/sensor-bridge.md"),
    ),
    (
        "docs/chart-plotters.md",
        include_str!("../../docs/chart-plotters.md"),
    ),
    (
        "docs/development.md",
        include_str!("../../docs/development.md"),
    ),
    ("bench/README.md", include_str!("../../bench/README.md")),
    (
        "docs/performance.md",
        include_str!("../../docs/performance.md"),
    ),
    (
        "docs/design/controller.md",
        include_str!("../../docs/design/controller.md"),
    ),
    (
        "docs/design/ship-model.md",
        include_str!("../../docs/design/ship-model.md"),
    ),
    (
        "docs/design/ipc.md",
        include_str!("../../docs/design/ipc.md"),
    ),
    (
        "docs/design/nmea2000.md",
        include_str!("../../docs/design/nmea2000.md"),
    ),
    (
        "docs/design/navigation-filter.md",
        include_str!("../../docs/design/navigation-filter.md"),
    ),
    (
        "docs/design/sensed-twin.md",
        include_str!("../../docs/design/sensed-twin.md"),
    ),
    (
        "docs/design/telemetry.md",
        include_str!("../../docs/design/telemetry.md"),
    ),
];

#[test]
fn the_readme_names_only_options_that_exist() {
    let shown: usize = PAGES.iter().map(|(_, t)| shown_commands(t).len()).sum();
    assert!(shown > 20, "too few commands found: {shown}");
    for (name, text) in PAGES {
        let unknown = unknown_options(text);
        assert!(unknown.is_empty(), "{name}:\n{}", unknown.join("\n"));
    }
    // The check itself finds a wrong option, also after a subcommand path.
    let wrong = "`supervisor run --duraton-s 5` and `supervisor scenario check x --sett a=1`";
    assert_eq!(
        unknown_options(wrong).len(),
        2,
        "{:?}",
        unknown_options(wrong)
    );
}

#[test]
fn commands_are_found_in_spans_and_blocks() {
    let text = "Run `cargo run --release -p supervisor -- run --duration-s 5` or\n```\n./target/release/supervisor watch --plain | head\n```\n";
    let found = shown_commands(text);
    assert_eq!(
        found,
        vec![
            vec!["--", "run", "--duration-s", "5"],
            vec!["watch", "--plain"]
        ]
    );
}

/// GitHub's anchor for a heading: lower case, punctuation dropped, spaces to `-`.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// Every relative link of the README and the docs leads to a file of the
/// checkout, and every `#anchor` to a heading of its page.
#[test]
fn every_link_in_the_docs_leads_somewhere() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    for (name, text) in PAGES {
        let dir = root.join(name).parent().unwrap().to_path_buf();
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = &rest[..end];
            if target.contains("://") || target.is_empty() {
                continue;
            }
            let (file, frag) = target.split_once('#').unwrap_or((target, ""));
            let path = if file.is_empty() {
                root.join(name)
            } else {
                dir.join(file)
            };
            assert!(path.exists(), "{name}: the link ({target}) leads nowhere");
            if !frag.is_empty() {
                let page = std::fs::read_to_string(&path).unwrap();
                let found = page
                    .lines()
                    .filter(|l| l.starts_with('#'))
                    .any(|l| anchor(l.trim_start_matches('#')) == frag);
                assert!(found, "{name}: no heading for ({target})");
            }
            checked += 1;
        }
    }
    assert!(checked > 30, "only {checked} links");
}

/// Every page of `docs/results/` was written by the command it names, on code
/// that was committed, and says the machine: the mark, the three lines, a commit
/// that is neither unknown nor dirty.
#[test]
fn every_results_page_says_its_command_commit_and_machine() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/results");
    let mut pages = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "md") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let name = path.display();
        assert!(
            text.starts_with(helm_report::results::MARK),
            "{name}: not written by a command"
        );
        let line = |key: &str| {
            text.lines()
                .find_map(|l| l.strip_prefix(key))
                .unwrap_or_else(|| panic!("{name}: no `{key}` line"))
                .to_string()
        };
        assert!(line("- command: `").len() > 2, "{name}");
        let commit = line("- commit: `");
        assert!(
            !commit.contains("dirty") && !commit.contains("unknown"),
            "{name}: made on code that is not a commit ({commit})"
        );
        assert!(line("- machine: ").contains("cores"), "{name}");
        pages += 1;
    }
    assert!(pages > 0, "no results page in {}", dir.display());
}
