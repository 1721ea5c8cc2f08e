//! # supervisor
//!
//! The helmsman command line and the runtime behind `supervisor run`: launching,
//! watching and stopping the loop's processes, deciding about faults, recording
//! latencies and writing the run's files ([`run`]). The offline commands are the
//! [`studies`] crate's; the runtime never reaches into it (checked by the test
//! `the_runtime_does_not_reach_the_studies`).
#![allow(clippy::disallowed_methods)] // the supervisor owns the clock and its threads

pub mod nmea_server;
pub mod record;
pub mod run;
pub mod telemetry;
pub mod watch;

/// `LAT,LON` in degrees from the command line (an origin of the local frame).
pub fn parse_origin(s: &str) -> Result<(f64, f64), String> {
    let bad = || format!("{s:?}: expected LAT,LON in degrees, e.g. 51.98,3.70");
    let (a, o) = s.split_once(',').ok_or_else(bad)?;
    let (a, o) = (
        a.trim().parse::<f64>().map_err(|_| bad())?,
        o.trim().parse::<f64>().map_err(|_| bad())?,
    );
    if !(a.abs() <= 90.0 && o.abs() <= 180.0) {
        return Err(bad());
    }
    Ok((a, o))
}

#[cfg(test)]
mod tests {
    /// The runtime must not depend on the offline studies: a crate boundary cannot
    /// say so inside one package, so this reads the runtime's sources.
    #[test]
    fn the_runtime_does_not_reach_the_studies() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut read = 0;
        let files = ["src/run", "src/watch", "src/nmea_server", "src/telemetry"]
            .iter()
            .flat_map(|d| std::fs::read_dir(root.join(d)).unwrap());
        for entry in files {
            let path = entry.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(
                !text.contains("studies::") && !text.contains("use studies"),
                "{} uses the studies crate",
                path.display()
            );
            read += 1;
        }
        assert!(read >= 11, "read only {read} runtime files");
    }
}
