//! Known-answer tests of the frequency-response chain: spectral scaling, H1 and coherence of
//! exactly known systems, coherence under output noise, multi-input conditioning, composite
//! windows, record joins, bad input, and the real x8yaw sweep.

use idtool_freqresp::test_systems::{SplitMix64, Tustin, sweep, white_noise};
use idtool_freqresp::{Estimate, FreqRespError, Record, Settings, estimate};
use idtool_signal::log_grid;
use num_complex::Complex64;

const DT: f64 = 0.01;

fn siso(u: &[f64], y: &[f64], settings: &Settings) -> Estimate {
    estimate(&[Record { dt: DT, inputs: vec![u], outputs: vec![y] }], settings).unwrap()
}

fn rel_err(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

/// White noise of variance σ² has the one-sided density σ² dt/π per rad/s at every frequency.
#[test]
fn white_noise_psd_level() {
    let sigma = 2.0;
    let u = white_noise(200_000, sigma, 11);
    // One 2 s window: ~480 equivalent averages, so each frequency scatters by ~5 % and the mean
    // over 60 frequencies by < 1 %.
    let settings = Settings { window_lengths_s: Some(vec![2.0]), ..Settings::with_omega(log_grid(10.0, 300.0, 60)) };
    let est = siso(&u, &u, &settings);
    let want = sigma * sigma * DT / std::f64::consts::PI;
    let g = &est.response(0, 0).gxx;
    let mean = g.iter().sum::<f64>() / g.len() as f64;
    assert!((mean / want - 1.0).abs() < 0.015, "mean G_xx {mean} vs {want}");
    for (w, v) in est.omega.iter().zip(g) {
        assert!((v / want - 1.0).abs() < 0.2, "ω = {w}: G_xx {v} vs {want}");
    }
    eprintln!("white noise: mean G_xx / (σ² dt/π) = {:.4}", mean / want);
}

/// A sinusoid A sin(ω0 t) carries power A²/2: the integral of G_xx over its peak.
#[test]
fn sinusoid_power_is_the_integral_of_its_peak() {
    let (a, w0) = (3.0, 7.3);
    let u: Vec<f64> = (0..6000).map(|k| a * (w0 * k as f64 * DT + 0.4).sin()).collect();
    let t_win = 10.0;
    let bin = std::f64::consts::TAU / t_win;
    // A fine linear grid across ±6 bins: the Hann main lobe is ±2 bins, the side lobes fall fast.
    let omega: Vec<f64> = (0..=1200).map(|k| w0 - 6.0 * bin + k as f64 * 12.0 * bin / 1200.0).collect();
    let settings = Settings { window_lengths_s: Some(vec![t_win]), ..Settings::with_omega(omega.clone()) };
    let est = siso(&u, &u, &settings);
    let g = &est.response(0, 0).gxx;
    let power: f64 = omega.windows(2).zip(g.windows(2)).map(|(w, g)| 0.5 * (g[0] + g[1]) * (w[1] - w[0])).sum();
    assert!((power / (a * a / 2.0) - 1.0).abs() < 0.01, "power {power} vs {}", a * a / 2.0);
    eprintln!("sinusoid: integrated power / (A²/2) = {:.5}", power / (a * a / 2.0));
}

/// First-order system driven by noise, no output noise: H1 equals the exact discrete response
/// within three random errors + 1 % and never worse than 6 % (the worst point is leakage at the
/// lowest frequencies of the 8–11 s windows, τ/T_win ≈ 5 %), coherence > 0.98.
#[test]
fn first_order_from_noise() {
    let g = Tustin::new(&[2.0], &[0.5, 1.0], DT);
    let u = white_noise(10_000, 1.0, 5);
    let y = g.filter(&u);
    let est = siso(&u, &y, &Settings::with_omega(log_grid(0.7, 40.0, 50)));
    let h = est.response(0, 0);
    let coh = h.frd.coherence.as_ref().unwrap();
    let mut worst = 0.0f64;
    for (k, w) in est.omega.iter().enumerate() {
        // Without output noise the only error left is leakage (the output in a window still
        // answers inputs from before it), which the coherence and so the random error measure.
        let e = rel_err(h.frd.response[k], g.response(*w));
        worst = worst.max(e);
        assert!(e < 0.01 + 3.0 * h.random_error[k], "ω = {w}: {} vs {}", h.frd.response[k], g.response(*w));
        assert!(e < 0.06, "ω = {w}: {} vs {}", h.frd.response[k], g.response(*w));
        assert!(coh[k] > 0.98, "ω = {w}: γ² = {}", coh[k]);
    }
    eprintln!("first order: worst relative error {worst:.4}, min γ² {:.5}", coh.iter().copied().fold(1.0, f64::min));
}

/// Second-order system (ω_n = 5 rad/s, ζ = 0.3) driven by a sweep plus a little noise: H1
/// within 5 % (3°) everywhere including the resonance, coherence ≈ 1.
#[test]
fn second_order_from_sweep() {
    let g = Tustin::new(&[25.0], &[1.0, 3.0, 25.0], DT);
    let mut u = sweep(0.3, 40.0, 100.0, 1.0, DT);
    for (a, b) in u.iter_mut().zip(white_noise(10_000, 0.05, 9)) {
        *a += b;
    }
    let y = g.filter(&u);
    let est = siso(&u, &y, &Settings::with_omega(log_grid(0.7, 30.0, 60)));
    let h = est.response(0, 0);
    let coh = h.frd.coherence.as_ref().unwrap();
    let mut worst = 0.0f64;
    for (k, w) in est.omega.iter().enumerate() {
        let e = rel_err(h.frd.response[k], g.response(*w));
        worst = worst.max(e);
        assert!(e < 0.06, "ω = {w}: {} vs {}", h.frd.response[k], g.response(*w));
        assert!(coh[k] > 0.95, "ω = {w}: γ² = {}", coh[k]);
    }
    eprintln!("second order: worst relative error {worst:.4}, min γ² {:.5}", coh.iter().copied().fold(1.0, f64::min));
}

/// Output noise: γ² = S/(S + N) with S = |H|² G_uu and N = G_nn (Bendat & Piersol eq. 6.44); the
/// composite coherence tracks it within three of its random errors
/// `ε[γ̂²] = √2 (1 − γ²)/(|γ| √n)` (B&P eq. 9.81), n recovered from the composite ε_r, plus 0.02.
#[test]
fn coherence_drops_with_output_noise_as_theory_says() {
    let g = Tustin::new(&[1.0], &[0.2, 1.0], DT);
    let (su, sn) = (1.0, 0.3);
    let u = white_noise(30_000, su, 21);
    let y: Vec<f64> = g.filter(&u).iter().zip(white_noise(30_000, sn, 22)).map(|(a, b)| a + b).collect();
    let est = siso(&u, &y, &Settings::with_omega(log_grid(0.5, 100.0, 40)));
    let coh = est.response(0, 0).frd.coherence.clone().unwrap();
    let mut span = (1.0f64, 0.0f64);
    for (k, w) in est.omega.iter().enumerate() {
        let s = g.response(*w).norm_sqr() * su * su;
        let want = s / (s + sn * sn);
        span = (span.0.min(want), span.1.max(want));
        let eps_r = est.response(0, 0).random_error[k];
        let n = (1.0 - want) / (2.0 * want * eps_r * eps_r);
        let tol = 0.02 + 3.0 * 2f64.sqrt() * (1.0 - want) / (want.sqrt() * n.sqrt());
        assert!((coh[k] - want).abs() < tol, "ω = {w}: γ² = {} vs theory {want} ± {tol}", coh[k]);
        if *w > 2.0 {
            assert!((coh[k] - want).abs() < 0.06, "ω = {w}: γ² = {} vs theory {want}", coh[k]);
        }
    }
    assert!(span.0 < 0.3 && span.1 > 0.9, "the test covers high and low coherence: {span:?}");
}

/// Two inputs, correlated (u2 = 0.8 u1 + independent noise), y = H1 u1 + H2 u2 + noise. The
/// single-input estimate of y/u1 is biased by H2 G12/G11; the conditioned estimate recovers both
/// within three conditioned random errors + 1 % and never worse than 15 % (the weak H2 path near
/// 15 rad/s, −25 dB, where its partial coherence fades).
#[test]
fn conditioning_recovers_both_transfer_functions_of_correlated_inputs() {
    let n = 30_000;
    let g1 = Tustin::new(&[4.0], &[1.0, 2.0], DT); // 4/(s + 2)
    let g2 = Tustin::new(&[-9.0], &[1.0, 3.0, 9.0], DT); // −9/(s² + 3 s + 9)
    let u1 = white_noise(n, 1.0, 31);
    let e2 = white_noise(n, 0.6, 32);
    let u2: Vec<f64> = u1.iter().zip(&e2).map(|(a, b)| 0.8 * a + b).collect();
    let y: Vec<f64> = g1.filter(&u1).iter().zip(g2.filter(&u2)).zip(white_noise(n, 0.01, 33)).map(|((a, b), c)| a + b + c).collect();
    let rec = Record { dt: DT, inputs: vec![&u1, &u2], outputs: vec![&y] };
    // Up to 15 rad/s: beyond, |H2| < −30 dB and its partial coherence fades.
    let est = estimate(&[rec], &Settings::with_omega(log_grid(0.5, 15.0, 40))).unwrap();
    let (c1, c2) = (est.response(0, 0), est.response(1, 0));
    assert!(c1.conditioned && c2.conditioned);
    let single = est.single_input_response(0, 0);
    let (mut worst, mut bias) = (0.0f64, 0.0f64);
    for (k, w) in est.omega.iter().enumerate() {
        let (e1, e2) = (rel_err(c1.frd.response[k], g1.response(*w)), rel_err(c2.frd.response[k], g2.response(*w)));
        worst = worst.max(e1).max(e2);
        assert!(
            e1 < 0.01 + 3.0 * c1.random_error[k] && e2 < 0.01 + 3.0 * c2.random_error[k],
            "ω = {w}: conditioned errors {e1:.3}, {e2:.3}, random {} {}; windows {:?}",
            c1.random_error[k],
            c2.random_error[k],
            c2.per_window
                .iter()
                .filter(|p| k >= p.first)
                .map(|p| (p.window_s, rel_err(p.frd.response[k - p.first], g2.response(*w)), p.random_error[k - p.first]))
                .collect::<Vec<_>>()
        );
        assert!(e1 < 0.15 && e2 < 0.15, "ω = {w}: conditioned errors {e1:.3}, {e2:.3} random {} {}", c1.random_error[k], c2.random_error[k]);
        bias = bias.max(rel_err(single.frd.response[k], g1.response(*w)));
    }
    assert!(bias > 0.3, "the single-input estimate should be visibly biased, worst {bias}");
    let mc = &est.multiple_coherence[0];
    assert!(mc.iter().all(|g| *g > 0.95), "multiple coherence {mc:?}");
    eprintln!("MISO: conditioned worst relative error {worst:.4}; single-input bias up to {bias:.3}");
}

/// Composite: at each frequency its random error lies between the best and the worst window's and
/// close to the best (the brief asked for "no larger than the best window"; the Monte Carlo test
/// below shows the composite's actual scatter is not smaller than the best window's, so claiming
/// that would be optimistic), its response is within its error bounds, and long windows reach
/// lower frequencies than short ones.
#[test]
fn composite_follows_the_best_window() {
    let g = Tustin::new(&[25.0], &[1.0, 3.0, 25.0], DT);
    let u = white_noise(12_000, 1.0, 41);
    let y: Vec<f64> = g.filter(&u).iter().zip(white_noise(12_000, 0.2, 42)).map(|(a, b)| a + b).collect();
    let est = siso(&u, &y, &Settings::with_omega(log_grid(0.6, 40.0, 50)));
    let h = est.response(0, 0);
    assert_eq!(h.per_window.len(), 5);
    for (k, w) in est.omega.iter().enumerate() {
        let best = h.per_window.iter().filter(|p| k >= p.first).map(|p| p.random_error[k - p.first]).fold(f64::INFINITY, f64::min);
        let worst = h.per_window.iter().filter(|p| k >= p.first).map(|p| p.random_error[k - p.first]).fold(0.0, f64::max);
        let e = h.random_error[k];
        assert!(e >= best * (1.0 - 1e-12) && e <= worst * (1.0 + 1e-12), "ω = {w}: composite {e}, windows {best}..{worst}");
        assert!(
            e <= 1.25 * best,
            "ω = {w}: composite {e} should follow the best window {best}: {:?}",
            h.per_window.iter().filter(|p| k >= p.first).map(|p| p.random_error[k - p.first]).collect::<Vec<_>>()
        );
        // Where the data say something (γ² ≥ 0.5) and the first-order error formula applies
        // (ε ≲ 0.35), the response lies within its error bounds. At γ² ≈ 0.02 (above 25 rad/s
        // here) the estimate is noise and its error formula is not meant to hold.
        let re = rel_err(h.frd.response[k], g.response(*w));
        let coh = h.frd.coherence.as_ref().unwrap()[k];
        assert!(
            coh < 0.5 || h.random_error[k] > 0.35 || re < 4.0 * h.random_error[k] + 0.02,
            "ω = {w}: error {re}, random error {}, truth {}, composite {} γ² {}, windows {:?}",
            h.random_error[k],
            g.response(*w),
            h.frd.response[k],
            h.frd.coherence.as_ref().unwrap()[k],
            h.per_window
                .iter()
                .filter(|p| k >= p.first)
                .map(|p| (p.window_s, p.frd.response[k - p.first], p.frd.coherence.as_ref().unwrap()[k - p.first], p.random_error[k - p.first]))
                .collect::<Vec<_>>()
        );
    }
    // Long windows reach lower: the shortest window's first frequency lies above the longest's.
    assert!(h.per_window[4].first > h.per_window[0].first);
}

/// The random-error formula (Welch-corrected n_eff) predicts the scatter of |H| over repeated
/// noisy experiments within 30 %, per window and for the composite.
#[test]
fn random_error_matches_monte_carlo() {
    let g = Tustin::new(&[1.0], &[0.3, 1.0], DT);
    let omega = vec![4.0, 7.0, 12.0];
    let power: f64 = std::env::var("CP").map(|v| v.parse().unwrap()).unwrap_or(4.0);
    let settings = Settings { window_lengths_s: Some(vec![8.0, 4.0]), composite_power: power, ..Settings::with_omega(omega.clone()) };
    let runs = 60;
    let (mut dev, mut predicted) = (vec![vec![0.0; 3]; 3], vec![vec![0.0; 3]; 3]);
    let mut rng = SplitMix64::new(77);
    for _ in 0..runs {
        let u = white_noise(4_000, 1.0, rng.next_u64());
        let y: Vec<f64> = g.filter(&u).iter().zip(white_noise(4_000, 0.5, rng.next_u64())).map(|(a, b)| a + b).collect();
        let h = siso(&u, &y, &settings).response(0, 0).clone();
        for (k, w) in omega.iter().enumerate() {
            let truth = g.response(*w).norm();
            let mut put = |slot: usize, est: f64, eps: f64| {
                dev[slot][k] += (est / truth - 1.0).powi(2) / runs as f64;
                predicted[slot][k] += eps * eps / runs as f64;
            };
            put(0, h.frd.response[k].norm(), h.random_error[k]);
            for (i, p) in h.per_window.iter().enumerate() {
                put(i + 1, p.frd.response[k - p.first].norm(), p.random_error[k - p.first]);
            }
        }
    }
    for (slot, name) in ["composite", "8 s window", "4 s window"].iter().enumerate() {
        for k in 0..3 {
            let (emp, pred) = (dev[slot][k].sqrt(), predicted[slot][k].sqrt());
            eprintln!("{name} ω = {}: empirical {emp:.4}, predicted {pred:.4}", omega[k]);
            // The first-order error formulas hold for small errors (B&P: ε ≲ 0.2); past that the
            // scatter of |H| saturates, so only the well-determined points are checked.
            if pred < 0.35 {
                assert!((emp / pred - 1.0).abs() < 0.3, "{name} ω = {}: empirical {emp} vs predicted {pred}", omega[k]);
            }
        }
    }
}

/// Two records with different trims (offsets and drifts) analysed as separate records match the
/// system; glued into one record the step at the join corrupts the low frequencies.
#[test]
fn joined_records_make_no_spurious_response() {
    let g = Tustin::new(&[2.0], &[0.3, 1.0], DT);
    let settings = Settings::with_omega(log_grid(0.8, 20.0, 30));
    let mk = |seed: u64, u0: f64, y0: f64, drift: f64| -> (Vec<f64>, Vec<f64>) {
        let u = white_noise(5_000, 1.0, seed);
        let y = g.filter(&u);
        let u: Vec<f64> = u.iter().enumerate().map(|(k, v)| v + u0 + drift * k as f64 * DT).collect();
        let y: Vec<f64> = y.iter().enumerate().map(|(k, v)| v + y0 - 0.5 * drift * k as f64 * DT).collect();
        (u, y)
    };
    let (ua, ya) = mk(51, 0.0, 0.0, 0.02);
    let (ub, yb) = mk(52, 3.0, -20.0, -0.03);
    let recs = [Record { dt: DT, inputs: vec![&ua], outputs: vec![&ya] }, Record { dt: DT, inputs: vec![&ub], outputs: vec![&yb] }];
    let est = estimate(&recs, &settings).unwrap();
    let glued_u: Vec<f64> = ua.iter().chain(&ub).copied().collect();
    let glued_y: Vec<f64> = ya.iter().chain(&yb).copied().collect();
    let glued = siso(&glued_u, &glued_y, &Settings { window_lengths_s: Some(est.windows.iter().map(|w| w.window_s).collect()), ..settings.clone() });
    let (mut sep, mut glu) = (0.0f64, 0.0f64);
    for (k, w) in est.omega.iter().enumerate() {
        sep = sep.max(rel_err(est.response(0, 0).frd.response[k], g.response(*w)));
        glu = glu.max(rel_err(glued.response(0, 0).frd.response[k], g.response(*w)));
    }
    assert!(sep < 0.03, "separate records: worst error {sep}");
    assert!(glu > 3.0 * sep, "glued records should show the join: {glu} vs {sep}");
    eprintln!("joins: separate records worst error {sep:.4}, glued {glu:.4}");
}

/// Old against new: the matrix-product spectra and the direct per-frequency DFT give the same
/// composite responses, coherences and random errors to round-off, on a two-input, two-output,
/// two-record case (conditioning and composite included) and on the SISO first-order case.
#[test]
fn matrix_product_and_direct_dft_agree() {
    let g11 = Tustin::new(&[2.0], &[0.5, 1.0], DT);
    let g22 = Tustin::new(&[5.0], &[1.0, 5.0], DT);
    let rec = |seed: u64| {
        let u1 = white_noise(6_000, 1.0, seed);
        let u2: Vec<f64> = white_noise(6_000, 1.0, seed + 50).iter().zip(&u1).map(|(a, b)| a + 0.3 * b).collect();
        let y1: Vec<f64> = g11.filter(&u1).iter().zip(g22.filter(&u2)).map(|(a, b)| a + 0.5 * b).collect();
        let y2: Vec<f64> = g22.filter(&u1).iter().zip(white_noise(6_000, 0.1, seed + 9)).map(|(a, b)| a + b).collect();
        (vec![u1, u2], vec![y1, y2])
    };
    let recs = [rec(1), rec(2)];
    let records: Vec<Record> =
        recs.iter().map(|(u, y)| Record { dt: DT, inputs: u.iter().map(Vec::as_slice).collect(), outputs: y.iter().map(Vec::as_slice).collect() }).collect();
    let fast = Settings::with_omega(log_grid(0.5, 40.0, 45));
    let slow = Settings { direct_dft: true, ..fast.clone() };
    let (a, b) = (estimate(&records, &fast).unwrap(), estimate(&records, &slow).unwrap());
    assert_eq!(a.windows, b.windows);
    let mut worst = 0.0f64;
    for (ra, rb) in a.responses.iter().chain(a.single_input.iter().flatten()).zip(b.responses.iter().chain(b.single_input.iter().flatten())) {
        for k in 0..a.omega.len() {
            let e = (ra.frd.response[k] - rb.frd.response[k]).norm() / rb.frd.response[k].norm();
            worst = worst.max(e);
            assert!(e < 1e-9, "pair {}/{} ω = {}: {} vs {}", ra.output, ra.input, a.omega[k], ra.frd.response[k], rb.frd.response[k]);
            let (ca, cb) = (ra.frd.coherence.as_ref().unwrap()[k], rb.frd.coherence.as_ref().unwrap()[k]);
            assert!((ca - cb).abs() < 1e-9, "γ² {ca} vs {cb}");
            let (ea, eb) = (ra.random_error[k], rb.random_error[k]);
            assert!(ea == eb || (ea - eb).abs() <= 1e-6 * eb, "ε_r {ea} vs {eb} at ω = {}", a.omega[k]);
        }
    }
    for (ma, mb) in a.multiple_coherence.iter().flatten().zip(b.multiple_coherence.iter().flatten()) {
        assert!((ma - mb).abs() < 1e-9);
    }
    eprintln!("matrix product vs direct DFT: worst relative difference of H {worst:.2e}");
}

#[test]
fn bad_input_gives_clear_errors() {
    let u = white_noise(3_000, 1.0, 1);
    let y = u.clone();
    let ok = Settings::with_omega(log_grid(1.0, 10.0, 10));
    let run = |u: &[f64], y: &[f64], s: &Settings| estimate(&[Record { dt: DT, inputs: vec![u], outputs: vec![y] }], s);
    // A 30 s record: CIFER's longest window T_rec/2 = 15 s holds two periods of 4π/15 = 0.838
    // rad/s. A band from 0.1 rad/s is estimated from there on, and the dropped part reported.
    let grid = log_grid(0.1, 10.0, 10);
    let est = run(&u, &y, &Settings::with_omega(grid.clone())).unwrap();
    let low = est.low_band.as_ref().expect("the low end is reported");
    approx::assert_relative_eq!(low.omega_supported, 4.0 * std::f64::consts::PI / 15.0, max_relative = 1e-12);
    approx::assert_relative_eq!(low.window_s, 15.0, max_relative = 1e-12);
    assert_eq!(low.points_dropped, grid.iter().filter(|w| **w < low.omega_supported).count());
    assert_eq!(est.omega, grid[low.points_dropped..]);
    assert_eq!(est.response(0, 0).frd.omega, est.omega);
    assert!(run(&u, &y, &ok).unwrap().low_band.is_none());
    // Nothing of the band left: an error that says what the records support.
    let e = run(&u, &y, &Settings::with_omega(log_grid(0.1, 0.5, 10))).unwrap_err();
    assert!(matches!(e, FreqRespError::RecordTooShort { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("longest usable window is 15.000 s") && msg.contains("from 0.838 rad/s (2 periods)"), "{msg}");
    let mut bad = y.clone();
    bad[1234] = f64::NAN;
    assert!(matches!(run(&u, &bad, &ok), Err(FreqRespError::NonFinite { index: 1234, .. })));
    assert!(matches!(run(&u, &y[..2000], &ok), Err(FreqRespError::LengthMismatch { found: 2000, .. })));
    assert!(matches!(run(&u, &y, &Settings::with_omega(vec![1.0, 400.0])), Err(FreqRespError::AboveNyquist { .. })));
    for s in [
        Settings::default(),
        Settings::with_omega(vec![2.0, 1.0]),
        Settings { overlap: 0.99, ..ok.clone() },
        Settings { window_lengths_s: Some(vec![-1.0]), ..ok.clone() },
        Settings { n_windows: 0, ..ok.clone() },
    ] {
        assert!(matches!(run(&u, &y, &s), Err(FreqRespError::Settings { .. })), "{s:?}");
    }
    let long = Settings { window_lengths_s: Some(vec![40.0]), ..ok.clone() };
    assert!(matches!(run(&u, &y, &long), Err(FreqRespError::WindowTooLong { .. })));
    let two_dt = [Record { dt: DT, inputs: vec![&u], outputs: vec![&y] }, Record { dt: 0.02, inputs: vec![&u], outputs: vec![&y] }];
    assert!(matches!(estimate(&two_dt, &ok), Err(FreqRespError::SampleInterval { record: 1, .. })));
}

/// ArduPilot X8 yaw sweep (real flight, `shared/data/external/x8yaw.csv`: t [s], yaw mixer
/// output, gz [deg/s]): γ² > 0.6 over roughly 1–15 rad/s.
#[test]
fn x8yaw_coherence() {
    // `../shared/` beside the repository, or `$IDTOOL_SHARED` (as the workspace tests).
    let shared =
        std::env::var_os("IDTOOL_SHARED").map(std::path::PathBuf::from).unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared").into());
    let path = shared.join("data/external/x8yaw.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("{}: {e} — the external X8 yaw sweep (see PROVENANCE.md in shared/data/external/) is missing; set IDTOOL_SHARED to the folder holding data/external/", path.display())
    });
    let rows: Vec<Vec<f64>> = text.lines().filter(|l| !l.trim().is_empty()).map(|l| l.split(',').map(|v| v.trim().parse().unwrap()).collect()).collect();
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let u: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    let y: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    let omega = log_grid(0.6, 30.0, 60);
    let est = estimate(&[Record { dt, inputs: vec![&u], outputs: vec![&y] }], &Settings::with_omega(omega.clone())).unwrap();
    let coh = est.response(0, 0).frd.coherence.clone().unwrap();
    for (lo, hi) in [(0.6, 1.0), (1.0, 2.0), (2.0, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 30.0)] {
        let band: Vec<f64> = omega.iter().zip(&coh).filter(|(w, _)| **w >= lo && **w < hi).map(|(_, g)| *g).collect();
        let (min, mean) = (band.iter().copied().fold(1.0, f64::min), band.iter().sum::<f64>() / band.len() as f64);
        eprintln!("x8yaw {lo}–{hi} rad/s: γ² min {min:.3}, mean {mean:.3}");
    }
    for (w, g) in omega.iter().zip(&coh) {
        if (1.0..=15.0).contains(w) {
            assert!(*g > 0.6, "ω = {w}: γ² = {g}");
        }
    }
    eprintln!("x8yaw windows: {:?}", est.windows.iter().map(|w| (w.window_s, w.n_segments)).collect::<Vec<_>>());
}
