//! Sensitivity of the manoeuvre indices to the coefficients the sources disagree on
//! (docs/design/ship-model.md). A study file lists variants as overrides.

use std::path::Path;

use helm_config::read_toml;
use helm_config::ConfigError;
use helm_report::Table;
use plant_proc::Ship;
use serde::{Deserialize, Serialize};

use crate::ship::manoeuvre::{self, ManoeuvreError, ManoeuvreSetup, Side};

/// A study: named variants, each a list of `key=value` ship overrides.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// The variants, the first being the baseline.
    pub variant: Vec<Variant>,
}

/// One variant of the study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Row label.
    pub name: String,
    /// Where the alternative value comes from.
    pub source: String,
    /// Overrides, e.g. `propeller.x_p_over_lpp = -0.69`.
    pub set: Vec<String>,
}

impl Study {
    /// Reads a study file.
    pub fn load(path: &Path) -> Result<Study, ConfigError> {
        read_toml(path)
    }
}

/// Manoeuvre indices of one variant.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Variant name.
    pub name: String,
    /// Source of the value.
    pub source: String,
    /// Advance, 35 deg starboard (L).
    pub advance_stbd_l: f64,
    /// Tactical diameter, 35 deg starboard (L).
    pub tactical_diameter_stbd_l: f64,
    /// Advance, 35 deg port (L).
    pub advance_port_l: f64,
    /// Tactical diameter, 35 deg port (L).
    pub tactical_diameter_port_l: f64,
    /// 10/10 starboard first: overshoots (deg).
    pub zz10_overshoots_deg: [f64; 2],
    /// 20/20 starboard first: overshoots (deg).
    pub zz20_overshoots_deg: [f64; 2],
}

/// Failure of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A variant's overrides do not make a valid ship.
    #[error("variant `{name}`: {source}")]
    Ship {
        /// Variant.
        name: String,
        /// Cause.
        source: ConfigError,
    },
    /// A manoeuvre did not complete.
    #[error("variant `{name}`: {source}")]
    Manoeuvre {
        /// Variant.
        name: String,
        /// Cause.
        source: ManoeuvreError,
    },
}

/// The ship every variant starts from: the command line's ship, overrides, rudder,
/// step and approach speed.
#[derive(Debug, Clone, Copy)]
pub struct Base<'a> {
    /// Ship file.
    pub ship_path: &'a Path,
    /// Overrides applied to every variant before the variant's own.
    pub overrides: &'a [String],
    /// Rudder variant of the ship file.
    pub rudder_variant: Option<&'a str>,
    /// Integration step (s).
    pub step_s: f64,
    /// Approach speed (m/s); `None`: the ship's design speed.
    pub speed_mps: Option<f64>,
}

/// Runs every variant; `progress(i, n, name)` is called before each. A variant's
/// overrides come after the base's, so a variant's value wins on the same key.
pub fn study(
    base: &Base<'_>,
    study: &Study,
    mut progress: impl FnMut(usize, usize, &str),
) -> Result<Vec<Row>, StudyError> {
    let n = study.variant.len();
    let mut rows = Vec::with_capacity(n);
    for (i, v) in study.variant.iter().enumerate() {
        progress(i + 1, n, &v.name);
        let set: Vec<String> = base.overrides.iter().chain(&v.set).cloned().collect();
        let ship = Ship::load(base.ship_path, &set, base.rudder_variant).map_err(|source| {
            StudyError::Ship {
                name: v.name.clone(),
                source,
            }
        })?;
        let mut setup = ManoeuvreSetup::standard(&ship, base.step_s);
        if let Some(speed) = base.speed_mps {
            setup.approach_speed_mps = speed;
        }
        let m = |source| StudyError::Manoeuvre {
            name: v.name.clone(),
            source,
        };
        let ts = manoeuvre::turning(&ship, &setup, 35.0, Side::Starboard).map_err(m)?;
        let tp = manoeuvre::turning(&ship, &setup, 35.0, Side::Port).map_err(m)?;
        let z10 = manoeuvre::zigzag(&ship, &setup, 10.0, 10.0, Side::Starboard).map_err(m)?;
        let z20 = manoeuvre::zigzag(&ship, &setup, 20.0, 20.0, Side::Starboard).map_err(m)?;
        rows.push(Row {
            name: v.name.clone(),
            source: v.source.clone(),
            advance_stbd_l: ts.advance_l,
            tactical_diameter_stbd_l: ts.tactical_diameter_l,
            advance_port_l: tp.advance_l,
            tactical_diameter_port_l: tp.tactical_diameter_l,
            zz10_overshoots_deg: [z10.first_overshoot_deg, z10.second_overshoot_deg],
            zz20_overshoots_deg: [z20.first_overshoot_deg, z20.second_overshoot_deg],
        });
    }
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut t = Table::new([
        "variant",
        "source",
        "advance stbd / port (L)",
        "tactical diam. stbd / port (L)",
        "10/10 stbd 1st / 2nd (deg)",
        "20/20 stbd 1st / 2nd (deg)",
    ]);
    for r in rows {
        t.row([
            r.name.clone(),
            r.source.clone(),
            format!("{:.2} / {:.2}", r.advance_stbd_l, r.advance_port_l),
            format!(
                "{:.2} / {:.2}",
                r.tactical_diameter_stbd_l, r.tactical_diameter_port_l
            ),
            format!(
                "{:.1} / {:.1}",
                r.zz10_overshoots_deg[0], r.zz10_overshoots_deg[1]
            ),
            format!(
                "{:.1} / {:.1}",
                r.zz20_overshoots_deg[0], r.zz20_overshoots_deg[1]
            ),
        ]);
    }
    t.markdown()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kvlcc2() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/ships/kvlcc2.toml")
    }

    fn one_variant(set: &[&str]) -> Study {
        Study {
            variant: vec![Variant {
                name: "v".into(),
                source: "test".into(),
                set: set.iter().map(|s| s.to_string()).collect(),
            }],
        }
    }

    fn base<'a>(path: &'a Path, overrides: &'a [String], speed_mps: Option<f64>) -> Base<'a> {
        Base {
            ship_path: path,
            overrides,
            rudder_variant: None,
            step_s: 1.0,
            speed_mps,
        }
    }

    /// `scenarios/tianjin-rudders.toml` says its second variant is the paper's
    /// rudder: the same indices, bit for bit, as `--rudder-variant paper`.
    #[test]
    fn the_tianjin_rudder_study_is_the_paper_rudder_variant() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let tianjin = dir.join("ships/tianjin.toml");
        let rudders = Study::load(&dir.join("tianjin-rudders.toml")).expect("study");
        let rows = study(&base(&tianjin, &[], None), &rudders, |_, _, _| {}).expect("run");
        let variant = Base {
            rudder_variant: Some("paper"),
            ..base(&tianjin, &[], None)
        };
        let paper = study(&variant, &one_variant(&[]), |_, _, _| {}).expect("run");
        let indices = |r: &Row| {
            (
                r.advance_stbd_l,
                r.advance_port_l,
                r.tactical_diameter_stbd_l,
                r.tactical_diameter_port_l,
                r.zz10_overshoots_deg,
                r.zz20_overshoots_deg,
            )
        };
        assert_eq!(rows.len(), 2);
        assert_eq!(indices(&rows[1]), indices(&paper[0]));
        assert_ne!(indices(&rows[0]), indices(&paper[0]));
    }

    #[test]
    fn the_base_overrides_and_speed_reach_every_variant() {
        let path = kvlcc2();
        let plain = study(&base(&path, &[], None), &one_variant(&[]), |_, _, _| {}).expect("run");
        let slow = study(
            &base(&path, &[], Some(4.0)),
            &one_variant(&[]),
            |_, _, _| {},
        )
        .expect("run");
        assert_ne!(plain[0].advance_stbd_l, slow[0].advance_stbd_l);
        let set = vec!["propeller.x_p_over_lpp=-0.40".to_string()];
        let moved = study(&base(&path, &set, None), &one_variant(&[]), |_, _, _| {}).expect("run");
        assert_ne!(plain[0].zz10_overshoots_deg, moved[0].zz10_overshoots_deg);
        // The variant's own value comes last and wins.
        let back = study(
            &base(&path, &set, None),
            &one_variant(&["propeller.x_p_over_lpp=-0.48"]),
            |_, _, _| {},
        )
        .expect("run");
        let direct = study(
            &base(&path, &[], None),
            &one_variant(&["propeller.x_p_over_lpp=-0.48"]),
            |_, _, _| {},
        )
        .expect("run");
        assert_eq!(back[0].zz10_overshoots_deg, direct[0].zz10_overshoots_deg);
    }

    #[test]
    fn an_unknown_base_key_is_an_error_naming_it() {
        let path = kvlcc2();
        let set = vec!["propeller.no_such_key=1".to_string()];
        let err = study(&base(&path, &set, None), &one_variant(&[]), |_, _, _| {})
            .expect_err("an unknown key");
        assert!(err.to_string().contains("no_such_key"), "{err}");
    }
}
