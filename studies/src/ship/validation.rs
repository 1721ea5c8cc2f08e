//! Comparison of our manoeuvres with reference free-running tests (the MARIN
//! SIMMAN 2008 KVLCC2 data in `scenarios/reference/`).

use std::path::Path;

use helm_config::read_toml;
use helm_config::ConfigError;
use helm_report::Table;
use plant_proc::Ship;
use serde::{Deserialize, Serialize};

use crate::ship::manoeuvre::{self, ManoeuvreError, ManoeuvreSetup, Side};

/// Reference results of one test campaign.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Turning circles.
    pub turning: Vec<TurningReference>,
    /// Zig-zags.
    pub zigzag: Vec<ZigzagReference>,
}

/// A measured turning circle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct TurningReference {
    pub side: Side,
    pub rudder_deg: f64,
    pub advance_l: f64,
    pub advance_from_rudder_start_l: f64,
    pub transfer_l: f64,
    pub tactical_diameter_l: f64,
    pub steady_turning_diameter_l: f64,
    pub speed_loss_ratio: f64,
    pub steady_yaw_rate_dps: f64,
}

/// A measured zig-zag (check angle = rudder angle).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ZigzagReference {
    pub side: Side,
    pub rudder_deg: f64,
    pub first_overshoot_deg: f64,
    pub second_overshoot_deg: f64,
}

impl Reference {
    /// Reads a reference file.
    pub fn load(path: &Path) -> Result<Reference, ConfigError> {
        read_toml(path)
    }
}

/// One compared quantity.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Manoeuvre, e.g. `35 deg turn, starboard`.
    pub manoeuvre: String,
    /// Quantity with unit.
    pub quantity: &'static str,
    /// Ours.
    pub ours: f64,
    /// Reference.
    pub reference: f64,
    /// Reference as text (ranges shown in full).
    pub reference_text: String,
}

/// Runs every manoeuvre of `reference` on `ship` and pairs the results.
pub fn compare(
    ship: &Ship,
    setup: &ManoeuvreSetup,
    reference: &Reference,
) -> Result<Vec<Comparison>, ManoeuvreError> {
    let mut rows = Vec::new();
    for t in &reference.turning {
        let r = manoeuvre::turning(ship, setup, t.rudder_deg, t.side)?;
        let m = format!("{} deg turn, {:?}", t.rudder_deg, t.side).to_lowercase();
        let mut push = |quantity, ours, reference: f64, text: String| {
            rows.push(Comparison {
                manoeuvre: m.clone(),
                quantity,
                ours,
                reference,
                reference_text: text,
            })
        };
        push(
            "advance (L)",
            r.advance_l,
            t.advance_l,
            format!(
                "{:.2} (from rudder start {:.2})",
                t.advance_l, t.advance_from_rudder_start_l
            ),
        );
        push(
            "transfer (L)",
            r.transfer_l,
            t.transfer_l,
            format!("{:.2}", t.transfer_l),
        );
        push(
            "tactical diameter (L)",
            r.tactical_diameter_l,
            t.tactical_diameter_l,
            format!("{:.2}", t.tactical_diameter_l),
        );
        push(
            "steady diameter (L)",
            r.steady_turning_diameter_l,
            t.steady_turning_diameter_l,
            format!("{:.2}", t.steady_turning_diameter_l),
        );
        push(
            "steady speed / U0",
            r.speed_loss_ratio,
            t.speed_loss_ratio,
            format!("{:.2}", t.speed_loss_ratio),
        );
        push(
            "steady yaw rate (deg/s)",
            r.steady_yaw_rate_dps,
            t.steady_yaw_rate_dps,
            format!("{:.3}", t.steady_yaw_rate_dps),
        );
    }
    for z in &reference.zigzag {
        let r = manoeuvre::zigzag(ship, setup, z.rudder_deg, z.rudder_deg, z.side)?;
        let m = format!("{0}/{0} zig-zag, {1:?} first", z.rudder_deg, z.side).to_lowercase();
        rows.push(Comparison {
            manoeuvre: m.clone(),
            quantity: "1st overshoot (deg)",
            ours: r.first_overshoot_deg,
            reference: z.first_overshoot_deg,
            reference_text: format!("{:.1}", z.first_overshoot_deg),
        });
        rows.push(Comparison {
            manoeuvre: m,
            quantity: "2nd overshoot (deg)",
            ours: r.second_overshoot_deg,
            reference: z.second_overshoot_deg,
            reference_text: format!("{:.1}", z.second_overshoot_deg),
        });
    }
    Ok(rows)
}

/// The comparison as a Markdown table.
pub fn markdown(rows: &[Comparison]) -> String {
    let mut t = Table::new([
        "manoeuvre",
        "quantity",
        "helmsman",
        "MARIN EFD",
        "difference",
    ]);
    for r in rows {
        t.row([
            r.manoeuvre.to_string(),
            r.quantity.to_string(),
            format!("{:.3}", r.ours),
            r.reference_text.to_string(),
            format!("{:+.3}", r.ours - r.reference),
        ]);
    }
    t.markdown()
}
