#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! Hardware in the loop: the simulated ship speaking only NMEA (`plant-proc
//! nmea-ship`), steered by the full loop through the sensor bridge; and a real
//! NMEA client, gpsd, reading the same ship (where gpsd is installed; the test
//! says so and skips where it is not).

mod common;

use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{finish_ok, prefix, root, start_run, temp_dir};
use scenario::Scenario;
use sensor_bridge::LocalFrame;

fn plant_proc_bin() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_supervisor"))
        .parent()
        .unwrap()
        .join("plant-proc")
}

/// Kills the child when the test ends, however it ends.
struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn wait_for_port(port: u16) {
    let t = Instant::now();
    while TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(
            t.elapsed() < Duration::from_secs(10),
            "nothing listens on {port}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn the_loop_steers_the_nmea_ship_through_the_bridge() {
    let port = common::free_tcp_port();
    let out = temp_dir("hil");
    let tcp = format!("\"tcp:127.0.0.1:{port}\"");
    let args = [
        "--scenario".to_string(),
        "scenarios/paper-hil.toml".into(),
        "--duration-s".into(),
        "8".into(),
        "--set".into(),
        format!("nmea_ship.serve={tcp}"),
        "--set".into(),
        format!("bridge.input={tcp}"),
        "--set".into(),
        format!("bridge.output={tcp}"),
    ];
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = finish_ok(
        start_run(&args, &out, &prefix("hil")),
        Duration::from_secs(60),
    );
    // The NMEA ship ends with the loop, so its words are all read at once (the
    // supervisor used to wait 2 s for its still open pipe and warn).
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        !stderr.contains("may be missing from processes.log"),
        "{stderr}"
    );
    let rows = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    assert_eq!(rows.len(), 80);
    let last = rows.last().unwrap();
    // The ship, seen through GNSS noise, is where paper-retuned starts and sails
    // north-east at 6 m/s.
    assert!(
        (last.x_m - 600.0).abs() < 60.0 && (last.y_m - 500.0).abs() < 60.0,
        "{last:?}"
    );
    assert!((last.psi_deg - 30.0).abs() < 5.0, "{last:?}");
    // The controller's first orders are to port (on noisy data they chatter, so
    // on average), and the ship's rudder sensor (RSA, through the bridge) shows
    // its gear turning that way.
    let mean_cmd = rows.iter().map(|r| r.rudder_cmd_deg).sum::<f64>() / rows.len() as f64;
    assert!(mean_cmd < -5.0, "mean command {mean_cmd}");
    assert!(last.rudder_deg < -2.0, "rudder {last:?}");
}

#[test]
fn gpsd_reads_position_course_speed_and_heading_from_the_nmea_ship() {
    if Command::new("gpsd").arg("-V").output().is_err() {
        eprintln!(
            "SKIP: gpsd is not installed (Debian: gpsd gpsd-clients; scripts/setup installs them)"
        );
        return;
    }
    let (ship_port, gpsd_port) = (common::free_tcp_port(), common::free_tcp_port());
    let mut scn = Scenario::load_with(
        &root().join("scenarios/paper-hil.toml"),
        &[format!("nmea_ship.serve = \"tcp:127.0.0.1:{ship_port}\"")],
    )
    .unwrap();
    scn.file.initial.rudder_deg = 0.0;
    let cfg = scn.nmea_ship_config().unwrap();
    let dir = temp_dir("gpsd");
    let cfg_path = dir.join("nmea-ship.toml");
    std::fs::write(&cfg_path, toml::to_string(&cfg).unwrap()).unwrap();
    let _ship = Killed(
        Command::new(plant_proc_bin())
            .args(["nmea-ship", "--config"])
            .arg(&cfg_path)
            .current_dir(root())
            .spawn()
            .unwrap(),
    );
    wait_for_port(ship_port);
    let _gpsd = Killed(
        Command::new("gpsd")
            .args(["-N", "-n", "-S", &gpsd_port.to_string(), "-F"])
            .arg(dir.join("gpsd.sock"))
            .arg(format!("tcp://127.0.0.1:{ship_port}"))
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    wait_for_port(gpsd_port);
    let pipe = Command::new("gpspipe")
        .args(["-w", "-n", "40", &format!("127.0.0.1:{gpsd_port}")])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let o = common::watchdog(pipe, Duration::from_secs(30));
    let text = String::from_utf8_lossy(&o.stdout);
    let reports: Vec<serde_json::Value> = text
        .lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect();
    // gpsd reports a fix from a GGA before the cycle's RMC and VTG have given it a
    // course (about one run in three here): the first report with all three.
    let tpv = reports
        .iter()
        .find(|r| {
            r["class"] == "TPV" && r["lat"].is_f64() && r["track"].is_f64() && r["speed"].is_f64()
        })
        .expect(&text);
    let att = reports.iter().find(|r| r["class"] == "ATT").expect(&text);
    let s = &cfg.sensors;
    let (n, e) = LocalFrame::new(s.origin_lat_deg, s.origin_lon_deg)
        .to_north_east(tpv["lat"].as_f64().unwrap(), tpv["lon"].as_f64().unwrap());
    // Where the ship starts (600 m N, 500 m E), a few seconds of sailing on.
    assert!(
        (n - 600.0).abs() < 60.0 && (e - 500.0).abs() < 60.0,
        "{tpv}"
    );
    assert!((tpv["track"].as_f64().unwrap() - 32.0).abs() < 5.0, "{tpv}");
    assert!((tpv["speed"].as_f64().unwrap() - 6.2).abs() < 0.6, "{tpv}");
    assert!(
        (att["heading"].as_f64().unwrap() - 30.0).abs() < 2.0,
        "{att}"
    );
}

/// Rudder command total variation (deg) and RMS cross-track error (m) of rows.
fn tv_and_rms(rows: &[scenario::Row]) -> (f64, f64) {
    use studies::sensors::{command_tv_deg, rms_cross_track_m};
    (command_tv_deg(rows), rms_cross_track_m(rows))
}

/// The hardware-in-the-loop run and its offline twin (`simulate
/// --through-sensors`, the same sensors with the same seed read by the same
/// bridge code) over `seconds` of ship time: the command's total variation within
/// 15 % and the RMS cross-track error within 3 % of each other, and the ship
/// within 10 m at the end. What they cannot share is the real run's timing: which
/// process wins a race at a tick, a late wake-up on a loaded machine.
fn the_twin_agrees_with_the_real_run(tag: &str, controller: &str, filter: bool) {
    let seconds = 60.0;
    let port = common::free_tcp_port();
    let tcp = format!("\"tcp:127.0.0.1:{port}\"");
    let sets = [
        format!("nmea_ship.serve={tcp}"),
        format!("bridge.input={tcp}"),
        format!("bridge.output={tcp}"),
        format!("bridge.filter.enabled={filter}"),
        // Without the rudder filter, so that the rudder moves enough in a minute
        // for its total variation to be compared.
        "control.rudder_filter.corner_over_loop_rate=0".to_string(),
    ];
    let mut args = vec!["--scenario", "scenarios/paper-hil.toml"];
    let duration = seconds.to_string();
    args.extend(["--duration-s", &duration, "--controller", controller]);
    for s in &sets {
        args.extend(["--set", s]);
    }
    let out = temp_dir(tag);
    finish_ok(
        start_run(&args, &out, &prefix(tag)),
        Duration::from_secs(180),
    );
    let real = scenario::trajectory::read_csv(&out.join("trajectory.csv")).unwrap();
    let mut overrides = vec![format!("duration_s={seconds}")];
    overrides.extend(sets.iter().cloned());
    let scn = Scenario::load_with(&root().join("scenarios/paper-hil.toml"), &overrides).unwrap();
    let env = plant_proc::Environment::new(&scn.file.environment, &scn.ship, &scn.path).unwrap();
    let kind = control_proc::ControllerKind::from_name(controller).unwrap();
    let twin =
        scenario::closed_loop::simulate(&scn, kind, env, scenario::Sailing::ThroughSensors, |_| {})
            .unwrap();
    assert_eq!(real.len(), twin.len());
    let ((tv_real, rms_real), (tv_twin, rms_twin)) = (tv_and_rms(&real), tv_and_rms(&twin));
    eprintln!(
        "{controller}, filter {filter}: command TV real {tv_real:.0} twin {tv_twin:.0} deg; RMS e_y real {rms_real:.2} twin {rms_twin:.2} m"
    );
    assert!(
        (tv_real / tv_twin - 1.0).abs() < 0.15,
        "{tv_real} {tv_twin}"
    );
    assert!(
        (rms_real / rms_twin - 1.0).abs() < 0.03,
        "{rms_real} {rms_twin}"
    );
    let (a, b) = (real.last().unwrap(), twin.last().unwrap());
    let apart = (a.x_m - b.x_m).hypot(a.y_m - b.y_m);
    assert!(apart < 10.0, "{apart} m apart: {a:?} {b:?}");
}

#[test]
fn the_twin_agrees_with_the_real_run_on_raw_sensors() {
    // The only controller whose rudder chatters in the first minute (the others
    // hold full rudder through it): the one the agreement can be seen on.
    the_twin_agrees_with_the_real_run("twinraw", "afsmc-ftdo", false);
}

#[test]
fn the_twin_agrees_with_the_real_run_through_the_filter() {
    the_twin_agrees_with_the_real_run("twinfilt", "afsmc-ftdo", true);
}
