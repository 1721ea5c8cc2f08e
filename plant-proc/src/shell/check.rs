//! `plant-proc check`: a ship file validated, with its calm-water equilibrium.

use ipc_types::exit_code;
use plant_proc::{MmgModel, Ship};

/// Prints the ship's straight-running revolutions; the exit code says whether the
/// file is valid.
pub(crate) fn check(
    path: &std::path::Path,
    variant: Option<&str>,
    speed: Option<f64>,
    rpm: Option<f64>,
) -> i32 {
    let ship = match Ship::load(path, &[], variant) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return exit_code::CONFIG;
        }
    };
    let speed = speed.unwrap_or(ship.design_speed_mps());
    let name = ship.name.clone();
    let model = MmgModel::new(ship, 0.1);
    println!(
        "{name}: straight running at {speed:.3} m/s needs {:.2} rpm",
        model.equilibrium_rps(speed) * 60.0
    );
    if let Some(rpm) = rpm {
        let at = model.equilibrium_speed_mps(rpm / 60.0);
        println!(
            "{name}: at {rpm} rpm it runs straight at {at:.3} m/s ({:.2} kn)",
            at / 0.514444
        );
    }
    exit_code::OK
}
