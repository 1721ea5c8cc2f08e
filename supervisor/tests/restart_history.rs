#![allow(clippy::disallowed_methods, clippy::expect_used, clippy::unwrap_used)] // tests keep their own time and may panic on broken fixtures
//! What a process that joins a run late receives at once, on the services as the
//! supervisor creates them: a restarted observer in lockstep needs the state its
//! first command answers, which the plant may already have followed with the next.

use ipc_types::{service, ShipState};
use rt_shell::ipc::{node, remove_domain_segment, Receiver, Sender};
use supervisor::run::launch::create_services;

/// States k-1, k and k+1 published before the observer's restart: the new
/// subscriber gets them all, in order (with one sample of history it got only
/// k+1, and the observer waited for state k until the 5 s peer timeout: 4 runs
/// in 12 under load).
#[test]
fn a_late_subscriber_receives_the_last_states_in_order() {
    let p = format!(
        "hmthist{}x{}",
        std::process::id(),
        rt_shell::monotonic_ns() % 1_000_000_000
    );
    {
        let n = node(&p, "test").unwrap();
        let _services = create_services(&n).unwrap();
        let plant = Sender::<ShipState>::open(&n, service::SHIP_STATE).unwrap();
        for k in 443..=445 {
            assert!(plant.send(ShipState {
                sequence: k,
                ..ShipState::default()
            }));
        }
        let observer = Receiver::<ShipState>::open(&n, service::SHIP_STATE).unwrap();
        // The waiting plant hands the history to subscribers that appeared.
        plant.refresh();
        let mut got = Vec::new();
        observer.drain(|s| got.push(s.sequence));
        assert_eq!(got, [443, 444, 445]);
    }
    remove_domain_segment(&p).unwrap();
}
