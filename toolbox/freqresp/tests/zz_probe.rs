use idtool_freqresp::test_systems::{Tustin, sweep, white_noise};
use idtool_freqresp::{Record, Settings, estimate};
use idtool_signal::log_grid;
const DT: f64 = 0.01;
#[test]
fn probe() {
    let g = Tustin::new(&[25.0], &[1.0, 3.0, 25.0], DT);
    let mut u = sweep(0.3, 40.0, 100.0, 1.0, DT);
    for (a, b) in u.iter_mut().zip(white_noise(10_000, 0.05, 9)) { *a += b; }
    let y = g.filter(&u);
    let g1 = Tustin::new(&[1.0], &[0.2, 1.0], DT);
    let un = white_noise(30_000, 1.0, 21);
    let yn: Vec<f64> = g1.filter(&un).iter().zip(white_noise(30_000, 0.3, 22)).map(|(a, b)| a + b).collect();
    for (mp, cp) in [(1.0, 2.0), (1.0, 4.0), (2.0, 2.0), (2.0, 4.0), (2.0, 8.0)] {
        let s = Settings { min_periods: mp, composite_power: cp, ..Settings::with_omega(log_grid(0.7, 30.0, 60)) };
        let est = estimate(&[Record { dt: DT, inputs: vec![&u], outputs: vec![&y] }], &s).unwrap();
        let h = est.response(0, 0);
        let worst = est.omega.iter().enumerate().map(|(k, w)| ((h.frd.response[k] - g.response(*w)).norm() / g.response(*w).norm(), *w)).fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        let pw: Vec<f64> = h.per_window.iter().map(|p| p.frd.omega.iter().enumerate().map(|(k, w)| (p.frd.response[k] - g.response(*w)).norm() / g.response(*w).norm()).fold(0.0, f64::max)).collect();
        eprintln!("2nd order min_periods {mp} power {cp}: composite worst {:?}, per window worst {:?}", worst, pw);
        let s = Settings { min_periods: mp, composite_power: cp, ..Settings::with_omega(log_grid(1.0, 100.0, 40)) };
        let est = estimate(&[Record { dt: DT, inputs: vec![&un], outputs: vec![&yn] }], &s).unwrap();
        let coh = est.response(0, 0).frd.coherence.clone().unwrap();
        let worst = est.omega.iter().enumerate().map(|(k, w)| { let s = g1.response(*w).norm_sqr(); (coh[k] - s / (s + 0.09), *w) }).fold((0.0, 0.0), |a: (f64, f64), b| if b.0.abs() > a.0.abs() { b } else { a });
        eprintln!("noise coherence min_periods {mp}: worst deviation {worst:?}; windows {:?}", est.windows.iter().map(|w| w.window_s).collect::<Vec<_>>());
    }
}
