//! The observer as a process: its configuration file and the conversions between
//! samples and the observer's input and output.

use ipc_types::{command_flags, ObserverEstimate, RudderCommand, ShipState, LAYOUT_VERSION};
use serde::{Deserialize, Serialize};

use crate::{FtdoConfig, FtdoState, ObserverInput, ObserverOutput};

/// Configuration of the observer process.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObserverProcessConfig {
    /// Observer gains.
    pub observer: FtdoConfig,
    /// Control period (s).
    pub period_s: f64,
    /// Control periods to run.
    pub periods: u64,
    /// First command sequence to consume (0, or where a restart resumes).
    #[serde(default)]
    pub start_sequence: u64,
    /// State to resume from after a restart.
    #[serde(default)]
    pub resume: Option<FtdoState>,
    /// After a restart: the applied rudder of state `start_sequence` (rad), the one
    /// thing the first command's update needs from its state. In lockstep the plant
    /// is waiting on the next state by then and republishes only that one, so
    /// without this a restarted observer never sees the state it needs.
    #[serde(default)]
    pub first_state_rudder_rad: Option<f64>,
}

impl ObserverProcessConfig {
    /// The state the first command answers, as far as the observer needs it (its
    /// applied rudder), when a restart brought it along.
    pub fn first_state(&self) -> Option<ShipState> {
        self.first_state_rudder_rad.map(|rudder_rad| ShipState {
            sequence: self.start_sequence,
            rudder_rad,
            ..ShipState::default()
        })
    }
}

/// The estimate the observer's state `s` stands for (no command answered yet).
pub fn current_estimate(s: &FtdoState) -> ObserverEstimate {
    ObserverEstimate {
        layout_version: LAYOUT_VERSION,
        delta_hat: s.delta_hat,
        manifold: s.q,
        surface_error_rad: s.z,
        twisting_integral: s.w,
        ..ObserverEstimate::default()
    }
}

/// The observer's state after consuming command k, rebuilt from its estimate k and
/// state k: what a restarted observer resumes from.
pub fn state_after(e: &ObserverEstimate, s: &ShipState) -> FtdoState {
    FtdoState {
        z: e.surface_error_rad,
        delta_hat: e.delta_hat,
        w: e.twisting_integral,
        rudder_previous_rad: s.rudder_rad,
        has_previous: true,
        q: e.manifold,
    }
}

/// The observer's input from command k and state k (for the applied rudder).
pub fn input_from(c: &RudderCommand, s: &ShipState) -> ObserverInput {
    ObserverInput {
        s_increment: c.s_increment,
        has_increment: c.flags & command_flags::HAS_INCREMENT != 0,
        a: c.a,
        a_previous: c.a_previous,
        b: c.b,
        rudder_applied_rad: s.rudder_rad,
    }
}

/// Whether command `c` can update the observer: of this layout, with finite
/// terms, and a control step (not the controller's stale-input rudder). An
/// unusable one leaves the estimate as it was ([`held_sample`]).
pub fn command_usable(c: &RudderCommand) -> bool {
    c.layout_version == LAYOUT_VERSION
        && c.flags & command_flags::STALE_INPUT == 0
        && [c.s_increment, c.a, c.a_previous, c.b]
            .iter()
            .all(|v| v.is_finite())
}

/// What the observer does with a command waiting for its update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Turn {
    /// Update on it with this state.
    Use(ShipState),
    /// Drop it: it answers a state already done (a copy, or one come back), or
    /// carries a stamp that is not its state's.
    Drop,
    /// Keep it until its state arrives.
    Wait,
}

/// What to do with command `c` when `done` commands are done and `states` were
/// seen. A restarted observer's first state is made from its configuration and
/// has no stamp (0): any stamp answers it.
pub fn turn_of<'a>(
    c: &RudderCommand,
    done: u64,
    states: impl IntoIterator<Item = &'a ShipState>,
) -> Turn {
    if c.state_sequence < done {
        return Turn::Drop;
    }
    let mut seen = false;
    for s in states {
        if s.sequence == c.state_sequence {
            if s.publish_stamp_ns == c.state_stamp_ns || s.publish_stamp_ns == 0 {
                return Turn::Use(*s);
            }
            seen = true;
        }
    }
    if seen {
        Turn::Drop
    } else {
        Turn::Wait
    }
}

/// The estimate for command `c` when it cannot update the observer: `last`
/// again, answering `c`.
pub fn held_sample(last: &ObserverEstimate, c: &RudderCommand) -> ObserverEstimate {
    ObserverEstimate {
        layout_version: LAYOUT_VERSION,
        command_sequence: c.state_sequence,
        ..*last
    }
}

/// The estimate sample after consuming command `c`; stamps are the shell's.
pub fn estimate_sample(out: &ObserverOutput, c: &RudderCommand) -> ObserverEstimate {
    ObserverEstimate {
        layout_version: LAYOUT_VERSION,
        command_sequence: c.state_sequence,
        delta_hat: out.delta_hat,
        manifold: out.q,
        surface_error_rad: out.z,
        twisting_integral: out.w,
        ..ObserverEstimate::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command() -> RudderCommand {
        RudderCommand {
            layout_version: LAYOUT_VERSION,
            flags: command_flags::HAS_INCREMENT,
            state_sequence: 7,
            a: 0.001,
            b: 0.01,
            s_increment: 0.0001,
            ..RudderCommand::default()
        }
    }

    #[test]
    fn only_a_finite_control_step_of_this_layout_updates_the_observer() {
        assert!(command_usable(&command()));
        for bad in [f64::NAN, f64::INFINITY] {
            assert!(!command_usable(&RudderCommand {
                a: bad,
                ..command()
            }));
            assert!(!command_usable(&RudderCommand {
                b: bad,
                ..command()
            }));
            assert!(!command_usable(&RudderCommand {
                s_increment: bad,
                ..command()
            }));
        }
        let stale = RudderCommand {
            flags: command_flags::STALE_INPUT,
            ..command()
        };
        assert!(
            !command_usable(&stale),
            "the stale-input rudder is no control step"
        );
        assert!(!command_usable(&RudderCommand {
            layout_version: 1,
            ..command()
        }));
    }

    #[test]
    fn a_held_estimate_answers_the_command_with_the_old_values() {
        let last = ObserverEstimate {
            command_sequence: 6,
            delta_hat: 0.002,
            manifold: 1.5,
            ..ObserverEstimate::default()
        };
        let e = held_sample(&last, &command());
        assert_eq!(
            (e.command_sequence, e.delta_hat, e.manifold),
            (7, 0.002, 1.5)
        );
    }

    #[test]
    fn copies_stale_answers_and_forged_stamps_are_dropped_and_early_ones_wait() {
        let state = |sequence, publish_stamp_ns| ShipState {
            sequence,
            publish_stamp_ns,
            ..ShipState::default()
        };
        let states = [state(6, 600), state(7, 700)];
        let answer = |state_sequence, state_stamp_ns| RudderCommand {
            state_sequence,
            state_stamp_ns,
            ..command()
        };
        assert_eq!(turn_of(&answer(7, 700), 7, &states), Turn::Use(states[1]));
        assert_eq!(turn_of(&answer(7, 700), 8, &states), Turn::Drop, "done");
        assert_eq!(turn_of(&answer(7, 699), 7, &states), Turn::Drop, "forged");
        assert_eq!(turn_of(&answer(8, 800), 7, &states), Turn::Wait);
        let restarted = [state(7, 0)];
        assert!(matches!(
            turn_of(&answer(7, 123), 7, &restarted),
            Turn::Use(_)
        ));
    }
}
