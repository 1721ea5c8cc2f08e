#![allow(clippy::unwrap_used)] // tests may panic
//! The navigation filter against a known trajectory: a ship of the design
//! model's yaw dynamics (with a time constant 30 % off the filter's) steering
//! rudder steps with a drift, its sensors simulated with seeded noise at their
//! own rates. The filtered state must be closer to the truth than the raw
//! measurements, and smoother; a false fix is refused; silence widens the
//! uncertainty.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensor_bridge::navfilter::{FilterConfig, Measurement, NavFilter};
use sensor_bridge::BridgeConfig;

struct Truth {
    n: f64,
    e: f64,
    psi: f64,
    r: f64,
    u: f64,
    v: f64,
}

/// The rudder the truth steers: steps of +-10 deg every 60 s (rad).
fn rudder(t: f64) -> f64 {
    match (t / 60.0) as u32 % 4 {
        0 => 0.0,
        1 => 10f64.to_radians(),
        2 => 0.0,
        _ => (-10f64).to_radians(),
    }
}

fn gauss(rng: &mut ChaCha8Rng, sd: f64) -> f64 {
    let (a, b): (f64, f64) = (rng.gen::<f64>().max(1e-300), rng.gen());
    sd * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

fn config() -> FilterConfig {
    let mut c = BridgeConfig::defaults().filter;
    c.enabled = true;
    c.nomoto_k_per_s = 0.0192;
    c.nomoto_t_s = 81.1;
    c
}

/// Runs 600 s; returns RMS errors (filtered, raw) of position (m), heading
/// (deg) and yaw rate (deg/s), and the total variation of the filtered and raw
/// yaw rate (deg/s).
fn run(
    cfg: &FilterConfig,
    seed: u64,
    mut spoil: impl FnMut(f64, &mut Measurement),
) -> [(f64, f64); 4] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut f = NavFilter::new(cfg);
    let mut x = Truth {
        n: 0.0,
        e: 0.0,
        psi: 0.3,
        r: 0.0,
        u: 7.0,
        v: 0.2,
    };
    let (k, t_true) = (0.0192, 81.1 * 1.3);
    let dt = 0.01;
    let mut sums = [(0.0, 0.0); 3];
    let mut count = [0usize; 3];
    let (mut tv_f, mut tv_raw) = (0.0f64, 0.0f64);
    let (mut last_f, mut last_raw): (Option<f64>, Option<f64>) = (None, None);
    for step in 1..=60_000u32 {
        let t = f64::from(step) * dt;
        let d = rudder(t);
        let (s, c) = x.psi.sin_cos();
        x.n += (x.u * c - x.v * s) * dt;
        x.e += (x.u * s + x.v * c) * dt;
        x.psi += x.r * dt;
        x.r += (k * d - x.r) / t_true * dt;
        f.set_rudder(d);
        if step % 100 == 0 {
            let mut m =
                Measurement::Position(x.n + gauss(&mut rng, 1.5), x.e + gauss(&mut rng, 1.5));
            spoil(t, &mut m);
            if let Measurement::Position(n, e) = m {
                sums[0].1 += (n - x.n).powi(2) + (e - x.e).powi(2);
            }
            f.update(t, m);
            let sog = (x.u.hypot(x.v) + gauss(&mut rng, 0.1)).max(0.0);
            let cog = x.psi + x.v.atan2(x.u) + gauss(&mut rng, 1f64.to_radians());
            f.update(t, Measurement::Velocity(sog, cog));
        }
        if step % 10 == 0 {
            let h = x.psi + gauss(&mut rng, 0.1f64.to_radians());
            let rot = x.r + gauss(&mut rng, 0.02f64.to_radians());
            f.update(t, Measurement::Heading(h));
            f.update(t, Measurement::YawRate(rot));
            sums[1].1 += (h - x.psi).to_degrees().powi(2);
            sums[2].1 += (rot - x.r).to_degrees().powi(2);
            count[1] += 1;
            if let Some(l) = last_raw {
                tv_raw += (rot - l).abs();
            }
            last_raw = Some(rot);
            // The state the loop would see at this 0.1 s tick.
            if let Some(est) = f.estimate(t).filter(|_| t > 60.0) {
                let (n, e) = est.north_east_m;
                sums[0].0 += (n - x.n).powi(2) + (e - x.e).powi(2);
                sums[1].0 += (est.heading_rad - x.psi).to_degrees().powi(2);
                sums[2].0 += (est.r_radps - x.r).to_degrees().powi(2);
                count[0] += 1;
                if let Some(l) = last_f {
                    tv_f += (est.r_radps - l).abs();
                }
                last_f = Some(est.r_radps);
            }
        }
    }
    let rms = |s: f64, n: usize| (s / n as f64).sqrt();
    [
        (rms(sums[0].0, count[0]), rms(sums[0].1, 600)),
        (rms(sums[1].0, count[0]), rms(sums[1].1, count[1])),
        (rms(sums[2].0, count[0]), rms(sums[2].1, count[1])),
        (tv_f.to_degrees(), tv_raw.to_degrees()),
    ]
}

#[test]
fn the_filtered_state_is_closer_to_the_truth_and_smoother_than_the_sensors() {
    for seed in [1, 2, 3] {
        let [pos, hdg, rate, tv] = run(&config(), seed, |_, _| {});
        eprintln!("seed {seed}: RMS (filtered, raw): position {pos:.3?} m, heading {hdg:.4?} deg, yaw rate {rate:.5?} deg/s; yaw-rate variation {tv:.1?} deg/s");
        assert!(pos.0 < 0.6 * pos.1, "seed {seed}: position {pos:?}");
        assert!(hdg.0 < hdg.1, "seed {seed}: heading {hdg:?}");
        assert!(rate.0 < 0.5 * rate.1, "seed {seed}: yaw rate {rate:?}");
        assert!(tv.0 < 0.2 * tv.1, "seed {seed}: yaw-rate variation {tv:?}");
    }
}

/// A fix 1 km off at 300 s: refused, and the position estimate does not move.
#[test]
fn a_false_fix_is_refused() {
    let cfg = config();
    let clean = run(&cfg, 7, |_, _| {});
    let spoilt = run(&cfg, 7, |t, m| {
        if (t - 300.0).abs() < 1e-6 {
            if let Measurement::Position(n, e) = m {
                *m = Measurement::Position(*n + 1000.0, *e);
            }
        }
    });
    // The raw error grows by the 1 km fix; the filtered one does not.
    assert!(spoilt[0].1 > clean[0].1 + 30.0, "{spoilt:?}");
    assert!(
        (spoilt[0].0 - clean[0].0).abs() < 0.05,
        "{spoilt:?} {clean:?}"
    );
}

/// While the GNSS is silent (the gyro and the ROT sensor still talking) the
/// position's uncertainty grows; the next fix brings it back. With every sensor
/// silent for longer than `max_prediction_s` there is no estimate at all.
#[test]
fn silence_widens_the_uncertainty() {
    let mut f = NavFilter::new(&config());
    f.update(0.0, Measurement::Position(0.0, 0.0));
    f.update(0.0, Measurement::Heading(0.0));
    let sigma_at = |f: &mut NavFilter, from: u32, to: u32, gnss: bool| {
        for k in from..=to {
            let t = f64::from(k) * 0.1;
            f.update(t, Measurement::Heading(0.0));
            f.update(t, Measurement::YawRate(0.0));
            if gnss && k % 10 == 0 {
                f.update(t, Measurement::Position(7.0 * t, 0.0));
                f.update(t, Measurement::Velocity(7.0, 0.0));
            }
        }
        f.estimate(f64::from(to) * 0.1).unwrap().sigma.0
    };
    let now = sigma_at(&mut f, 1, 100, true);
    let later = sigma_at(&mut f, 101, 400, false);
    assert!(later > 3.0 * now, "{now} -> {later}");
    f.update(40.0, Measurement::Position(280.0, 0.0));
    let after = f.estimate(40.0).unwrap().sigma.0;
    assert!(
        after < config().position_noise_m && after < later / 3.0,
        "{after}"
    );
    assert_eq!(f.refused(), 0);
    assert!(f.estimate(40.0 + config().max_prediction_s + 0.1).is_none());
}

/// A heading that steps 90 deg at 10 s and stays there (a compass replaced, a
/// misalignment corrected) while the GNSS is still taken: the filter refuses it
/// `restart_after_refusals` times in a row, takes itself to be wrong, starts
/// again, and counts it. (Counted over all sensors together, the fixes between
/// the refusals kept it from ever starting again: 300 headings refused.)
#[test]
fn a_heading_refused_for_good_restarts_the_filter_and_is_counted() {
    let cfg = config();
    let mut f = NavFilter::new(&cfg);
    for k in 0..400u32 {
        let t = f64::from(k) * 0.1;
        let heading = if t < 10.0 { 0.0 } else { 90f64.to_radians() };
        f.update(t, Measurement::Heading(heading));
        if k % 10 == 0 {
            f.update(t, Measurement::Position(7.0 * t, 0.0));
        }
    }
    assert!(f.restarts() >= 1, "{} refused", f.refused());
    assert!(f.refused() >= u64::from(cfg.restart_after_refusals));
    // Started again on the new heading, it takes it.
    let e = f.estimate(39.9).unwrap();
    assert!((e.heading_rad - 90f64.to_radians()).abs() < 0.05, "{e:?}");
}

/// A ship turning steadily (0.5 deg/s at 7 m/s) whose sensors all reach the
/// bridge 1 s after they measured: told the latency, the filter's heading and
/// position are those of now; not told, they lag by r L = 0.5 deg and about
/// U L = 7 m. (Measured: 5 mm and 4e-7 deg at worst told, 7.0 m and 0.50 deg not.)
#[test]
fn a_known_latency_is_taken_out() {
    let lag_s = 1.0;
    let (r, u) = (0.5f64.to_radians(), 7.0);
    let truth = |t: f64| {
        // A circle of radius u / r from heading 0 at the origin.
        let psi = r * t;
        let rad = u / r;
        (rad * psi.sin(), rad * (1.0 - psi.cos()), psi)
    };
    let errors = |told: bool| {
        let mut cfg = config();
        cfg.nomoto_k_per_s = 0.0;
        if told {
            cfg.latency.position_s = lag_s;
            cfg.latency.heading_s = lag_s;
            cfg.latency.rate_of_turn_s = lag_s;
            cfg.latency.velocity_s = lag_s;
        }
        let mut f = NavFilter::new(&cfg);
        let mut worst: (f64, f64) = (0.0, 0.0);
        for k in 0..3000u32 {
            let t = f64::from(k) * 0.1;
            let (n, e, psi) = truth(t - lag_s);
            f.update(t, Measurement::Heading(psi));
            f.update(t, Measurement::YawRate(r));
            if k % 10 == 0 {
                f.update(t, Measurement::Position(n, e));
                f.update(t, Measurement::Velocity(u, psi));
            }
            if t > 100.0 {
                let now = truth(t);
                let est = f.estimate(t).unwrap();
                let pos = (est.north_east_m.0 - now.0).hypot(est.north_east_m.1 - now.1);
                let head = (est.heading_rad - now.2).abs().to_degrees();
                worst = (worst.0.max(pos), worst.1.max(head));
            }
        }
        worst
    };
    let (told, not_told) = (errors(true), errors(false));
    assert!(
        not_told.0 > 5.0 && not_told.1 > 0.4,
        "not told: {not_told:?}"
    );
    assert!(told.0 < 1.0 && told.1 < 0.05, "told: {told:?}");
}
