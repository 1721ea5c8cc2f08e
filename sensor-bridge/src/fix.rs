//! What one NMEA sentence or NMEA 2000 message says about the ship, and how the
//! lines that say nothing usable are counted.

use std::fmt;

/// Where a [`Fix`] came from: the sentence type or the PGN.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Source {
    /// Not from any input (a field never received).
    #[default]
    None,
    /// An NMEA 0183 sentence, by its three-letter type.
    Nmea0183([u8; 3]),
    /// An NMEA 2000 message, by its PGN.
    Nmea2000(u32),
}

impl Source {
    /// The sentence type (`HDG`) or the PGN (`127250`); empty for [`Source::None`].
    pub fn label(&self) -> String {
        match self {
            Source::None => String::new(),
            Source::Nmea0183(t) => String::from_utf8_lossy(t).into_owned(),
            Source::Nmea2000(pgn) => pgn.to_string(),
        }
    }
}

/// The ship data in one sentence or message. Every field is optional; angles are in
/// degrees (they arrive in degrees, and are converted to radians only where the
/// state is assembled), speeds in m/s.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Fix {
    /// The sentence or message.
    pub source: Source,
    /// UTC time of day the data refers to (s since midnight).
    pub time_of_day_s: Option<f64>,
    /// WGS-84 latitude (deg, north positive).
    pub lat_deg: Option<f64>,
    /// WGS-84 longitude (deg, east positive).
    pub lon_deg: Option<f64>,
    /// Course over ground, true (deg).
    pub cog_deg: Option<f64>,
    /// Speed over ground (m/s).
    pub sog_mps: Option<f64>,
    /// True heading (deg).
    pub heading_true_deg: Option<f64>,
    /// Magnetic heading, deviation already applied (deg).
    pub heading_magnetic_deg: Option<f64>,
    /// Magnetic variation (deg, east positive), as sent with the heading or the fix.
    pub variation_deg: Option<f64>,
    /// Rate of turn (deg/s, positive when the bow turns to starboard).
    pub rot_dps: Option<f64>,
    /// Rudder angle (deg, positive to starboard, after the configured sign).
    pub rudder_deg: Option<f64>,
    /// Speed through the water (m/s).
    pub stw_mps: Option<f64>,
    /// A rudder order seen on the bus (deg, positive to starboard): another
    /// autopilot's command (PGN 127237 or 127245), reported, never applied.
    pub rudder_order_deg: Option<f64>,
}

impl Fix {
    /// A fix from `source` with no data yet.
    pub fn from(source: Source) -> Fix {
        Fix {
            source,
            ..Fix::default()
        }
    }

    /// Whether the fix carries any ship data (time alone does not count).
    pub fn has_data(&self) -> bool {
        let Fix {
            source: _,
            time_of_day_s: _,
            lat_deg,
            lon_deg,
            cog_deg,
            sog_mps,
            heading_true_deg,
            heading_magnetic_deg,
            variation_deg,
            rot_dps,
            rudder_deg,
            stw_mps,
            rudder_order_deg,
        } = self;
        [
            lat_deg,
            lon_deg,
            cog_deg,
            sog_mps,
            heading_true_deg,
            heading_magnetic_deg,
            variation_deg,
            rot_dps,
            rudder_deg,
            stw_mps,
            rudder_order_deg,
        ]
        .iter()
        .any(|f| f.is_some())
    }
}

/// What became of a line that was read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decoded {
    /// It carried ship data.
    Used(Fix),
    /// A well-formed sentence or message the bridge has no use for (GSV, AIS, wind...).
    Unused,
    /// A sentence the bridge reads, but without valid data (status V, no fix, empty
    /// fields); its time, if any, still counts.
    Void(Fix),
    /// A comment (`#`) or an empty line.
    Comment,
    /// One CAN frame of a multi-frame (fast-packet) message that it did not
    /// complete: kept for the rest, or part of a message lost on the way.
    Frame,
}

/// Why a line was skipped. Never fatal: the line is counted and the next one read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reject {
    /// Not a line of the format at all (no `$`/`!`, binary, a broken header).
    NotNmea,
    /// Longer than the 82 characters IEC 61162-1 allows (80 without CR LF).
    TooLong,
    /// The checksum does not match, or is not two hex digits.
    BadChecksum,
    /// A sentence type nobody here knows.
    Unknown,
    /// A field the bridge needs is present but is not a number, is out of range, or
    /// the sentence has the wrong shape.
    Malformed,
}

impl fmt::Display for Reject {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Reject::NotNmea => "not NMEA",
            Reject::TooLong => "too long",
            Reject::BadChecksum => "bad checksum",
            Reject::Unknown => "unknown sentence",
            Reject::Malformed => "malformed field",
        })
    }
}

/// Lines read, by outcome.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct LineCounts {
    /// Lines that carried ship data.
    pub used: u64,
    /// Well-formed, not needed.
    pub unused: u64,
    /// Read, but without valid data.
    pub void: u64,
    /// Comments and empty lines.
    pub comments: u64,
    /// CAN frames of fast packets that did not complete their message.
    pub frames: u64,
    /// Skipped: [`Reject::NotNmea`].
    pub not_nmea: u64,
    /// Skipped: [`Reject::TooLong`].
    pub too_long: u64,
    /// Skipped: [`Reject::BadChecksum`].
    pub bad_checksum: u64,
    /// Skipped: [`Reject::Unknown`].
    pub unknown: u64,
    /// Skipped: [`Reject::Malformed`].
    pub malformed: u64,
}

impl LineCounts {
    /// Counts one line's outcome.
    pub fn add(&mut self, outcome: &Result<Decoded, Reject>) {
        let slot = match outcome {
            Ok(Decoded::Used(_)) => &mut self.used,
            Ok(Decoded::Unused) => &mut self.unused,
            Ok(Decoded::Void(_)) => &mut self.void,
            Ok(Decoded::Comment) => &mut self.comments,
            Ok(Decoded::Frame) => &mut self.frames,
            Err(Reject::NotNmea) => &mut self.not_nmea,
            Err(Reject::TooLong) => &mut self.too_long,
            Err(Reject::BadChecksum) => &mut self.bad_checksum,
            Err(Reject::Unknown) => &mut self.unknown,
            Err(Reject::Malformed) => &mut self.malformed,
        };
        *slot += 1;
    }

    /// Lines skipped for any [`Reject`] reason.
    pub fn rejected(&self) -> u64 {
        self.not_nmea + self.too_long + self.bad_checksum + self.unknown + self.malformed
    }

    /// All lines counted.
    pub fn total(&self) -> u64 {
        self.used + self.unused + self.void + self.comments + self.frames + self.rejected()
    }
}

impl fmt::Display for LineCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} lines: {} used, {} unused, {} without data, {} comments{}; skipped: \
             {} bad checksum, {} unknown sentence, {} malformed field, {} too long, {} not NMEA",
            self.total(),
            self.used,
            self.unused,
            self.void,
            self.comments,
            if self.frames > 0 {
                format!(
                    ", {} frames of fast packets not completing one",
                    self.frames
                )
            } else {
                String::new()
            },
            self.bad_checksum,
            self.unknown,
            self.malformed,
            self.too_long,
            self.not_nmea
        )
    }
}
