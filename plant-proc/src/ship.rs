//! Ships as data: the TOML schema of a ship file, its validation, and the
//! dimensional parameters the MMG model uses.
//!
//! Non-dimensional coefficients follow the MMG convention (Yasukawa & Yoshimura
//! 2015): forces over `0.5 rho L d U^2`, yaw moment over `0.5 rho L^2 d U^2`,
//! masses over `0.5 rho L^2 d`, inertias over `0.5 rho L^4 d`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use helm_config::{read_toml_with_overrides, Bound, ConfigError, Validator};

/// A ship file as written (`scenarios/ships/*.toml`).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ShipFile {
    /// Human-readable name.
    pub name: String,
    /// Principal particulars.
    pub principal: Principal,
    /// Non-dimensional hull coefficients.
    pub hull: HullCoefficients,
    /// Propeller and wake.
    pub propeller: PropellerConfig,
    /// The default rudder.
    pub rudder: RudderConfig,
    /// Alternative rudders, selectable by name (e.g. the Tianjin's paper rudder).
    #[serde(default)]
    pub rudder_variants: BTreeMap<String, RudderConfig>,
    /// Steering gear (actuator) limits.
    pub steering_gear: SteeringGearConfig,
    /// Above-water geometry for the wind models.
    pub windage: WindageConfig,
}

/// Principal particulars, dimensional.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Principal {
    /// Length between perpendiculars (m).
    pub length_pp_m: f64,
    /// Moulded beam (m).
    pub beam_m: f64,
    /// Draft, even keel (m).
    pub draft_m: f64,
    /// Displacement mass (kg). Exactly one of this and `displacement_volume_m3`.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// Displacement volume (m^3); mass = water density x volume.
    #[serde(default)]
    pub displacement_volume_m3: Option<f64>,
    /// Longitudinal centre of gravity from midship, positive forward (m).
    pub x_g_m: f64,
    /// Yaw radius of gyration about the CG as a fraction of L_pp.
    pub yaw_gyration_radius_over_lpp: f64,
    /// Design (approach) speed through the water (m/s).
    pub design_speed_mps: f64,
    /// Water density (kg/m^3).
    pub water_density_kgpm3: f64,
}

/// MMG hull coefficients (all non-dimensional, primes omitted).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct HullCoefficients {
    /// Added mass in surge m'_x.
    pub added_mass_x: f64,
    /// Added mass in sway m'_y.
    pub added_mass_y: f64,
    /// Added yaw moment of inertia J'_z.
    pub added_inertia_z: f64,
    /// Straight-running resistance coefficient R'_0.
    pub resistance_r0: f64,
    /// Hull derivative X'_vv (non-dimensional, MMG 1.4).
    pub x_vv: f64,
    /// Hull derivative X'_vr (non-dimensional, MMG 1.4).
    pub x_vr: f64,
    /// Hull derivative X'_rr (non-dimensional, MMG 1.4).
    pub x_rr: f64,
    /// Hull derivative X'_vvvv (non-dimensional, MMG 1.4).
    pub x_vvvv: f64,
    /// Hull derivative Y'_v (non-dimensional, MMG 1.4).
    pub y_v: f64,
    /// Hull derivative Y'_r (non-dimensional, MMG 1.4).
    pub y_r: f64,
    /// Hull derivative Y'_vvv (non-dimensional, MMG 1.4).
    pub y_vvv: f64,
    /// Hull derivative Y'_vvr (non-dimensional, MMG 1.4).
    pub y_vvr: f64,
    /// Hull derivative Y'_vrr (non-dimensional, MMG 1.4).
    pub y_vrr: f64,
    /// Hull derivative Y'_rrr (non-dimensional, MMG 1.4).
    pub y_rrr: f64,
    /// Hull derivative N'_v (non-dimensional, MMG 1.4).
    pub n_v: f64,
    /// Hull derivative N'_r (non-dimensional, MMG 1.4).
    pub n_r: f64,
    /// Hull derivative N'_vvv (non-dimensional, MMG 1.4).
    pub n_vvv: f64,
    /// Hull derivative N'_vvr (non-dimensional, MMG 1.4).
    pub n_vvr: f64,
    /// Hull derivative N'_vrr (non-dimensional, MMG 1.4).
    pub n_vrr: f64,
    /// Hull derivative N'_rrr (non-dimensional, MMG 1.4).
    pub n_rrr: f64,
}

/// Propeller, thrust polynomial and wake model.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PropellerConfig {
    /// Propeller diameter D_P (m).
    pub diameter_m: f64,
    /// Thrust deduction factor t_P.
    pub thrust_deduction: f64,
    /// Wake fraction in straight running w_P0.
    pub wake_fraction_straight: f64,
    /// Longitudinal propeller position x'_P (fraction of L_pp, midship origin).
    pub x_p_over_lpp: f64,
    /// K_T(J) = k0 + k1 J + k2 J^2: `[k0, k1, k2]`.
    pub kt_coefficients: [f64; 3],
    /// Wake change constant C_1.
    pub wake_c1: f64,
    /// Wake change constant C_2 for beta_P > 0.
    pub wake_c2_beta_pos: f64,
    /// Wake change constant C_2 for beta_P < 0.
    pub wake_c2_beta_neg: f64,
}

/// Rudder geometry and hull-rudder interaction.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RudderConfig {
    /// Movable rudder area A_R (m^2).
    pub area_m2: f64,
    /// Rudder span H_R (m).
    pub span_m: f64,
    /// Aspect ratio Lambda used in Fujii's lift slope f_alpha = 6.13 L / (L + 2.25).
    pub aspect_ratio: f64,
    /// Steering resistance deduction t_R.
    pub steering_resistance_deduction: f64,
    /// Rudder force increase factor a_H.
    pub force_increase_a_h: f64,
    /// Acting point of the additional lateral force x'_H (fraction of L_pp).
    pub x_h_over_lpp: f64,
    /// Rudder position x'_R (fraction of L_pp).
    pub x_r_over_lpp: f64,
    /// Wake ratio epsilon = (1 - w_R) / (1 - w_P).
    pub wake_ratio_epsilon: f64,
    /// Propeller slipstream constant kappa.
    pub slipstream_kappa: f64,
    /// Effective rudder position for the inflow angle l'_R (fraction of L_pp).
    pub l_r_over_lpp: f64,
    /// Flow straightening coefficient gamma_R for beta_R < 0.
    pub gamma_r_beta_neg: f64,
    /// Flow straightening coefficient gamma_R for beta_R > 0.
    pub gamma_r_beta_pos: f64,
}

/// Steering gear limits (docs/design/ship-model.md).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SteeringGearConfig {
    /// Largest rudder angle either side (deg); commands are saturated here too.
    pub max_angle_deg: f64,
    /// Largest rudder rate (deg/s).
    pub max_rate_dps: f64,
    /// Servo time constant T_E (s); 0 gives the pure rate-limited gear.
    pub time_constant_s: f64,
    /// Dead band (deg): the rudder does not move while |command - angle| is below it.
    pub dead_band_deg: f64,
}

/// Above-water geometry for Blendermann and Isherwood.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WindageConfig {
    /// Length overall (m).
    pub length_oa_m: f64,
    /// Frontal projected area A_F (m^2).
    pub frontal_area_m2: f64,
    /// Lateral projected area A_L (m^2).
    pub lateral_area_m2: f64,
    /// Lateral area of the superstructure A_SS (m^2), Isherwood.
    pub superstructure_lateral_area_m2: f64,
    /// Perimeter of the lateral projection without waterline and masts (m), Isherwood.
    pub lateral_perimeter_m: f64,
    /// Distance from the bow to the centroid of A_L (m), Isherwood.
    pub lateral_centroid_from_bow_m: f64,
    /// Number of distinct mast or king-post groups, Isherwood.
    pub mast_groups: f64,
    /// Centroid of A_L ahead of midship (m), Blendermann's s_L.
    pub lateral_centroid_ahead_of_midship_m: f64,
    /// Blendermann transverse drag coefficient C_Dt.
    pub blendermann_c_dt: f64,
    /// Blendermann longitudinal drag coefficient (head wind) C_Dl,AF(bow).
    pub blendermann_c_dl_bow: f64,
    /// Blendermann longitudinal drag coefficient (stern wind) C_Dl,AF(stern).
    pub blendermann_c_dl_stern: f64,
    /// Blendermann cross-force parameter delta.
    pub blendermann_delta: f64,
    /// Air density (kg/m^3).
    pub air_density_kgpm3: f64,
}

/// Validated ship in dimensional form, ready for the force model.
#[derive(Debug, Clone, Serialize)]
pub struct Ship {
    /// Name from the file.
    pub name: String,
    /// Rudder variant in use (`default` or a key of `rudder_variants`).
    pub rudder_variant: String,
    /// The file as read (after overrides), for the record.
    pub file: ShipFile,
    /// Ship mass m (kg).
    pub mass_kg: f64,
    /// Added mass m_x (kg).
    pub added_mass_x_kg: f64,
    /// Added mass m_y (kg).
    pub added_mass_y_kg: f64,
    /// Moment of inertia about the CG I_zG (kg m^2).
    pub inertia_zg_kgm2: f64,
    /// Added moment of inertia J_z (kg m^2).
    pub added_inertia_z_kgm2: f64,
    /// Fujii lift slope f_alpha of the rudder in use.
    pub rudder_lift_slope: f64,
    /// Propeller diameter over rudder span, eta.
    pub eta_prop_over_span: f64,
    /// The rudder in use.
    pub rudder: RudderConfig,
}

impl Ship {
    /// Loads a ship file, applies `key=value` overrides, selects a rudder variant
    /// (`None` = the default `[rudder]`) and validates every value.
    pub fn load(
        path: &Path,
        overrides: &[String],
        rudder_variant: Option<&str>,
    ) -> Result<Ship, ConfigError> {
        let file: ShipFile = read_toml_with_overrides(path, overrides)?;
        Ship::from_file(path, file, rudder_variant)
    }

    /// Validates a parsed ship file (`path` is used in error messages).
    pub fn from_file(
        path: &Path,
        file: ShipFile,
        rudder_variant: Option<&str>,
    ) -> Result<Ship, ConfigError> {
        let v = Validator { path };
        let (variant, rudder) = match rudder_variant {
            None | Some("default") => ("default".to_string(), file.rudder.clone()),
            Some(name) => match file.rudder_variants.get(name) {
                Some(r) => (name.to_string(), r.clone()),
                None => {
                    return Err(ConfigError::Invalid {
                        path: path.to_path_buf(),
                        key: "rudder_variants".to_string(),
                        value: name.to_string(),
                        expected: format!(
                            "`default` or one of {:?}",
                            file.rudder_variants.keys().collect::<Vec<_>>()
                        ),
                    })
                }
            },
        };
        validate(&v, &file)?;
        for (name, r) in &file.rudder_variants {
            validate_rudder(&v, &format!("rudder_variants.{name}"), r, &file.propeller)?;
        }
        let p = &file.principal;
        let rho = p.water_density_kgpm3;
        let mass_kg = match (p.mass_kg, p.displacement_volume_m3) {
            (Some(m), None) => {
                v.positive("principal.mass_kg", m, 1e10)?;
                m
            }
            (None, Some(vol)) => {
                v.positive("principal.displacement_volume_m3", vol, 1e7)?;
                rho * vol
            }
            _ => {
                return Err(ConfigError::Invalid {
                    path: path.to_path_buf(),
                    key: "principal.mass_kg / principal.displacement_volume_m3".to_string(),
                    value: "both or neither".to_string(),
                    expected: "exactly one of the two".to_string(),
                })
            }
        };
        let l = p.length_pp_m;
        let d = p.draft_m;
        let mass_scale = 0.5 * rho * l * l * d;
        let inertia_scale = 0.5 * rho * l.powi(4) * d;
        let k_zz = p.yaw_gyration_radius_over_lpp * l;
        Ok(Ship {
            name: file.name.clone(),
            rudder_variant: variant,
            mass_kg,
            added_mass_x_kg: file.hull.added_mass_x * mass_scale,
            added_mass_y_kg: file.hull.added_mass_y * mass_scale,
            inertia_zg_kgm2: mass_kg * k_zz * k_zz,
            added_inertia_z_kgm2: file.hull.added_inertia_z * inertia_scale,
            rudder_lift_slope: fujii_lift_slope(rudder.aspect_ratio),
            eta_prop_over_span: file.propeller.diameter_m / rudder.span_m,
            rudder,
            file,
        })
    }

    /// Length between perpendiculars (m).
    pub fn length_m(&self) -> f64 {
        self.file.principal.length_pp_m
    }

    /// Design speed (m/s).
    pub fn design_speed_mps(&self) -> f64 {
        self.file.principal.design_speed_mps
    }
}

/// Fujii's rudder lift-slope formula f_alpha = 6.13 Lambda / (Lambda + 2.25).
pub fn fujii_lift_slope(aspect_ratio: f64) -> f64 {
    6.13 * aspect_ratio / (aspect_ratio + 2.25)
}

fn validate(v: &Validator, f: &ShipFile) -> Result<(), ConfigError> {
    let p = &f.principal;
    v.positive("principal.length_pp_m", p.length_pp_m, 1000.0)?;
    v.positive("principal.beam_m", p.beam_m, 200.0)?;
    v.positive("principal.draft_m", p.draft_m, 50.0)?;
    v.within(
        "principal.x_g_m",
        p.x_g_m,
        Bound::key("-0.2 principal.length_pp_m", -0.2 * p.length_pp_m),
        Bound::key("0.2 principal.length_pp_m", 0.2 * p.length_pp_m),
    )?;
    v.range(
        "principal.yaw_gyration_radius_over_lpp",
        p.yaw_gyration_radius_over_lpp,
        0.1,
        0.5,
    )?;
    v.positive("principal.design_speed_mps", p.design_speed_mps, 30.0)?;
    v.range(
        "principal.water_density_kgpm3",
        p.water_density_kgpm3,
        990.0,
        1050.0,
    )?;
    let h = &f.hull;
    v.range("hull.added_mass_x", h.added_mass_x, 0.0, 1.0)?;
    v.range("hull.added_mass_y", h.added_mass_y, 0.0, 2.0)?;
    v.range("hull.added_inertia_z", h.added_inertia_z, 0.0, 0.5)?;
    v.range("hull.resistance_r0", h.resistance_r0, 0.0, 0.2)?;
    for (key, value) in [
        ("hull.x_vv", h.x_vv),
        ("hull.x_vr", h.x_vr),
        ("hull.x_rr", h.x_rr),
        ("hull.x_vvvv", h.x_vvvv),
        ("hull.y_v", h.y_v),
        ("hull.y_r", h.y_r),
        ("hull.y_vvv", h.y_vvv),
        ("hull.y_vvr", h.y_vvr),
        ("hull.y_vrr", h.y_vrr),
        ("hull.y_rrr", h.y_rrr),
        ("hull.n_v", h.n_v),
        ("hull.n_r", h.n_r),
        ("hull.n_vvv", h.n_vvv),
        ("hull.n_vvr", h.n_vvr),
        ("hull.n_vrr", h.n_vrr),
        ("hull.n_rrr", h.n_rrr),
    ] {
        v.range(key, value, -20.0, 20.0)?;
    }
    let pr = &f.propeller;
    // Bounded by another key: the error names both, so that changing the draft
    // does not read as a fault of the propeller alone.
    if !(pr.diameter_m.is_finite() && pr.diameter_m > 0.0 && pr.diameter_m <= p.draft_m) {
        return Err(v.expected(
            "propeller.diameter_m",
            &format!(
                "a finite number in (0, principal.draft_m = {}]: the propeller must fit under the keel line",
                p.draft_m
            ),
            pr.diameter_m,
        ));
    }
    v.range("propeller.thrust_deduction", pr.thrust_deduction, 0.0, 0.6)?;
    v.range(
        "propeller.wake_fraction_straight",
        pr.wake_fraction_straight,
        0.0,
        0.8,
    )?;
    v.range("propeller.x_p_over_lpp", pr.x_p_over_lpp, -1.0, 0.0)?;
    v.positive("propeller.kt_coefficients[0]", pr.kt_coefficients[0], 1.0)?;
    v.finite("propeller.kt_coefficients[1]", pr.kt_coefficients[1])?;
    v.finite("propeller.kt_coefficients[2]", pr.kt_coefficients[2])?;
    v.range("propeller.wake_c1", pr.wake_c1, 0.0, 20.0)?;
    v.range("propeller.wake_c2_beta_pos", pr.wake_c2_beta_pos, 0.0, 5.0)?;
    v.range("propeller.wake_c2_beta_neg", pr.wake_c2_beta_neg, 0.0, 5.0)?;
    validate_rudder(v, "rudder", &f.rudder, pr)?;
    validate_gear_and_windage(v, f)
}

/// The steering gear and windage tables of [`validate`].
fn validate_gear_and_windage(v: &Validator, f: &ShipFile) -> Result<(), ConfigError> {
    let g = &f.steering_gear;
    v.positive("steering_gear.max_angle_deg", g.max_angle_deg, 90.0)?;
    v.positive("steering_gear.max_rate_dps", g.max_rate_dps, 90.0)?;
    v.range(
        "steering_gear.time_constant_s",
        g.time_constant_s,
        0.0,
        60.0,
    )?;
    v.range("steering_gear.dead_band_deg", g.dead_band_deg, 0.0, 5.0)?;
    let w = &f.windage;
    v.positive("windage.length_oa_m", w.length_oa_m, 1000.0)?;
    v.positive("windage.frontal_area_m2", w.frontal_area_m2, 1e5)?;
    v.positive("windage.lateral_area_m2", w.lateral_area_m2, 1e5)?;
    v.within(
        "windage.superstructure_lateral_area_m2",
        w.superstructure_lateral_area_m2,
        Bound::key("0", 0.0),
        Bound::key("windage.lateral_area_m2", w.lateral_area_m2),
    )?;
    v.range(
        "windage.lateral_perimeter_m",
        w.lateral_perimeter_m,
        0.0,
        1e4,
    )?;
    v.within(
        "windage.lateral_centroid_from_bow_m",
        w.lateral_centroid_from_bow_m,
        Bound::key("0", 0.0),
        Bound::key("windage.length_oa_m", w.length_oa_m),
    )?;
    v.range("windage.mast_groups", w.mast_groups, 0.0, 20.0)?;
    let half = 0.5 * w.length_oa_m;
    v.within(
        "windage.lateral_centroid_ahead_of_midship_m",
        w.lateral_centroid_ahead_of_midship_m,
        Bound::key("-0.5 windage.length_oa_m", -half),
        Bound::key("0.5 windage.length_oa_m", half),
    )?;
    v.range("windage.blendermann_c_dt", w.blendermann_c_dt, 0.0, 2.0)?;
    v.range(
        "windage.blendermann_c_dl_bow",
        w.blendermann_c_dl_bow,
        0.0,
        2.0,
    )?;
    v.range(
        "windage.blendermann_c_dl_stern",
        w.blendermann_c_dl_stern,
        0.0,
        2.0,
    )?;
    v.range("windage.blendermann_delta", w.blendermann_delta, 0.0, 1.0)?;
    v.range("windage.air_density_kgpm3", w.air_density_kgpm3, 0.9, 1.5)?;
    Ok(())
}

fn validate_rudder(
    v: &Validator,
    prefix: &str,
    r: &RudderConfig,
    pr: &PropellerConfig,
) -> Result<(), ConfigError> {
    let k = |name: &str| format!("{prefix}.{name}");
    v.positive(&k("area_m2"), r.area_m2, 2000.0)?;
    // The u_R formula assumes the propeller fits inside the rudder span (eta <= 1).
    if !(r.span_m.is_finite() && r.span_m >= pr.diameter_m && r.span_m <= 100.0) {
        return Err(v.expected(
            &k("span_m"),
            &format!(
                "a finite number in [propeller.diameter_m = {}, 100]",
                pr.diameter_m
            ),
            r.span_m,
        ));
    }
    v.positive(&k("aspect_ratio"), r.aspect_ratio, 10.0)?;
    v.range(
        &k("steering_resistance_deduction"),
        r.steering_resistance_deduction,
        0.0,
        1.0,
    )?;
    v.range(&k("force_increase_a_h"), r.force_increase_a_h, 0.0, 1.0)?;
    v.range(&k("x_h_over_lpp"), r.x_h_over_lpp, -0.6, 0.0)?;
    v.range(&k("x_r_over_lpp"), r.x_r_over_lpp, -0.6, 0.0)?;
    v.positive(&k("wake_ratio_epsilon"), r.wake_ratio_epsilon, 3.0)?;
    v.range(&k("slipstream_kappa"), r.slipstream_kappa, 0.0, 2.0)?;
    v.range(&k("l_r_over_lpp"), r.l_r_over_lpp, -2.0, 0.0)?;
    v.range(&k("gamma_r_beta_neg"), r.gamma_r_beta_neg, 0.0, 2.0)?;
    v.range(&k("gamma_r_beta_pos"), r.gamma_r_beta_pos, 0.0, 2.0)?;
    Ok(())
}
