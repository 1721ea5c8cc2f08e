//! The faults a state sample reports on its own: deadline misses (counted over
//! the plant's restarts), misses in a row, commands the plant refused, and the
//! sensors' stale steering inputs.

use ipc_types::{refusal, sensor_refusal, state_flags, ShipState};

use crate::run::faults::Fault;
use crate::run::faults::Found;
pub use crate::run::process::RestartTally;

/// What the states have reported so far.
#[derive(Debug)]
pub struct StateFaults {
    /// Deadline misses the plant has reported, over all its restarts.
    misses: RestartTally,
    /// Commands the plant has refused, over all its restarts.
    refused: RestartTally,
    /// Sensor samples the bridge has refused, over all its restarts.
    sensor_refused: RestartTally,
    /// Rudder orders the bridge sent, over all its restarts.
    orders_sent: RestartTally,
    /// Rudder orders the bridge could not send, over all its restarts.
    orders_failed: RestartTally,
    /// The last state showed orders failing (a fault is found when they start).
    orders_failing: bool,
    /// Periods in a row run on a held command.
    held_in_a_row: u32,
    /// Held periods that do not count: a restart of the controller is under way.
    grace: u64,
    /// The steering inputs the sensors' state lacks, all reported.
    sensor_stale: u32,
    /// The first state that reported a safe state: its sequence and ship time.
    safe_since: Option<(u64, f64)>,
    /// Some state had every steering input fresh (always so in simulation).
    steerable_seen: bool,
    /// Misses in a row that make a fault (0: never).
    consecutive_miss_limit: u32,
    /// Control period in ship time (s), for the messages.
    control_period_s: f64,
}

impl StateFaults {
    /// Nothing reported yet.
    pub fn new(consecutive_miss_limit: u32, control_period_s: f64) -> Self {
        StateFaults {
            misses: RestartTally::default(),
            refused: RestartTally::default(),
            sensor_refused: RestartTally::default(),
            orders_sent: RestartTally::default(),
            orders_failed: RestartTally::default(),
            orders_failing: false,
            held_in_a_row: 0,
            grace: 0,
            sensor_stale: 0,
            safe_since: None,
            steerable_seen: false,
            consecutive_miss_limit,
            control_period_s,
        }
    }

    /// Deadline misses so far.
    pub fn misses(&self) -> u64 {
        self.misses.total()
    }

    /// The controller is being restarted: the next `periods` held periods do not
    /// count as misses in a row (the plant is told the same).
    pub fn grace(&mut self, periods: u64) {
        self.grace = periods;
        self.held_in_a_row = 0;
    }

    /// The plant was restarted: its counter starts from 0 again.
    pub fn plant_restarted(&mut self) {
        self.misses.restarted();
        self.refused.restarted();
        self.sensor_refused.restarted();
        self.orders_sent.restarted();
        self.orders_failed.restarted();
    }

    /// Rudder orders the bridge sent and could not send, over its restarts.
    pub fn orders(&self) -> (u64, u64) {
        (self.orders_sent.total(), self.orders_failed.total())
    }

    /// The first state that reported a safe state (sequence, ship time s).
    pub fn safe_since(&self) -> Option<(u64, f64)> {
        self.safe_since
    }

    /// Whether any state had every steering input fresh.
    pub fn steerable_seen(&self) -> bool {
        self.steerable_seen
    }

    /// Adds the faults state `s` reports to `found`.
    pub fn check(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        if s.flags & state_flags::SAFE_STATE != 0 && self.safe_since.is_none() {
            self.safe_since = Some((s.sequence, s.t_s));
        }
        let steering = state_flags::STEERING_INPUTS;
        self.steerable_seen |= s.flags & steering == steering;
        self.deadline_misses(s, found);
        self.sensors(s, found);
        self.misses_in_a_row(s, found);
        self.refused_commands(s, found);
        self.refused_sensor_samples(s, found);
        self.order_output(s, found);
    }

    /// A fault when orders start failing to reach the steering system (once per
    /// run of failures: a dead link fails every period, and one event says so).
    fn order_output(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        let sent = self.orders_sent.update(s.orders_sent);
        let failed = self.orders_failed.update(s.orders_failed);
        let was_failing = self.orders_failing;
        self.orders_failing = failed > 0 || (was_failing && sent == 0);
        if failed == 0 || was_failing {
            return;
        }
        found.push(Found {
            fault: Fault::OrderOutputFailed,
            ship_s: Some(s.t_s),
            detail: format!(
                "the bridge could not send {failed} rudder order(s) to the steering system before state {} ({} sent so far): the ship is not being steered by the loop while this lasts",
                s.sequence,
                self.orders_sent.total()
            ),
            count: failed,
        });
    }

    /// The samples the bridge refused since the last state, as one fault.
    fn refused_sensor_samples(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        let n = self.sensor_refused.update(s.refused_sensor_samples);
        if n == 0 {
            return;
        }
        found.push(Found {
            fault: Fault::SensorRefused,
            ship_s: Some(s.t_s),
            detail: format!(
                "the bridge refused {n} implausible sensor sample(s) before state {} (the last {}): not taken, the ship is steered on what it can have done",
                s.sequence,
                sensor_refusal::describe(s.last_sensor_refusal)
            ),
            count: n,
        });
    }

    /// The commands the plant refused since the last state, as one fault (a
    /// flood makes one event per state, not one per sample). The state carries a
    /// running count, so two refusals within one period are two.
    fn refused_commands(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        let n = self.refused.update(s.refused_commands);
        if n == 0 {
            return;
        }
        found.push(Found {
            fault: Fault::BadCommand,
            ship_s: Some(s.t_s),
            detail: format!(
                "the plant refused {n} command(s) before state {} (the last {}) and held the last good one",
                s.sequence,
                refusal::describe(s.last_refusal)
            ),
            count: n,
        });
    }

    fn deadline_misses(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        let d = self.misses.update(s.deadline_misses);
        if d > 0 {
            found.push(Found {
                fault: Fault::DeadlineMiss,
                ship_s: Some(s.t_s),
                detail: format!(
                    "{d} command(s) missing at tick {}; last command held",
                    s.sequence
                ),
                count: d,
            });
        }
    }

    /// A fault when the plant has held the rudder for `consecutive_miss_limit`
    /// periods in a row (once per run of misses).
    fn misses_in_a_row(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        if s.flags & state_flags::COMMAND_HELD == 0 {
            self.held_in_a_row = 0;
            self.grace = 0;
            return;
        }
        if self.grace > 0 {
            self.grace -= 1;
            return;
        }
        self.held_in_a_row += 1;
        let limit = self.consecutive_miss_limit;
        if limit > 0 && self.held_in_a_row == limit {
            found.push(Found {
                fault: Fault::ConsecutiveMisses,
                ship_s: Some(s.t_s),
                detail: format!(
                    "{limit} deadlines missed in a row up to state {}: the rudder has been held for {:.1} s of ship time",
                    s.sequence,
                    f64::from(limit) * self.control_period_s
                ),
                count: 1,
            });
        }
    }

    /// A sensor fault when the bridge's state loses a steering input it had (or
    /// never had one); an input that comes back can be lost, and reported, again.
    fn sensors(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        if s.flags & state_flags::FROM_SENSORS == 0 {
            return;
        }
        let missing = state_flags::STEERING_INPUTS & !s.flags;
        let new = missing & !self.sensor_stale;
        self.sensor_stale = missing;
        if new == 0 {
            return;
        }
        let names = [
            (state_flags::POSITION_FRESH, "position"),
            (state_flags::HEADING_FRESH, "heading"),
            (state_flags::VELOCITY_FRESH, "velocity"),
            (state_flags::YAW_RATE_FRESH, "yaw rate"),
        ];
        let stale: Vec<&str> = names
            .iter()
            .filter(|(b, _)| new & b != 0)
            .map(|(_, n)| *n)
            .collect();
        found.push(Found {
            fault: Fault::SensorStale,
            ship_s: Some(s.t_s),
            detail: format!(
                "state {}: no fresh {} from the sensors; the controller orders its stale-input rudder",
                s.sequence,
                stale.join(", ")
            ),
            count: 1,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(sequence: u64, refused_commands: u64) -> ShipState {
        ShipState {
            sequence,
            refused_commands,
            ..ShipState::default()
        }
    }

    fn refusals(found: &[Found]) -> u64 {
        found
            .iter()
            .filter(|f| matches!(f.fault, Fault::BadCommand))
            .map(|f| f.count)
            .sum()
    }

    #[test]
    fn two_refusals_in_one_period_are_two_faults_and_survive_a_restart() {
        let mut faults = StateFaults::new(0, 0.5);
        let mut found = Vec::new();
        faults.check(&state(1, 0), &mut found);
        assert_eq!(refusals(&found), 0);
        faults.check(&state(2, 2), &mut found);
        assert_eq!(refusals(&found), 2);
        faults.check(&state(3, 2), &mut found);
        assert_eq!(
            refusals(&found),
            2,
            "a count already reported is not reported again"
        );
        faults.plant_restarted();
        faults.check(&state(4, 1), &mut found);
        assert_eq!(
            refusals(&found),
            3,
            "the restarted plant counts from 0 again"
        );
    }
}
