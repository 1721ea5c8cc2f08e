//! An operator's client of a running loop's track-control system, shared by
//! `supervisor pilot` and the keys of `supervisor watch`: a command is one
//! sample on the run's command topic; the controller's answer is the accepted
//! or refused event carrying the command's number.

use control_proc::pilot_wire;
use ipc_types::{pilot_event, pilot_mode, service, PilotCommand, PilotEvent, RudderCommand};
use pilot::alarm::ALL;
use pilot::{Command, Event, Mode};
use rt_shell::ipc::{IpcError, IpcNode, Sender, Tap};

/// The command topic's sending end and the event topic's tap.
pub struct Client {
    tx: Sender<PilotCommand>,
    events: Tap<PilotEvent>,
    base: u64,
    sent: u64,
}

impl Client {
    /// Opens both topics of the run on `n` (a run from before layout v10 has
    /// none: the error says which).
    pub fn open(n: &IpcNode) -> Result<Client, IpcError> {
        Ok(Client {
            events: Tap::open_shallow(n, service::PILOT_EVENT)?,
            tx: Sender::open(n, service::PILOT_COMMAND)?,
            // Numbers no other client of the run uses: this process's id above.
            base: u64::from(std::process::id()) << 32,
            sent: 0,
        })
    }

    /// Sends `command`; its number, to find the answer by, if it was published.
    pub fn send(&mut self, command: Command) -> Option<u64> {
        self.sent += 1;
        let id = self.base | self.sent;
        let mut s = pilot_wire::command_sample(command, id, pilot_event::origin::LOCAL);
        s.stamp_ns = rt_shell::monotonic_ns();
        self.tx.send(s).then_some(id)
    }

    /// The answers that came since the last call: (command number, accepted,
    /// words).
    pub fn answers(&self) -> Vec<(u64, bool, String)> {
        let mut out = Vec::new();
        self.events.drain(|e| {
            if matches!(e.kind, pilot_event::ACCEPTED | pilot_event::REFUSED) {
                out.push((
                    e.command_id,
                    e.kind == pilot_event::ACCEPTED,
                    answer_words(&e),
                ));
            }
        });
        out
    }
}

/// An answer in words.
pub fn answer_words(e: &PilotEvent) -> String {
    match pilot_wire::decode(e) {
        Ok(Event::Refused {
            command, reason, ..
        }) => format!("{command:?} refused: {reason}"),
        Ok(Event::Accepted { command, .. }) => format!("{command:?} accepted"),
        Ok(_) => "not an answer".into(),
        Err(pilot_event::reason::NO_PILOT) => {
            "refused: this run's scenario has no track-control system ([pilot])".into()
        }
        Err(_) => "refused: the loop did not understand the command".into(),
    }
}

/// The mode a command sample carries, in words; `None` without a pilot.
pub fn mode_words(c: &RudderCommand) -> Option<String> {
    if c.pilot_mode == pilot_mode::NONE {
        return None;
    }
    Some(match pilot_wire::mode_of(c.pilot_mode, c.set_heading_rad) {
        Some(Mode::Heading { set_rad }) => format!(
            "heading control, set {:.1} deg",
            set_rad.to_degrees().rem_euclid(360.0)
        ),
        Some(Mode::Track) => "track control".into(),
        Some(Mode::Standby) => "standby".into(),
        None => format!("unknown ({})", c.pilot_mode),
    })
}

/// Every alarm shown in a command sample: "101 EARLY COURSE CHANGE: active,
/// unacknowledged", in the pilot's order.
pub fn alarm_lines(c: &RudderCommand) -> Vec<String> {
    ALL.iter()
        .filter_map(|a| {
            let state = match a.state_in(c.alarms_active, c.alarms_unacknowledged) {
                (true, false) => "active, unacknowledged",
                (true, true) => "active, acknowledged",
                (false, false) => "rectified, unacknowledged",
                (false, true) => return None,
            };
            let (k, text) = a.alr();
            Some(format!("{k} {text}: {state}"))
        })
        .collect()
}
