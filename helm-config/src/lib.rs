//! # helm-config
//!
//! The one TOML reader of the workspace: ship files, scenarios, studies and the
//! process configurations the supervisor writes all go through [`read_toml`] or
//! [`read_toml_with_overrides`], and every failure is one [`ConfigError`] that names
//! the file, the key and what was expected.

use std::path::PathBuf;

pub mod shipped;

/// A ship or environment description that could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// File that failed.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A file named on the command line is not where it was looked for.
    #[error("{path}: not found (looked at {tried}); {hint}")]
    NotFound {
        /// The path as given.
        path: PathBuf,
        /// Every place looked at, in order.
        tried: String,
        /// What to do about it.
        hint: String,
    },
    /// The file is not valid TOML, has an unknown key, or a value of the wrong type.
    #[error("{path}: {message}")]
    Parse {
        /// File that failed.
        path: PathBuf,
        /// Parser message (names the key and line).
        message: String,
    },
    /// A value is outside its physical or numerical range.
    #[error("{path}: {key} = {value}: expected {expected}")]
    Invalid {
        /// File that holds the value.
        path: PathBuf,
        /// Dotted key of the value, e.g. `principal.length_pp_m`.
        key: String,
        /// The offending value as written.
        value: String,
        /// The accepted range in words.
        expected: String,
    },
}

/// One end of a range that depends on another value: the value and how it is
/// named (`control.adaptive.h_min`, `0.2 principal.length_pp_m`).
#[derive(Debug, Clone, Copy)]
pub struct Bound<'a> {
    /// The bound.
    pub value: f64,
    /// What it is, in words.
    pub name: &'a str,
}

impl<'a> Bound<'a> {
    /// The bound `value`, named `name`.
    pub fn key(name: &'a str, value: f64) -> Bound<'a> {
        Bound { value, name }
    }
}

/// Range checks for one file, so each failure names the file and the key.
pub struct Validator<'a> {
    /// File the values come from.
    pub path: &'a std::path::Path,
}

/// One range check as the code makes it, for the reference page
/// ([`recording_checks`]): the file, the dotted key and the accepted values.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// File of the value.
    pub path: PathBuf,
    /// Dotted key, e.g. `timing.plant_step_s`.
    pub key: String,
    /// The accepted values in words.
    pub expected: String,
}

thread_local! {
    static CHECKS: std::cell::RefCell<Option<Vec<Check>>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` and returns, with its result, every check a [`Validator`] made on this
/// thread meanwhile: the reference page takes the ranges from the code that
/// enforces them, so the two cannot differ.
pub fn recording_checks<R>(f: impl FnOnce() -> R) -> (R, Vec<Check>) {
    CHECKS.with(|c| *c.borrow_mut() = Some(Vec::new()));
    let r = f();
    let checks = CHECKS.with(|c| c.borrow_mut().take()).unwrap_or_default();
    (r, checks)
}

impl Validator<'_> {
    fn note(&self, key: &str, expected: impl FnOnce() -> String) {
        CHECKS.with(|c| {
            if let Some(list) = c.borrow_mut().as_mut() {
                list.push(Check {
                    path: self.path.to_path_buf(),
                    key: key.to_string(),
                    expected: expected(),
                });
            }
        });
    }

    /// Requires `ok`, a rule over more than one value or of a form (a whole
    /// multiple, a table only with another), stated as `expected`.
    pub fn require(
        &self,
        ok: bool,
        key: &str,
        value: impl std::fmt::Display,
        expected: &str,
    ) -> Result<(), ConfigError> {
        self.note(key, || expected.to_string());
        if ok {
            Ok(())
        } else {
            Err(self.expected(key, expected, value))
        }
    }

    fn invalid(&self, key: &str, value: f64, expected: String) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            value: format!("{value}"),
            expected,
        }
    }

    /// Requires a finite value within `[lo, hi]`.
    pub fn range(&self, key: &str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
        self.note(key, || format!("[{lo}, {hi}]"));
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, value, format!("a finite number in [{lo}, {hi}]")))
        }
    }

    /// Requires a finite value within `[lo, hi]` where a bound is another key's
    /// value (or derived from it), so the message and the reference page name it.
    pub fn within(&self, key: &str, value: f64, lo: Bound, hi: Bound) -> Result<(), ConfigError> {
        let text = format!("[{}, {}]", lo.name, hi.name);
        self.note(key, || text.clone());
        if value.is_finite() && value >= lo.value && value <= hi.value {
            Ok(())
        } else {
            Err(self.invalid(
                key,
                value,
                format!("a finite number in {text} = [{}, {}]", lo.value, hi.value),
            ))
        }
    }

    /// Requires a finite value strictly greater than zero and at most `hi`.
    pub fn positive(&self, key: &str, value: f64, hi: f64) -> Result<(), ConfigError> {
        self.note(key, || format!("(0, {hi}]"));
        if value.is_finite() && value > 0.0 && value <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, value, format!("a finite number in (0, {hi}]")))
        }
    }

    /// The error for a value that is not of the expected form (an address, a
    /// name), with the form in words.
    pub fn expected(
        &self,
        key: &str,
        expected: &str,
        value: impl std::fmt::Display,
    ) -> ConfigError {
        ConfigError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// Requires any finite value.
    pub fn finite(&self, key: &str, value: f64) -> Result<(), ConfigError> {
        self.note(key, || "finite".to_string());
        if value.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(key, value, "a finite number".to_string()))
        }
    }
}

/// Reads and parses a TOML file into `T`, refusing unknown keys (the types use
/// `deny_unknown_fields`).
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T, ConfigError> {
    let text = read_config_text(path)?;
    parse_toml(path, &text)
}

/// The largest configuration file read (bytes): the shipped ones are under 20 KiB.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// The text of a configuration file: only a regular file of at most
/// [`MAX_CONFIG_BYTES`], checked before it is opened, so that a FIFO (which
/// would block the open) or `/dev/zero` (which never ends) named as a scenario
/// or ship file is an error at once, not a hang or a machine out of memory.
pub fn read_config_text(path: &std::path::Path) -> Result<String, ConfigError> {
    let io = |source: std::io::Error| ConfigError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        return Err(io(std::io::Error::other(
            "not a regular file (a folder, a FIFO or a device): a configuration is a file",
        )));
    }
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(io(std::io::Error::other(format!(
            "{} bytes: larger than any configuration ({} MiB at most)",
            meta.len(),
            MAX_CONFIG_BYTES >> 20
        ))));
    }
    std::fs::read_to_string(path).map_err(io)
}

/// Parses TOML text that came from `path` (used for error messages only).
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    text: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Applies `key=value` overrides (dotted keys, TOML values) to a parsed document,
/// so a study can vary one coefficient without editing the file.
pub fn apply_overrides(
    path: &std::path::Path,
    doc: &mut toml::Value,
    overrides: &[String],
) -> Result<(), ConfigError> {
    for item in overrides {
        let bad = |message: String| ConfigError::Parse {
            path: path.to_path_buf(),
            message: format!("override `{item}`: {message}"),
        };
        let (key, raw) = item
            .split_once('=')
            .ok_or_else(|| bad("expected key=value".to_string()))?;
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {}", raw.trim()))
            .map_err(|e| bad(format!("value is not TOML: {e}")))?
            .remove("v")
            .ok_or_else(|| bad("empty value".to_string()))?;
        let mut node = &mut *doc;
        let parts: Vec<&str> = key.trim().split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let table = node
                .as_table_mut()
                .ok_or_else(|| bad(format!("`{part}` is not inside a table")))?;
            // A key or table the file leaves out (an optional one) is added: a
            // misspelt one is refused when the document is read into its types,
            // which know every key and name the wrong one.
            if i + 1 == parts.len() {
                table.insert((*part).to_string(), value.clone());
                break;
            }
            node = table
                .entry((*part).to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        }
    }
    Ok(())
}

/// Like [`read_toml_with_overrides`], for a format that has grown: `defaults` is
/// TOML holding the documented defaults of tables added later (`[control.helm]`),
/// and each such table the file lacks is filled in from it (a file written before
/// the table existed), where the file has the table's parent: a file without
/// `[control]` at all is refused for that, not half filled. Returns the value and
/// the dotted keys of the tables that were filled.
pub fn read_toml_filling<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    overrides: &[String],
    defaults: &str,
) -> Result<(T, Vec<String>), ConfigError> {
    let defaults: toml::Table = toml::from_str(defaults).map_err(|e| ConfigError::Parse {
        path: path.to_path_buf(),
        message: format!("the built-in defaults of later tables: {e}"),
    })?;
    let text = read_config_text(path)?;
    let mut doc: toml::Value = parse_toml(path, &text)?;
    let mut filled = Vec::new();
    if let Some(top) = doc.as_table_mut() {
        for (k, v) in &defaults {
            if let (Some(toml::Value::Table(t)), toml::Value::Table(d)) = (top.get_mut(k), v) {
                fill_tables(t, d, k, &mut filled);
            }
        }
    }
    if filled.is_empty() {
        return read_toml_with_overrides(path, overrides).map(|v| (v, filled));
    }
    apply_overrides(path, &mut doc, overrides)?;
    from_document(path, doc).map(|v| (v, filled))
}

/// Puts every table of `defaults` that `table` (at dotted key `at`) lacks into it,
/// and goes down into the ones both have; keys that are not tables are the file's.
fn fill_tables(
    table: &mut toml::Table,
    defaults: &toml::Table,
    at: &str,
    filled: &mut Vec<String>,
) {
    for (k, v) in defaults {
        let key = format!("{at}.{k}");
        match (table.get_mut(k), v) {
            (None, toml::Value::Table(_)) => {
                table.insert(k.clone(), v.clone());
                filled.push(key);
            }
            (Some(toml::Value::Table(t)), toml::Value::Table(d)) => fill_tables(t, d, &key, filled),
            _ => {}
        }
    }
}

/// A parsed document into `T`. It has no lines to point at: the error names the
/// key instead (`environment.beaufort: invalid type: floating point, expected u8`).
fn from_document<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    doc: toml::Value,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(doc).map_err(|e| ConfigError::Parse {
        path: path.to_path_buf(),
        message: format!("{}: {}", e.path(), e.inner().to_string().trim_end()),
    })
}

/// Reads a TOML file, applies overrides, and deserialises it into `T`.
pub fn read_toml_with_overrides<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    overrides: &[String],
) -> Result<T, ConfigError> {
    let text = read_config_text(path)?;
    if overrides.is_empty() {
        // Straight from the text, so errors keep their line and column.
        return parse_toml(path, &text);
    }
    let mut doc: toml::Value = parse_toml(path, &text)?;
    apply_overrides(path, &mut doc, overrides)?;
    from_document(path, doc)
}
