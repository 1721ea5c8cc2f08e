//! Commands from shore: who may send them and how the ship knows. A remote
//! command is a `PilotCommand` sample's bytes on `helmsman/<ship>/pilot/command`
//! with an attachment naming its sender and carrying an HMAC-SHA256 of the ship's
//! name, the sender's name and the sample under a key both sides hold. The
//! sample's `stamp_ns` is the sender's UNIX time: a command older or newer than
//! the ship allows, or not newer than the last one taken from that sender, is a
//! replay and is refused. Everything else the ship refuses too, and says why
//! on `helmsman/<ship>/pilot/reply`; nothing is passed to the pilot unchecked.

use std::collections::BTreeMap;
use std::path::Path;

use hmac::{Hmac, Mac};
use ipc_types::PilotCommand;
use serde::{Deserialize, Serialize};
use sha2::Sha256;

/// The least key length (bytes).
pub const MIN_KEY_BYTES: usize = 16;

/// A shared access key, read from a file only its owner may read.
#[derive(Clone)]
pub struct Key(Vec<u8>);

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({} bytes)", self.0.len())
    }
}

impl Key {
    /// Reads `file`: its bytes, surrounding white space trimmed, at least
    /// [`MIN_KEY_BYTES`] of them; refused when others than its owner may read it.
    pub fn read(file: &Path) -> Result<Key, String> {
        use std::os::unix::fs::PermissionsExt;
        let say = |e: &dyn std::fmt::Display| format!("the access key {}: {e}", file.display());
        let mode = std::fs::metadata(file)
            .map_err(|e| say(&e))?
            .permissions()
            .mode();
        if mode & 0o077 != 0 {
            return Err(say(&format_args!(
                "others may read it (mode {:o}): chmod 600 it",
                mode & 0o777
            )));
        }
        let bytes = std::fs::read(file).map_err(|e| say(&e))?;
        Key::from_bytes(bytes.trim_ascii()).map_err(|e| say(&e))
    }

    /// A key from its bytes.
    pub fn from_bytes(bytes: &[u8]) -> Result<Key, String> {
        if bytes.len() < MIN_KEY_BYTES {
            return Err(format!(
                "{} bytes, at least {MIN_KEY_BYTES} are needed (e.g. `head -c 32 /dev/urandom | base64 > key`)",
                bytes.len()
            ));
        }
        Ok(Key(bytes.to_vec()))
    }

    fn mac(&self, ship: &str, from: &str, sample: &[u8]) -> Hmac<Sha256> {
        // The key is any length: HMAC takes every length, so this cannot fail.
        let mut m = <Hmac<Sha256> as Mac>::new_from_slice(&self.0)
            .unwrap_or_else(|_| unreachable!("HMAC takes keys of any length"));
        for part in [ship.as_bytes(), b"\n", from.as_bytes(), b"\n", sample] {
            m.update(part);
        }
        m
    }

    /// The tag of `sample` sent by `from` to `ship`, as hex.
    pub fn tag(&self, ship: &str, from: &str, sample: &[u8]) -> String {
        self.mac(ship, from, sample)
            .finalize()
            .into_bytes()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }

    /// Whether `tag` (hex) is the tag of `sample`, compared in constant time.
    fn verifies(&self, ship: &str, from: &str, sample: &[u8], tag: &str) -> bool {
        let Some(bytes) = unhex(tag) else {
            return false;
        };
        self.mac(ship, from, sample).verify_slice(&bytes).is_ok()
    }
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    if !s.len().is_multiple_of(2) || !s.is_ascii() {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok())
        .collect()
}

/// A remote command's attachment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The sender's name, for the record (1-64 characters).
    pub from: String,
    /// The HMAC-SHA256 tag (hex).
    pub mac: String,
}

/// The ship's answer on `helmsman/<ship>/pilot/reply`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reply {
    /// The sender named in the command.
    pub from: String,
    /// The command's own stamp (the sender's UNIX time, ns): which command.
    pub stamp_ns: u64,
    /// Passed to the pilot; the pilot's own answer is then the pilot event
    /// with [`Reply::id`].
    pub passed: bool,
    /// Why it was not passed.
    pub refusal: Option<String>,
    /// The number it carries in the loop, when passed.
    pub id: Option<u64>,
}

/// The ship's rules for remote commands and what it has taken.
#[derive(Debug)]
pub struct Gate {
    ship: String,
    key: Option<Key>,
    max_age_ns: u64,
    last: BTreeMap<String, u64>,
}

impl Gate {
    /// The gate of `ship`: no key, no remote command at all.
    pub fn new(ship: &str, key: Option<Key>, max_age_s: f64) -> Gate {
        Gate {
            ship: ship.to_string(),
            key,
            max_age_ns: (max_age_s * 1e9) as u64,
            last: BTreeMap::new(),
        }
    }

    /// Checks a command received at `now_unix_ns`; the sample to pass on.
    pub fn check(
        &mut self,
        payload: &[u8],
        envelope: Option<&Envelope>,
        now_unix_ns: u64,
    ) -> Result<PilotCommand, String> {
        let Some(key) = &self.key else {
            return Err("this ship takes no commands from shore (no access key given)".into());
        };
        let e = envelope.ok_or("the command carries no sender and no key's tag")?;
        if e.from.is_empty() || e.from.chars().count() > 64 {
            return Err("the sender's name must be 1-64 characters".into());
        }
        if !key.verifies(&self.ship, &e.from, payload, &e.mac) {
            return Err("the key's tag does not match: wrong key, or altered on the way".into());
        }
        let c: PilotCommand = super::wire::sample_of(payload).map_err(|r| r.to_string())?;
        let age = now_unix_ns.abs_diff(c.stamp_ns);
        if age > self.max_age_ns {
            return Err(format!(
                "stamped {:.1} s from the ship's clock, more than the {:.0} s allowed (a replay, or clocks apart)",
                age as f64 / 1e9,
                self.max_age_ns as f64 / 1e9
            ));
        }
        if self.last.get(&e.from).is_some_and(|&l| c.stamp_ns <= l) {
            return Err("not newer than the last command taken from this sender (a replay)".into());
        }
        self.last.insert(e.from.clone(), c.stamp_ns);
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use ipc_types::{pilot_command, LAYOUT_VERSION};

    fn sample(stamp_ns: u64) -> Vec<u8> {
        super::super::wire::bytes_of(&PilotCommand {
            layout_version: LAYOUT_VERSION,
            command: pilot_command::TRACK,
            stamp_ns,
            ..Default::default()
        })
    }

    fn sent(key: &Key, from: &str, payload: &[u8]) -> Envelope {
        Envelope {
            from: from.into(),
            mac: key.tag("mv-a", from, payload),
        }
    }

    #[test]
    fn only_a_fresh_command_under_the_right_key_passes_and_only_once() {
        let key = Key::from_bytes(b"0123456789abcdef-shared").unwrap();
        let other = Key::from_bytes(b"0123456789abcdef-guessed").unwrap();
        let now = 1_800_000_000_000_000_000u64;
        let mut g = Gate::new("mv-a", Some(key.clone()), 30.0);
        let p = sample(now - 1_000_000_000);
        assert!(g
            .check(&p, Some(&sent(&other, "office", &p)), now)
            .unwrap_err()
            .contains("does not match"));
        assert!(g.check(&p, None, now).unwrap_err().contains("no sender"));
        // A tag made for another ship, or another sender, does not pass.
        let mut e = sent(&key, "office", &p);
        e.from = "intruder".into();
        assert!(g.check(&p, Some(&e), now).is_err());
        let mut altered = p.clone();
        altered[4] ^= 1;
        assert!(g
            .check(&altered, Some(&sent(&key, "office", &p)), now)
            .is_err());
        let c = g.check(&p, Some(&sent(&key, "office", &p)), now).unwrap();
        assert_eq!(c.command, pilot_command::TRACK);
        assert!(g
            .check(&p, Some(&sent(&key, "office", &p)), now)
            .unwrap_err()
            .contains("replay"));
        let stale = sample(now - 31_000_000_000);
        assert!(g
            .check(&stale, Some(&sent(&key, "bridge-2", &stale)), now)
            .unwrap_err()
            .contains("31.0 s"));
        let later = sample(now);
        g.check(&later, Some(&sent(&key, "office", &later)), now)
            .unwrap();
    }

    #[test]
    fn without_a_key_nothing_passes_and_short_keys_are_refused() {
        let mut g = Gate::new("mv-a", None, 30.0);
        let p = sample(5);
        let key = Key::from_bytes(&[7u8; 16]).unwrap();
        assert!(g
            .check(&p, Some(&sent(&key, "o", &p)), 5)
            .unwrap_err()
            .contains("no commands from shore"));
        assert!(Key::from_bytes(b"short")
            .unwrap_err()
            .contains("at least 16"));
        assert_eq!(unhex("0aff"), Some(vec![10, 255]));
        assert_eq!(unhex("0g"), None);
        assert_eq!(unhex("abc"), None);
    }

    #[test]
    fn a_key_file_others_may_read_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let f = std::env::temp_dir().join(format!("hm-key-{}", std::process::id()));
        std::fs::write(&f, "  a-long-enough-shared-secret\n").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).unwrap();
        assert!(Key::read(&f).unwrap_err().contains("chmod 600"));
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert_eq!(Key::read(&f).unwrap().0, b"a-long-enough-shared-secret");
        std::fs::remove_file(&f).unwrap();
    }
}
