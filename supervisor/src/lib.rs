//! # supervisor
//!
//! The helmsman command line and the runtime behind `supervisor run`: launching,
//! watching and stopping the loop's processes, deciding about faults, recording
//! latencies and writing the run's files ([`run`]). The offline commands are the
//! [`studies`] crate's; the runtime never reaches into it (checked by the test
//! `the_runtime_does_not_reach_the_studies`).
#![allow(clippy::disallowed_methods)] // the supervisor owns the clock and its threads

pub mod run;
pub mod watch;

#[cfg(test)]
mod tests {
    /// The runtime must not depend on the offline studies: a crate boundary cannot
    /// say so inside one package, so this reads the runtime's sources.
    #[test]
    fn the_runtime_does_not_reach_the_studies() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut read = 0;
        let files = ["src/run", "src/watch"]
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
