//! # helm-report
//!
//! What the tools show a person, in one place: PNG figures drawn with plotters
//! ([`figure`]), with one error type, [`PlotError`]; and tables ([`Table`]), as
//! GitHub Markdown for the README and reports or as aligned text for a terminal.
//! Used by the offline studies and by the runtime's outputs alike.

#[cfg(feature = "figures")]
pub mod figure;
pub mod hgrm;
pub mod machine;
pub mod results;
pub mod table;

#[cfg(feature = "figures")]
pub use figure::{PlotError, PlotResult};
pub use table::Table;
