//! The offline twin of a hardware-in-the-loop run: the closed loop sailed through
//! the NMEA ship's sensors and the sensor bridge instead of on the plant's exact
//! state. The ship's sensors (`sensor_bridge::sensors`, the very code the
//! `plant-proc nmea-ship` shell runs) turn the true state into NMEA 0183
//! sentences with their noise, rates, latency and dropouts, drawn from their seed;
//! the bridge's decoder and fusion (with its navigation filter when
//! `[bridge.filter]` is on) turn them back into the state the controller steers
//! on; the rudder orders go back to the ship's steering gear. Deterministic:
//! the same scenario gives the same rows, to the bit.
//!
//! What happens when, as in the real-time run (docs/design/sensed-twin.md says
//! why each rule is the likely order of events there):
//! - the ship, at each of its steps t: takes the newest order the bridge sent
//!   before t, measures, sends what is due by t, and sails a step;
//! - the bridge stamps a sentence with the time the ship sent it and fuses it
//!   from its next tick on (a tick at t has drained its input just before the
//!   ship's sentences of t arrive);
//! - the bridge sends command k at tick k+1 (it waits the whole period for it),
//!   so the gear follows command k from the ship's first step after tick k+1.

use std::collections::VecDeque;

use ipc_types::ShipState;
use sensor_bridge::nmea0183::{decode_line, Decoding};
use sensor_bridge::sensors::{SensorConfig, Sensors};
use sensor_bridge::{ship_state, BridgeConfig, Decoded, Fusion, LogFormat};

/// The ship's sensors, the wire and the bridge, between the plant and the
/// controller.
#[derive(Debug, Clone)]
pub struct Sensing {
    sensors: Sensors,
    decoding: Decoding,
    fusion: Fusion,
    /// Sentences measured and not yet sent: (leaves at, s; line).
    outgoing: VecDeque<(f64, String)>,
    /// Orders the bridge sent: (sent at, s; rad), oldest first.
    orders: VecDeque<(f64, f64)>,
    /// What the steering gear follows now (rad).
    gear_order_rad: f64,
    /// The bridge's last order (rad): the rudder it reports while no rudder
    /// angle is measured.
    bridge_order_rad: f64,
}

impl Sensing {
    /// The sensors of `sensors` read by a bridge configured as `bridge`; the gear
    /// and the bridge start on `initial_order_rad`.
    pub fn new(
        sensors: &SensorConfig,
        bridge: &BridgeConfig,
        initial_order_rad: f64,
    ) -> Result<Sensing, String> {
        if bridge.format != LogFormat::Nmea0183 {
            return Err(format!(
                "bridge.format = {:?}: the simulated ship's sensors speak NMEA 0183",
                bridge.format
            ));
        }
        Ok(Sensing {
            sensors: Sensors::new(sensors.clone())?,
            decoding: Decoding {
                rudder_sign: bridge.rudder_sign,
            },
            fusion: Fusion::new(bridge),
            outgoing: VecDeque::new(),
            orders: VecDeque::new(),
            gear_order_rad: initial_order_rad,
            bridge_order_rad: initial_order_rad,
        })
    }

    /// The state the bridge publishes at its tick `t_s`, as step `sequence`.
    pub fn tick(&self, t_s: f64, sequence: u64) -> ShipState {
        ship_state(&self.fusion.state(t_s), sequence, self.bridge_order_rad)
    }

    /// The ship at its step `t_s` with true state `truth`: takes the newest order
    /// sent before `t_s` and returns it (rad, what the gear follows over the
    /// step); its sensors measure, and what is due by `t_s` reaches the bridge.
    pub fn ship_step(&mut self, t_s: f64, truth: &ShipState) -> f64 {
        while let Some(&(sent, order)) = self.orders.front() {
            if sent >= t_s {
                break;
            }
            self.gear_order_rad = order;
            self.orders.pop_front();
        }
        self.outgoing.extend(self.sensors.measure(t_s, truth));
        while let Some((leaves, line)) = self.outgoing.front() {
            if *leaves > t_s + 1e-9 {
                break;
            }
            // What the bridge cannot use it skips, as the live bridge does.
            if let Ok(Decoded::Used(fix)) = decode_line(line, &self.decoding) {
                self.fusion.apply(t_s, &fix);
            }
            self.outgoing.pop_front();
        }
        self.gear_order_rad
    }

    /// The bridge sends `order_rad` at its tick `t_s` (command k at tick k+1).
    pub fn send_order(&mut self, t_s: f64, order_rad: f64) {
        self.orders.push_back((t_s, order_rad));
        self.bridge_order_rad = order_rad;
        self.fusion.rudder_command(t_s, order_rad);
    }
}
