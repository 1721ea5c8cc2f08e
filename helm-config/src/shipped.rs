//! The scenarios, ships, references and studies helmsman ships with, built into
//! every program, and how a file named on the command line is found: so that an
//! installed `supervisor` works from any folder, with or without the checkout.
//!
//! A path that exists as given is used as given. A relative one that does not is
//! looked for, in order, under `$HELMSMAN_HOME`, in the checkout the program was
//! built in (found from its own path, `target/release/..`), and last among the
//! built-in copies, written once to a cache folder keyed by their content so that
//! the rest of the program reads real files (a ship path relative to its scenario
//! keeps working).

use std::path::{Path, PathBuf};

use crate::ConfigError;

/// Every shipped file, by its path under `scenarios/`.
pub const FILES: &[(&str, &str)] = &[
    (
        "bridge-defaults.toml",
        include_str!("../../scenarios/bridge-defaults.toml"),
    ),
    (
        "bridge-replay.toml",
        include_str!("../../scenarios/bridge-replay.toml"),
    ),
    (
        "campaign-sensors.toml",
        include_str!("../../scenarios/campaign-sensors.toml"),
    ),
    (
        "campaign.toml",
        include_str!("../../scenarios/campaign.toml"),
    ),
    (
        "kvlcc2-sensitivity.toml",
        include_str!("../../scenarios/kvlcc2-sensitivity.toml"),
    ),
    (
        "north-sea-pilot.toml",
        include_str!("../../scenarios/north-sea-pilot.toml"),
    ),
    (
        "north-sea-route.toml",
        include_str!("../../scenarios/north-sea-route.toml"),
    ),
    (
        "paper-hil.toml",
        include_str!("../../scenarios/paper-hil.toml"),
    ),
    (
        "paper-retuned.toml",
        include_str!("../../scenarios/paper-retuned.toml"),
    ),
    ("paper.toml", include_str!("../../scenarios/paper.toml")),
    (
        "reference/simman2008-marin-kvlcc2.toml",
        include_str!("../../scenarios/reference/simman2008-marin-kvlcc2.toml"),
    ),
    (
        "routes/north-sea.gpx",
        include_str!("../../scenarios/routes/north-sea.gpx"),
    ),
    (
        "routes/north-sea.nmea",
        include_str!("../../scenarios/routes/north-sea.nmea"),
    ),
    (
        "routes/north-sea.rtz",
        include_str!("../../scenarios/routes/north-sea.rtz"),
    ),
    (
        "section-defaults.toml",
        include_str!("../../scenarios/section-defaults.toml"),
    ),
    (
        "sharp-turns.toml",
        include_str!("../../scenarios/sharp-turns.toml"),
    ),
    (
        "ships/kvlcc2.toml",
        include_str!("../../scenarios/ships/kvlcc2.toml"),
    ),
    (
        "ships/tianjin.toml",
        include_str!("../../scenarios/ships/tianjin.toml"),
    ),
    (
        "tianjin-rudders.toml",
        include_str!("../../scenarios/tianjin-rudders.toml"),
    ),
];

/// The shipped file `name` names: `scenarios/ships/kvlcc2.toml`, `ships/kvlcc2.toml`
/// and, for a scenario, `paper-retuned` all name one.
pub fn key_of(name: &Path) -> Option<&'static str> {
    let s = name.to_str()?.trim_start_matches("./");
    let s = s.strip_prefix("scenarios/").unwrap_or(s);
    let with_ext = format!("{s}.toml");
    FILES
        .iter()
        .map(|(k, _)| *k)
        .find(|k| *k == s || (!s.ends_with(".toml") && *k == with_ext))
}

/// The text of a shipped file.
pub fn text_of(key: &str) -> Option<&'static str> {
    FILES.iter().find(|(k, _)| *k == key).map(|(_, t)| *t)
}

/// Finds `path` (module doc for the order); the error names every place tried.
pub fn locate(path: &Path) -> Result<PathBuf, ConfigError> {
    if path.exists() || path.is_absolute() {
        return Ok(path.to_path_buf());
    }
    let key = key_of(path);
    let mut tried = vec![absolute(path)];
    let mut candidates = Vec::new();
    if let Some(home) = std::env::var_os("HELMSMAN_HOME") {
        let home = PathBuf::from(home);
        candidates.push(home.join(path));
        if let Some(k) = key {
            candidates.push(home.join("scenarios").join(k));
        }
    }
    if let Some(k) = key {
        candidates.extend(
            checkout_roots()
                .into_iter()
                .map(|r| r.join("scenarios").join(k)),
        );
    }
    for c in candidates {
        if c.is_file() {
            return Ok(c);
        }
        tried.push(c);
    }
    if let Some(k) = key {
        return extracted(k);
    }
    Err(ConfigError::NotFound {
        path: path.to_path_buf(),
        tried: tried
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        hint: format!(
            "give the file's path, or set HELMSMAN_HOME to a helmsman checkout; shipped: {}",
            FILES
                .iter()
                .map(|(k, _)| format!("scenarios/{k}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}

/// `path` from the current folder, for messages.
fn absolute(path: &Path) -> PathBuf {
    std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf())
}

/// The folders above this program's own file that hold a `scenarios/` folder:
/// the checkout a `target/release/supervisor` was built in.
fn checkout_roots() -> Vec<PathBuf> {
    let Ok(exe) = std::env::current_exe() else {
        return Vec::new();
    };
    exe.ancestors()
        .skip(1)
        .filter(|d| d.join("scenarios").is_dir() && d.join("Cargo.toml").is_file())
        .map(Path::to_path_buf)
        .collect()
}

/// The built-in copy of `key`, after writing every built-in file once under the
/// cache folder (`$XDG_CACHE_HOME`, `~/.cache` or the temp folder).
fn extracted(key: &str) -> Result<PathBuf, ConfigError> {
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir);
    let root = base
        .join("helmsman")
        .join(format!("shipped-{:016x}", content_hash()))
        .join("scenarios");
    for (k, text) in FILES {
        let file = root.join(k);
        if std::fs::read_to_string(&file).is_ok_and(|t| t == *text) {
            continue;
        }
        write_whole(&file, text).map_err(|source| ConfigError::Io {
            path: file.clone(),
            source,
        })?;
    }
    Ok(root.join(key))
}

/// Writes through a temporary file and a rename, so a reader started at the same
/// time (a campaign's shards) never sees half a file.
fn write_whole(file: &Path, text: &str) -> std::io::Result<()> {
    if let Some(dir) = file.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = file.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, file)
}

/// FNV-1a over every name and text: a new build with other files gets its own folder.
fn content_hash() -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for (k, t) in FILES {
        for b in k.bytes().chain([0]).chain(t.bytes()).chain([0]) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
    }

    fn files_under(dir: &Path, prefix: &str, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let e = e.unwrap_or_else(|e| panic!("{e}"));
            let name = format!("{prefix}{}", e.file_name().to_string_lossy());
            if e.path().is_dir() {
                files_under(&e.path(), &format!("{name}/"), out);
            } else if [".toml", ".gpx", ".rtz", ".nmea"]
                .iter()
                .any(|x| name.ends_with(x))
            {
                out.push(name);
            }
        }
    }

    #[test]
    fn every_toml_under_scenarios_is_built_in() {
        let mut on_disk = Vec::new();
        files_under(&shipped_dir(), "", &mut on_disk);
        on_disk.sort();
        let built_in: Vec<String> = FILES.iter().map(|(k, _)| k.to_string()).collect();
        assert_eq!(
            on_disk, built_in,
            "add the file to helm_config::shipped::FILES (sorted) so installed programs have it"
        );
    }

    #[test]
    fn names_find_their_shipped_file() {
        assert_eq!(
            key_of(Path::new("scenarios/ships/kvlcc2.toml")),
            Some("ships/kvlcc2.toml")
        );
        assert_eq!(
            key_of(Path::new("ships/kvlcc2.toml")),
            Some("ships/kvlcc2.toml")
        );
        assert_eq!(
            key_of(Path::new("paper-retuned")),
            Some("paper-retuned.toml")
        );
        assert_eq!(
            key_of(Path::new("./scenarios/paper.toml")),
            Some("paper.toml")
        );
        assert_eq!(key_of(Path::new("mine.toml")), None);
    }

    #[test]
    fn the_built_in_copy_is_written_whole_and_reads_back() {
        let p = extracted("ships/tianjin.toml").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            std::fs::read_to_string(&p).ok().as_deref(),
            text_of("ships/tianjin.toml")
        );
        // The scenario's relative ship path works from the copy too.
        let scn = p
            .parent()
            .and_then(Path::parent)
            .map(|d| d.join("paper.toml"));
        assert!(scn.is_some_and(|s| s.is_file()));
    }

    #[test]
    fn a_file_found_nowhere_names_where_it_was_looked_for() {
        let err = locate(Path::new("no/such/scenario.toml")).expect_err("nowhere");
        let text = err.to_string();
        assert!(text.contains("no/such/scenario.toml: not found"), "{text}");
        assert!(text.contains("HELMSMAN_HOME"), "{text}");
        assert!(text.contains("scenarios/paper-retuned.toml"), "{text}");
    }
}
