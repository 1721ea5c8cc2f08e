//! What the order of the samples tells: a state sequence that goes back or jumps
//! (states lost between the plant and the supervisor), a publish stamp older than
//! its predecessor's, and the states the controller refused as out of order.

use ipc_types::{RudderCommand, ShipState};

use crate::run::faults::Fault;
use crate::run::faults::Found;
use crate::run::process::RestartTally;

/// The order of the samples seen so far.
#[derive(Debug, Default)]
pub struct SampleOrder {
    /// Sequence and publish stamp of the last state.
    last_state: Option<(u64, u64)>,
    /// The plant was restarted since the last state: it publishes its first
    /// state, the last one seen, again.
    plant_restarted: bool,
    /// States never seen: the gaps in the sequence.
    lost_states: u64,
    /// States the controllers have refused (and that are reported), counted
    /// over their restarts.
    refused: RestartTally,
}

impl SampleOrder {
    /// States never seen, over the run.
    pub fn lost_states(&self) -> u64 {
        self.lost_states
    }

    /// The plant was restarted.
    pub fn plant_restarted(&mut self) {
        self.plant_restarted = true;
    }

    /// The controller was restarted: its count starts from 0 again.
    pub fn controller_restarted(&mut self) {
        self.refused.restarted();
    }

    /// Adds a fault to `found` when state `s` does not follow the last one.
    pub fn check_state(&mut self, s: &ShipState, found: &mut Vec<Found>) {
        let restarted = std::mem::take(&mut self.plant_restarted);
        let Some((seq, stamp)) = self.last_state.replace((s.sequence, s.publish_stamp_ns)) else {
            return;
        };
        let problem = if s.publish_stamp_ns < stamp {
            Some(format!(
                "state {} is stamped {} us before state {seq}",
                s.sequence,
                (stamp - s.publish_stamp_ns) / 1000
            ))
        } else if s.sequence == seq + 1 || (restarted && s.sequence == seq) {
            None
        } else if s.sequence > seq {
            let lost = s.sequence - seq - 1;
            self.lost_states += lost;
            Some(format!(
                "the state sequence jumped from {seq} to {}: {lost} state(s) never seen",
                s.sequence
            ))
        } else {
            Some(format!(
                "the state sequence went back from {seq} to {}",
                s.sequence
            ))
        };
        if let Some(detail) = problem {
            found.push(Found {
                fault: Fault::BadState,
                ship_s: Some(s.t_s),
                detail,
                count: 1,
            });
        }
    }

    /// Adds a fault to `found` when command `c` reports states its controller
    /// refused since the last report.
    pub fn check_command(&mut self, c: &RudderCommand, found: &mut Vec<Found>) {
        let n = self.refused.update(c.refused_states);
        if n == 0 {
            return;
        }
        found.push(Found {
            fault: Fault::BadState,
            ship_s: None,
            detail: format!(
                "the controller refused {n} state(s) before answering state {}: a sequence that went back, or a stamp older than its predecessor's or from the future",
                c.state_sequence
            ),
            count: n,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(sequence: u64, publish_stamp_ns: u64) -> ShipState {
        ShipState {
            sequence,
            publish_stamp_ns,
            ..ShipState::default()
        }
    }

    fn check(o: &mut SampleOrder, states: &[(u64, u64)]) -> Vec<String> {
        let mut found = Vec::new();
        for &(k, t) in states {
            o.check_state(&state(k, t), &mut found);
        }
        found.into_iter().map(|f| f.detail).collect()
    }

    #[test]
    fn a_contiguous_sequence_is_no_fault_and_a_jump_counts_what_was_lost() {
        let mut o = SampleOrder::default();
        assert!(check(&mut o, &[(0, 10), (1, 20), (2, 30)]).is_empty());
        let found = check(&mut o, &[(6, 40)]);
        assert_eq!(found.len(), 1);
        assert!(found[0].contains("from 2 to 6: 3 state(s)"), "{found:?}");
        assert_eq!(o.lost_states(), 3);
    }

    #[test]
    fn going_back_is_a_fault_unless_a_restarted_plant_repeats_its_first_state() {
        let mut o = SampleOrder::default();
        assert_eq!(check(&mut o, &[(5, 10), (4, 20)]).len(), 1);
        assert_eq!(
            check(&mut o, &[(4, 30)]).len(),
            1,
            "a repeat without a restart"
        );
        o.plant_restarted();
        assert!(check(&mut o, &[(4, 40), (5, 50)]).is_empty());
        assert_eq!(check(&mut o, &[(6, 45)]).len(), 1, "a stamp that went back");
    }

    #[test]
    fn refused_states_are_reported_once_and_counted_over_controller_restarts() {
        let mut o = SampleOrder::default();
        let mut found = Vec::new();
        let cmd = |refused_states| RudderCommand {
            refused_states,
            ..RudderCommand::default()
        };
        o.check_command(&cmd(0), &mut found);
        o.check_command(&cmd(3), &mut found);
        o.check_command(&cmd(3), &mut found);
        assert_eq!(found.iter().map(|f| f.count).collect::<Vec<_>>(), [3]);
        o.controller_restarted();
        o.check_command(&cmd(1), &mut found);
        assert_eq!(found.iter().map(|f| f.count).collect::<Vec<_>>(), [3, 1]);
    }
}
