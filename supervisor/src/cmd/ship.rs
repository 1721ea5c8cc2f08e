//! What every command that loads a ship takes.

use std::path::PathBuf;

use plant_proc::Ship;
use studies::ship::manoeuvre::ManoeuvreSetup;

use super::found;

/// Options shared by every command that loads a ship.
#[derive(clap::Args, Clone)]
pub(crate) struct ShipArgs {
    /// Ship description (TOML).
    #[arg(long, default_value = "scenarios/ships/kvlcc2.toml")]
    pub ship: PathBuf,
    /// Rudder variant from the ship file (default: its `[rudder]` table).
    #[arg(long)]
    pub rudder_variant: Option<String>,
    /// Override a ship value, e.g. `--set propeller.x_p_over_lpp=-0.69` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Integration step (s).
    #[arg(long, default_value_t = 0.5)]
    pub step_s: f64,
    /// Approach speed (m/s); default: the ship's design speed.
    #[arg(long)]
    pub speed_mps: Option<f64>,
}

impl ShipArgs {
    /// The ship and the standard manoeuvres' setup, checked.
    pub(crate) fn load(&self) -> anyhow::Result<(Ship, ManoeuvreSetup)> {
        anyhow::ensure!(
            self.step_s.is_finite() && self.step_s > 0.0 && self.step_s <= 5.0,
            "--step-s {}: expected a step in (0, 5] s",
            self.step_s
        );
        let ship = Ship::load(
            &found(&self.ship)?,
            &self.overrides,
            self.rudder_variant.as_deref(),
        )?;
        let mut setup = ManoeuvreSetup::standard(&ship, self.step_s);
        if let Some(speed) = self.speed_mps {
            anyhow::ensure!(
                speed > 0.5 && speed < 20.0,
                "--speed-mps {speed}: expected (0.5, 20) m/s"
            );
            setup.approach_speed_mps = speed;
        }
        Ok((ship, setup))
    }
}
