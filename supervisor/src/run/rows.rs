//! The trajectory's rows, made of the samples the supervisor received: state k,
//! the command that answered it and state k+1, through the same
//! `scenario::assemble_row` the offline closed loop uses.

use std::collections::BTreeMap;

use helm_math::{GuidedSurface, NomotoModel};
use ipc_types::{state_flags, ObserverEstimate, RudderCommand, ShipState};
use scenario::{assemble_row, Row};

/// Samples kept behind the last assembled row, for restarts.
const KEEP_BEHIND_ROWS: u64 = 256;

/// The samples of the run, and the rows made of them.
#[derive(Debug, Default)]
pub struct Samples {
    /// States by sequence: those not yet in a row, and the last `KEEP_BEHIND_ROWS`
    /// before them (a restart resumes from them).
    pub states: BTreeMap<u64, ShipState>,
    /// Commands by the state sequence they answer, kept like `states`.
    pub commands: BTreeMap<u64, RudderCommand>,
    /// The rows assembled so far.
    pub rows: Vec<Row>,
    /// The next row to assemble.
    pub next_row: u64,
    /// The command in force at the last row.
    pub in_force: Option<RudderCommand>,
    /// The last observer estimate.
    pub last_estimate: Option<ObserverEstimate>,
    /// The routes offered while the loop ran, by number: a restarted
    /// controller resumes on the one accepted.
    pub routes: BTreeMap<u64, ipc_types::RouteOffer>,
}

/// What the plant steered on before any command came: its initial rudder, held.
/// The controller's quantities are unknown, so they are NaN in the row, not made up.
fn held_before_any_command(state: &ShipState) -> RudderCommand {
    RudderCommand {
        layout_version: ipc_types::LAYOUT_VERSION,
        state_sequence: state.sequence,
        command_rad: state.rudder_rad,
        demand_rad: state.rudder_rad,
        s: f64::NAN,
        a: f64::NAN,
        a_previous: f64::NAN,
        b: f64::NAN,
        s_increment: f64::NAN,
        h_hat: f64::NAN,
        rho_hat: f64::NAN,
        delta_hat_used: f64::NAN,
        delta_hat_input: f64::NAN,
        e_y_m: f64::NAN,
        e_psi_rad: f64::NAN,
        along_m: f64::NAN,
        ..RudderCommand::default()
    }
}

impl Samples {
    /// Turns received samples into rows. Row k needs state k, the command that
    /// answered it and state k+1 (for the period's rate limit). A step without its
    /// own command (a deadline miss, or a step the time schedule skipped) gets the
    /// command that was in force, once a later command or the end of the run
    /// (`finished`) shows it will not come. States the supervisor never received
    /// (its buffer overflowed while it was starved) leave a gap: the rows after it
    /// are assembled all the same, the gap shows in the times and in the
    /// `bad_state` event that counts the states lost, and the rows are fewer than
    /// the periods (the run is then incomplete).
    pub fn assemble(&mut self, surface: &GuidedSurface, design: &NomotoModel, finished: bool) {
        let s = self;
        loop {
            let k = s.next_row;
            let Some(state) = s.states.get(&k) else {
                // Lost for good once a later state has arrived (they come in order).
                match s.states.range(k + 1..).next() {
                    Some((&later, _)) => {
                        s.next_row = later;
                        continue;
                    }
                    None => break,
                }
            };
            let next = s.states.get(&(k + 1));
            // Row k needs state k+1, unless k+1 was lost and a later one came; the
            // last state of the run has no row of its own.
            let next_lost = next.is_none() && s.states.range(k + 2..).next().is_some();
            if next.is_none() && !next_lost {
                break;
            }
            let command = match s.commands.get(&k) {
                Some(c) => *c,
                None => {
                    let later = s.commands.range(k + 1..).next().is_some();
                    if !(later || finished) {
                        break;
                    }
                    s.in_force.unwrap_or_else(|| held_before_any_command(state))
                }
            };
            // Without state k+1 the period's rate limit is not known: not flagged.
            let rate_limited =
                next.is_some_and(|n| n.flags & state_flags::RUDDER_RATE_LIMITED != 0);
            let row = assemble_row(state, &command, rate_limited, surface, design);
            s.rows.push(row);
            s.in_force = Some(command);
            s.next_row += 1;
        }
        // Samples behind the rows stay for a while: a restart resumes from them.
        let keep_from = s.next_row.saturating_sub(KEEP_BEHIND_ROWS);
        s.states = s.states.split_off(&keep_from);
        s.commands = s.commands.split_off(&keep_from);
    }
}
