//! Micro-benchmarks of the LTI core: frequency evaluation of a 20-state state-space model on 500
//! frequencies (Hessenberg form once, one pivoted Hessenberg solve per frequency), and the full
//! measure set of a 10th-order loop (poles, zeros, grid, every crossover, margins, Nichols
//! distance, DRB/DRP, ADS-33 bandwidth and phase delay, −3 dB bandwidth).
//!
//! Run: `CARGO_TARGET_DIR=/work/tgt/lti cargo bench -p idtool-lti`.

use criterion::{Criterion, criterion_group, criterion_main};
use idtool_lti::margins::{self, NicholsZone};
use idtool_lti::response::ModelResponse;
use idtool_lti::{Ss, Tf, connect, hq, poly};
use std::hint::black_box;

/// A chain of ten lightly to well damped second-order modes (0.3 to 80 rad/s): 20 states.
fn twenty_states() -> Ss {
    let mut sys: Option<Ss> = None;
    for k in 0..10 {
        let wn = 0.3 * 1.85f64.powi(k);
        let zeta = 0.02 + 0.07 * k as f64;
        let block = Tf::new(vec![wn * wn], vec![1.0, 2.0 * zeta * wn, wn * wn]).unwrap().to_ss().unwrap();
        sys = Some(match sys {
            None => block,
            Some(s) => connect::series(&s, &block).unwrap(),
        });
    }
    sys.unwrap()
}

/// A 10th-order broken loop with a 10 ms delay: lead compensation with a structural notch-like
/// zero pair, integrator, rigid body, actuator, two structural modes, a sensor filter and a
/// computation lag.
fn tenth_order_loop() -> Tf {
    let num = poly::scale(&poly::mul(&[0.5, 1.0], &[1.0 / 900.0, 2.0 * 0.05 / 30.0, 1.0]), 8.0);
    let mut den = vec![1.0, 0.0];
    for factor in [
        vec![0.25, 1.0],
        vec![1.0 / 1600.0, 2.0 * 0.7 / 40.0, 1.0],
        vec![1.0 / 961.0, 2.0 * 0.02 / 31.0, 1.0],
        vec![1.0 / 6400.0, 2.0 * 0.03 / 80.0, 1.0],
        vec![0.005, 1.0],
        vec![0.002, 1.0],
    ] {
        den = poly::mul(&den, &factor);
    }
    Tf::new(num, den).unwrap().with_delay(0.01).unwrap()
}

fn bench(c: &mut Criterion) {
    let sys = twenty_states();
    assert_eq!(sys.nstates(), 20);
    let omega = idtool_signal::log_grid(0.01, 1000.0, 500);
    c.bench_function("ss20_freqresp_500", |b| {
        b.iter(|| {
            let mut ev = sys.freq_evaluator();
            let mut acc = 0.0;
            for w in &omega {
                acc += ev.eval_siso(*w).norm();
            }
            black_box(acc)
        })
    });
    let l = tenth_order_loop();
    assert_eq!(l.den().len(), 11);
    c.bench_function("loop10_all_measures", |b| {
        b.iter(|| {
            let m = ModelResponse::from_tf(black_box(&l), None).unwrap();
            let margins = margins::stability_margins(&m);
            let nichols = margins::nichols_margin(&m, &NicholsZone::default());
            let dr = hq::disturbance_rejection(&m);
            let bw = hq::bandwidth(&m);
            let bw3 = hq::bandwidth_db(&m, 3.0);
            let zeta = hq::minimum_damping(&m);
            black_box((margins, nichols, dr, bw, bw3, zeta))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
