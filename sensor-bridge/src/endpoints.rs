//! Where the bridge's sentences come from, where its orders go, and how fast a
//! replay runs: typed when the settings load, written in a file as the strings a
//! user types (`udp:10110`, `tcp:127.0.0.1:2947`, `serial:/dev/ttyUSB0@4800`,
//! `replay:log.nmea`; `none`; `realtime`, `max`, `10`).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

/// Where the sentences come from.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Input {
    /// Listen on this UDP port.
    Udp(u16),
    /// Connect to this TCP address.
    Tcp(String),
    /// Read this serial device at this baud rate.
    Serial(PathBuf, u32),
    /// Replay this file.
    Replay(PathBuf),
}

/// Where the orders go.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Output {
    /// Send datagrams to this address.
    Udp(String),
    /// Connect to this address and write.
    Tcp(String),
    /// Nowhere.
    None,
}

/// Replay pacing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Speed {
    /// As fast as the lines can be read.
    Max,
    /// This many times real time (1 = real time).
    Factor(f64),
}

const INPUT_FORM: &str = "udp:PORT, tcp:HOST:PORT, serial:DEVICE@BAUD or replay:FILE";
const OUTPUT_FORM: &str = "udp:HOST:PORT, tcp:HOST:PORT or none";
const SPEED_FORM: &str = "realtime, max, or a factor in (0, 10000]";

impl FromStr for Input {
    /// The form expected, in words.
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, rest) = s.split_once(':').ok_or(INPUT_FORM)?;
        match kind {
            "udp" => rest
                .parse()
                .map(Input::Udp)
                .map_err(|_| format!("udp:PORT with PORT 0-65535 ({INPUT_FORM})")),
            "tcp" if host_port(rest) => Ok(Input::Tcp(rest.to_string())),
            "serial" => {
                let (dev, baud) = rest
                    .split_once('@')
                    .ok_or(format!("serial:DEVICE@BAUD ({INPUT_FORM})"))?;
                let baud = baud
                    .parse()
                    .map_err(|_| format!("a baud rate such as 4800 ({INPUT_FORM})"))?;
                Ok(Input::Serial(PathBuf::from(dev), baud))
            }
            "replay" if !rest.is_empty() => Ok(Input::Replay(PathBuf::from(rest))),
            _ => Err(INPUT_FORM.to_string()),
        }
    }
}

impl fmt::Display for Input {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Input::Udp(port) => write!(f, "udp:{port}"),
            Input::Tcp(addr) => write!(f, "tcp:{addr}"),
            Input::Serial(dev, baud) => write!(f, "serial:{}@{baud}", dev.display()),
            Input::Replay(path) => write!(f, "replay:{}", path.display()),
        }
    }
}

impl FromStr for Output {
    /// The form expected, in words.
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once(':') {
            None if s == "none" => Ok(Output::None),
            Some(("udp", rest)) if host_port(rest) => Ok(Output::Udp(rest.to_string())),
            Some(("tcp", rest)) if host_port(rest) => Ok(Output::Tcp(rest.to_string())),
            _ => Err(OUTPUT_FORM.to_string()),
        }
    }
}

impl fmt::Display for Output {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Output::Udp(addr) => write!(f, "udp:{addr}"),
            Output::Tcp(addr) => write!(f, "tcp:{addr}"),
            Output::None => f.write_str("none"),
        }
    }
}

impl FromStr for Speed {
    /// The form expected, in words.
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "max" => Ok(Speed::Max),
            "realtime" => Ok(Speed::Factor(1.0)),
            s => match s.parse::<f64>() {
                Ok(f) if f.is_finite() && f > 0.0 && f <= 1.0e4 => Ok(Speed::Factor(f)),
                _ => Err(SPEED_FORM.to_string()),
            },
        }
    }
}

impl fmt::Display for Speed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Speed::Max => f.write_str("max"),
            Speed::Factor(x) if *x == 1.0 => f.write_str("realtime"),
            Speed::Factor(x) => write!(f, "{x}"),
        }
    }
}

macro_rules! through_strings {
    ($($t:ty),*) => {$(
        impl TryFrom<String> for $t {
            type Error = String;
            fn try_from(s: String) -> Result<Self, String> {
                s.parse()
            }
        }
        impl From<$t> for String {
            fn from(v: $t) -> String {
                v.to_string()
            }
        }
    )*};
}
through_strings!(Input, Output, Speed);

/// `HOST:PORT` with a numeric port.
fn host_port(s: &str) -> bool {
    s.rsplit_once(':')
        .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every form reads back as it was written: the supervisor writes the
    /// bridge's settings for its process, which reads them again.
    #[test]
    fn each_form_reads_back_as_written() {
        for s in [
            "udp:10110",
            "tcp:127.0.0.1:2947",
            "serial:/dev/ttyUSB0@4800",
            "replay:/tmp/a log.nmea",
        ] {
            assert_eq!(s.parse::<Input>().unwrap().to_string(), s);
        }
        for s in ["udp:127.0.0.1:10111", "tcp:10.0.0.2:5000", "none"] {
            assert_eq!(s.parse::<Output>().unwrap().to_string(), s);
        }
        for s in ["max", "realtime", "10", "0.5"] {
            assert_eq!(s.parse::<Speed>().unwrap().to_string(), s);
        }
        assert_eq!("1".parse::<Speed>().unwrap(), Speed::Factor(1.0));
    }

    #[test]
    fn a_wrong_form_says_what_was_expected() {
        assert!("serial:/dev/ttyUSB0"
            .parse::<Input>()
            .unwrap_err()
            .contains("DEVICE@BAUD"));
        assert!("udp:70000"
            .parse::<Input>()
            .unwrap_err()
            .contains("0-65535"));
        assert!("tcp:nohost".parse::<Output>().is_err());
        assert!("0".parse::<Speed>().is_err() && "inf".parse::<Speed>().is_err());
    }
}
