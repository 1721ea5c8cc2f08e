//! Convergence of the FTDO with the paper's gains from initial errors spanning
//! seven orders of magnitude, on a constant and on a slowly varying disturbance
//! (docs/design/controller.md), and why the observer is sub-stepped.

use observer_proc::convergence::Experiment;
use observer_proc::{Discretisation, FtdoConfig};

fn paper_gains(discretisation: Discretisation) -> FtdoConfig {
    FtdoConfig {
        n: 1.0,
        a: 0.6,
        gamma: 0.7,
        p: 0.6,
        vartheta: 0.5,
        alpha0: 0.5,
        beta0: 1.5,
        k1: 1.8,
        k2: 0.6,
        k3: 0.4,
        k4: 0.1,
        discretisation,
        substeps: 10,
        initial_estimate: 0.0,
    }
}

fn experiment(d: Discretisation) -> Experiment {
    Experiment {
        config: paper_gains(d),
        dt_s: 0.1,
        horizon_s: 400.0,
        tolerance: 1e-5, // 1 % of the ~1e-3 rad/s disturbance of the retuned runs
    }
}

const ERRORS: [f64; 8] = [1e-3, 1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4];

#[test]
fn converges_on_a_constant_disturbance_within_60_s_for_errors_up_to_1e4() {
    let e = experiment(Discretisation::SubstepsTrapezoidal);
    for e0 in ERRORS {
        for sign in [1.0, -1.0] {
            let r = e.settle(|_| 2e-3, sign * e0);
            let t = r
                .time_s
                .unwrap_or_else(|| panic!("did not settle from {}: {r:?}", sign * e0));
            assert!(t < 60.0, "error {}: {t} s", sign * e0);
        }
    }
}

#[test]
fn converges_on_a_slowly_varying_disturbance() {
    let e = experiment(Discretisation::SubstepsTrapezoidal);
    for e0 in ERRORS {
        let r = e.settle(|t| 2e-3 * (0.01 * t).sin() + 1e-3, e0);
        let t = r
            .time_s
            .unwrap_or_else(|| panic!("did not settle from {e0}: {r:?}"));
        assert!(t < 60.0, "error {e0}: {t} s");
    }
}

/// The fixed-time claim would make the time independent of the initial error. It
/// is not: it grows with the logarithm of the error (docs/design/controller.md, the
/// prototype's finding), because once q ~ 0 the error decays as exp(-(a/n) t).
#[test]
fn settling_time_grows_with_the_initial_error() {
    let e = experiment(Discretisation::SubstepsTrapezoidal);
    let t = |e0: f64| e.settle(|_| 2e-3, e0).time_s.unwrap_or(f64::INFINITY);
    let (small, large) = (t(1e-2), t(1e4));
    assert!(large > small + 10.0, "1e-2: {small} s, 1e4: {large} s");
}

/// One forward-Euler step per 0.1 s period chatters at about the tolerance and
/// never settles; the sub-stepped scheme does.
#[test]
fn plain_euler_at_the_control_rate_does_not_settle() {
    let euler = experiment(Discretisation::Euler);
    let r = euler.settle(|_| 2e-3, 1e-1);
    assert!(r.time_s.is_none(), "{r:?}");
    let sub = experiment(Discretisation::SubstepsTrapezoidal).settle(|_| 2e-3, 1e-1);
    assert!(
        sub.final_error < 0.1 * r.final_error,
        "sub-stepped {} vs Euler {}",
        sub.final_error,
        r.final_error
    );
}
