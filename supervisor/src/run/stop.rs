//! The stop ladder: a stop request, a grace period, SIGTERM, SIGKILL.

use std::time::{Duration, Instant};

use ipc_types::{request, SupervisorRequest, LAYOUT_VERSION};
use nix::sys::signal::Signal;
use rt_shell::ipc::Sender;
use rt_shell::monotonic_ns;

use crate::run::faults::{Action, EventKind};
use crate::run::launch::Children;
use crate::run::ledger::Ledger;

/// How long each rung of the ladder waits for the processes to exit.
const RUNG: Duration = Duration::from_secs(2);

/// Sends a request to every process.
pub fn send_request(requests: &Sender<SupervisorRequest>, request: u32) {
    send_request_for(requests, request, 0);
}

/// Sends a request that carries a number of periods.
pub fn send_request_for(requests: &Sender<SupervisorRequest>, request: u32, periods: u64) {
    requests.send(SupervisorRequest {
        layout_version: LAYOUT_VERSION,
        request,
        stamp_ns: monotonic_ns(),
        periods,
    });
}

/// Waits up to `limit` for every process to exit, recording each exit.
fn wait_for_exits(children: &mut Children, w: &mut Ledger, limit: Duration) -> bool {
    let t = Instant::now();
    while !children.all_exited() && t.elapsed() < limit {
        record_exits(children, w);
        std::thread::sleep(Duration::from_millis(5));
    }
    record_exits(children, w);
    children.all_exited()
}

fn record_exits(children: &mut Children, w: &mut Ledger) {
    for (p, code) in children.poll() {
        w.event(
            EventKind::Exit,
            Some(p),
            format!("exited with code {code}"),
            Action::None,
        );
    }
}

/// Stops every process still running: request, grace period, SIGTERM, SIGKILL.
pub fn stop_ladder(w: &mut Ledger, children: &mut Children, requests: &Sender<SupervisorRequest>) {
    if children.all_exited() {
        return;
    }
    w.event(
        EventKind::StopRequest,
        None,
        "asking every process to stop".into(),
        Action::Request,
    );
    send_request(requests, request::STOP);
    if wait_for_exits(children, w, RUNG) {
        return;
    }
    w.event(
        EventKind::Sigterm,
        None,
        "grace period over".into(),
        Action::Sigterm,
    );
    children.signal(Signal::SIGTERM);
    if wait_for_exits(children, w, RUNG) {
        return;
    }
    w.event(
        EventKind::Sigkill,
        None,
        "still running after SIGTERM".into(),
        Action::Sigkill,
    );
    children.signal(Signal::SIGKILL);
    wait_for_exits(children, w, RUNG);
}
