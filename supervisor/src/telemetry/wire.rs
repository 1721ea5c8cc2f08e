//! What goes over zenoh, and how it is read back: pure, so the ship's side and
//! the shore's are tested against each other without a network.
//!
//! Every key is under `helmsman/<ship>/`. The loop's samples travel as their own
//! bytes (the fixed `#[repr(C)]` layout of `ipc-types`, without padding, which
//! the `bytemuck` derive checks when it compiles), so a shore program in any
//! language reads them with the layout's field list; the rest is JSON.

use ipc_types::{PilotEvent, RudderCommand, ShipState, LAYOUT_VERSION};
use pilot::alarm::ALL;
use serde::{Deserialize, Serialize};

/// The root of every key.
pub const ROOT: &str = "helmsman";

/// The kinds of message, each under its own key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A [`ShipState`]'s bytes, decimated to the telemetry's rate; the
    /// attachment is the telemetry's own count of states sent (u64, little
    /// endian), so a shore sees what the network lost.
    State,
    /// The [`RudderCommand`] answering the state sent just before it.
    Command,
    /// A [`PilotEvent`]'s bytes, every one, as it happens.
    PilotEvent,
    /// [`Alarms`] as JSON, on every change of the alarm masks.
    Alarms,
    /// [`Health`] as JSON, once a second.
    Health,
    /// The run's `summary.json`, once, at its end.
    Summary,
    /// What the run is (`crate::watch::state::RunFacts` as JSON: title,
    /// waypoints, duration, period), every 5 s for a view that joins late.
    Facts,
    /// Shore to ship: a `PilotCommand` sample's bytes, its attachment a
    /// `command::Envelope` (JSON).
    PilotCommand,
    /// Ship to shore: a `command::Reply` (JSON) for each command received.
    Reply,
}

impl Kind {
    /// Every kind, in the order a shore subscribes to them.
    pub const ALL: [Kind; 9] = [
        Kind::State,
        Kind::Command,
        Kind::PilotEvent,
        Kind::Alarms,
        Kind::Health,
        Kind::Summary,
        Kind::Facts,
        Kind::PilotCommand,
        Kind::Reply,
    ];

    /// The last part of the key.
    pub fn leaf(self) -> &'static str {
        match self {
            Kind::State => "state",
            Kind::Command => "command",
            Kind::PilotEvent => "pilot/event",
            Kind::Alarms => "alarms",
            Kind::Health => "health",
            Kind::Summary => "summary",
            Kind::Facts => "facts",
            Kind::PilotCommand => "pilot/command",
            Kind::Reply => "pilot/reply",
        }
    }

    /// The full key for `ship`.
    pub fn key(self, ship: &str) -> String {
        format!("{ROOT}/{ship}/{}", self.leaf())
    }

    /// The ship and kind a received key names; `None` for a key of no kind.
    pub fn of_key(key: &str) -> Option<(&str, Kind)> {
        let rest = key.strip_prefix(ROOT)?.strip_prefix('/')?;
        let (ship, leaf) = rest.split_once('/')?;
        let kind = Kind::ALL.into_iter().find(|k| k.leaf() == leaf)?;
        Some((ship, kind))
    }
}

/// Checks a ship's name for use in a key: 1-64 letters, digits, `-` or `_`
/// (zenoh gives `*`, `$`, `?`, `#` and `/` meanings of their own).
pub fn check_ship(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    if ok {
        Ok(())
    } else {
        Err(format!(
            "the ship's name {name:?} must be 1-64 letters, digits, '-' or '_'"
        ))
    }
}

/// A name for a key from any text (a scenario's file name): what is not a
/// letter, a digit, `-` or `_` becomes `-`.
pub fn ship_name_from(text: &str) -> String {
    let s: String = text
        .chars()
        .take(64)
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if s.is_empty() {
        "ship".into()
    } else {
        s
    }
}

/// Why a received sample was not taken.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refused {
    /// Not the size of the sample of this layout.
    Size {
        /// Bytes received.
        got: usize,
        /// Bytes of the sample.
        want: usize,
    },
    /// A sample of another layout version.
    Layout(u32),
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refused::Size { got, want } => write!(f, "{got} bytes where the sample has {want}"),
            Refused::Layout(v) => write!(
                f,
                "a sample of layout {v}, this program reads {LAYOUT_VERSION}"
            ),
        }
    }
}

/// A sample of the loop, as bytes.
pub fn bytes_of<T: bytemuck::Pod>(sample: &T) -> Vec<u8> {
    bytemuck::bytes_of(sample).to_vec()
}

/// A sample read back from its bytes, its size and layout version checked.
pub fn sample_of<T: bytemuck::Pod + Versioned>(bytes: &[u8]) -> Result<T, Refused> {
    let want = std::mem::size_of::<T>();
    if bytes.len() != want {
        return Err(Refused::Size {
            got: bytes.len(),
            want,
        });
    }
    let s: T = bytemuck::pod_read_unaligned(bytes);
    match s.layout_version() {
        LAYOUT_VERSION => Ok(s),
        v => Err(Refused::Layout(v)),
    }
}

/// A sample that says which layout it is.
pub trait Versioned {
    /// Its layout version field.
    fn layout_version(&self) -> u32;
}

impl Versioned for ShipState {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

impl Versioned for RudderCommand {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

impl Versioned for ipc_types::PilotCommand {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

impl Versioned for PilotEvent {
    fn layout_version(&self) -> u32 {
        self.layout_version
    }
}

/// The count carried as a state's attachment.
pub fn count_bytes(n: u64) -> [u8; 8] {
    n.to_le_bytes()
}

/// The count read back from an attachment.
pub fn count_of(bytes: &[u8]) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.try_into().ok()?))
}

/// The alarms a command sample shows, by their IEC 61162-1 numbers and texts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Alarms {
    /// Ship time of the command that changed them (s).
    pub t_s: f64,
    /// Active alarms: (number, text).
    pub active: Vec<(u16, String)>,
    /// Alarms not yet acknowledged, active or not.
    pub unacknowledged: Vec<(u16, String)>,
}

/// The alarms of a command sample, in the pilot's order.
pub fn alarms_of(c: &RudderCommand, t_s: f64) -> Alarms {
    let mut a = Alarms {
        t_s,
        active: Vec::new(),
        unacknowledged: Vec::new(),
    };
    for alarm in ALL {
        let (active, acknowledged) = alarm.state_in(c.alarms_active, c.alarms_unacknowledged);
        let (k, text) = alarm.alr();
        if active {
            a.active.push((k, text.to_string()));
        }
        if !acknowledged {
            a.unacknowledged.push((k, text.to_string()));
        }
    }
    a
}

/// The telemetry's health, once a second.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Health {
    /// Ship time of the newest state (s).
    pub t_s: f64,
    /// Sequence number of the newest state.
    pub state_sequence: u64,
    /// The loop's deadline misses, as the newest state counts them.
    pub deadline_misses: u64,
    /// Commands the plant refused, as the newest state counts them.
    pub refused_commands: u64,
    /// The plant holds a safe state (the supervisor's order).
    pub safe_state: bool,
    /// The state came from real sensors (a bridge), not a simulated plant.
    pub from_sensors: bool,
    /// Seconds since the telemetry took the newest state.
    pub state_age_s: Option<f64>,
    /// States the telemetry took from the loop.
    pub states_taken: u64,
    /// States the telemetry's tap lost (gaps in the loop's sequence).
    pub states_missed_by_tap: u64,
    /// Messages handed to zenoh.
    pub sent: u64,
    /// Messages dropped because the queue to the network was full.
    pub dropped: u64,
    /// Messages zenoh refused to send (an error, not congestion).
    pub send_errors: u64,
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn every_kind_reads_back_from_its_key() {
        for k in Kind::ALL {
            assert_eq!(Kind::of_key(&k.key("mv-ever_1")), Some(("mv-ever_1", k)));
        }
        assert_eq!(Kind::of_key("helmsman/a/nothing"), None);
        assert_eq!(Kind::of_key("other/a/state"), None);
        assert_eq!(Kind::of_key("helmsman/state"), None);
    }

    #[test]
    fn ship_names_that_zenoh_would_read_otherwise_are_refused() {
        for bad in ["", "a/b", "a*", "$x", "a b", &"x".repeat(65)] {
            assert!(check_ship(bad).is_err(), "{bad}");
        }
        check_ship("north-sea_2").unwrap();
        assert_eq!(ship_name_from("paper default.toml"), "paper-default-toml");
        assert_eq!(ship_name_from(""), "ship");
        check_ship(&ship_name_from(&"é/".repeat(80))).unwrap();
    }

    #[test]
    fn a_sample_comes_back_exactly_and_a_wrong_one_is_refused() {
        let s = ShipState {
            layout_version: LAYOUT_VERSION,
            sequence: 7,
            x_m: -12.5,
            heading_rad: f64::NAN,
            ..Default::default()
        };
        let back: ShipState = sample_of(&bytes_of(&s)).unwrap();
        assert_eq!(back.sequence, 7);
        assert_eq!(back.x_m, -12.5);
        assert!(back.heading_rad.is_nan());
        let b = bytes_of(&s);
        assert!(matches!(
            sample_of::<ShipState>(&b[1..]),
            Err(Refused::Size { .. })
        ));
        assert!(sample_of::<RudderCommand>(&b).is_err());
        let old = ShipState {
            layout_version: LAYOUT_VERSION - 1,
            ..s
        };
        assert_eq!(
            sample_of::<ShipState>(&bytes_of(&old)),
            Err(Refused::Layout(LAYOUT_VERSION - 1))
        );
        assert_eq!(count_of(&count_bytes(u64::MAX - 3)), Some(u64::MAX - 3));
        assert_eq!(count_of(&[1, 2]), None);
    }

    #[test]
    fn the_alarms_of_a_command_are_named() {
        let first = ALL[0];
        let c = RudderCommand {
            alarms_active: 0,
            alarms_unacknowledged: 0,
            ..Default::default()
        };
        let none = alarms_of(&c, 1.0);
        assert!(none.active.is_empty() && none.unacknowledged.is_empty());
        let (k, _) = first.alr();
        let bit = first.bit();
        let raised = RudderCommand {
            alarms_active: bit,
            alarms_unacknowledged: bit,
            ..c
        };
        let a = alarms_of(&raised, 2.0);
        assert_eq!(a.active.first().map(|x| x.0), Some(k), "{a:?}");
        assert_eq!(a.unacknowledged.len(), 1);
        let acknowledged = alarms_of(
            &RudderCommand {
                alarms_unacknowledged: 0,
                ..raised
            },
            3.0,
        );
        assert_eq!(
            (acknowledged.active.len(), acknowledged.unacknowledged.len()),
            (1, 0)
        );
    }
}
