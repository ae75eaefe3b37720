//! Discrete-time transfer functions as a firmware runs them: H(z) at sample period T, made from a
//! continuous one by Tustin (with pre-warping), forward Euler or backward Euler, evaluated on the
//! unit circle z = e^(jωT); and the zero-order hold's frequency response (1 − e^(−jωT))/(jωT),
//! the sample-and-hold that a sampled loop adds between the controller and the actuator.
//!
//! A discrete block enters a [`crate::diagram::Diagram`] exactly: its states are held for one
//! sample, and a hold of T is a pure delay e^(−sT) = z⁻¹ (see `Block::discrete`), so the
//! diagram's exact-delay evaluation gives H(e^(jωT)) with no approximation. The sampler's
//! aliasing is left out (the fundamental-frequency view of a sampled loop): below the Nyquist
//! frequency π/T, with an anti-aliased measurement, it is what margins and bandwidths read.

use crate::diagram::{Block, BlockKind, DiagramError, ErrorKind};
use crate::{Complex64, LtiError, Ss, Tf, poly};
use nalgebra::DMatrix;

/// How a continuous transfer function becomes a discrete one (the substitution for s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Bilinear s = c (z − 1)/(z + 1) with c = ω_p / tan(ω_p T/2) (pre-warped: exact at ω_p) or
    /// c = 2/T when `prewarp_rad_s` is `None`.
    Tustin {
        /// Pre-warp frequency ω_p (rad/s), below the Nyquist frequency π/T.
        prewarp_rad_s: Option<f64>,
    },
    /// s = (z − 1)/T: the integrator T/(z − 1) that updates after the output is computed
    /// (PX4's rate-loop integral, `_rate_int += I·e·dt` after the output).
    ForwardEuler,
    /// s = (z − 1)/(T z): the integrator T z/(z − 1) that updates before the output is computed
    /// (ArduPilot's AC_PID, `_integrator += e·ki·dt` then the output), and the backward
    /// difference (1 − z⁻¹)/T both firmwares use for the derivative.
    BackwardEuler,
}

impl Method {
    /// A short name for reports (`tustin@5.000rad/s`, `forward-euler`, `backward-euler`).
    pub fn name(&self) -> String {
        match self {
            Method::Tustin { prewarp_rad_s: Some(w) } => format!("tustin prewarped at {w:.4} rad/s"),
            Method::Tustin { prewarp_rad_s: None } => "tustin".into(),
            Method::ForwardEuler => "forward-euler".into(),
            Method::BackwardEuler => "backward-euler".into(),
        }
    }
}

/// A discrete transfer function num(z)/den(z) (descending powers of z, den monic, proper) at
/// sample period `sample_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteTf {
    /// Numerator coefficients, descending powers of z, padded to the denominator's length.
    pub num: Vec<f64>,
    /// Denominator coefficients, descending powers of z, leading 1.
    pub den: Vec<f64>,
    /// Sample period T (s).
    pub sample_s: f64,
}

impl DiscreteTf {
    /// A discrete transfer function; the denominator is made monic and the numerator padded.
    pub fn new(num: Vec<f64>, den: Vec<f64>, sample_s: f64) -> Result<Self, LtiError> {
        if !(sample_s.is_finite() && sample_s > 0.0) {
            return Err(LtiError::Invalid(format!("sample_s: expected a positive sample period, found {sample_s}")));
        }
        let trim = |p: Vec<f64>| -> Vec<f64> {
            let first = p.iter().position(|c| *c != 0.0).unwrap_or(p.len().saturating_sub(1));
            p[first..].to_vec()
        };
        let (num, den) = (trim(num), trim(den));
        if den.is_empty() || den[0] == 0.0 || num.iter().chain(&den).any(|c| !c.is_finite()) {
            return Err(LtiError::Invalid("den: expected finite coefficients with a nonzero leading one".into()));
        }
        if num.len() > den.len() {
            return Err(LtiError::Invalid(format!("num: degree {} above the denominator's {} (not causal)", num.len() - 1, den.len() - 1)));
        }
        let lead = den[0];
        let mut padded = vec![0.0; den.len() - num.len()];
        padded.extend(num.iter().map(|c| c / lead));
        Ok(Self { num: padded, den: den.iter().map(|c| c / lead).collect(), sample_s })
    }

    /// The discrete equivalent of `tf` (its delay is not carried: a delay is a diagram block).
    pub fn from_tf(tf: &Tf, sample_s: f64, method: Method) -> Result<Self, LtiError> {
        if !(sample_s.is_finite() && sample_s > 0.0) {
            return Err(LtiError::Invalid(format!("sample_s: expected a positive sample period, found {sample_s}")));
        }
        // s = (a1 z + a0)/(b1 z + b0); N(s)(b1 z + b0)^n = Σ n_k (a1 z + a0)^k (b1 z + b0)^(n−k).
        let (a, b) = match method {
            Method::Tustin { prewarp_rad_s } => {
                let c = match prewarp_rad_s {
                    Some(w) => {
                        if !(w.is_finite() && w > 0.0 && w * sample_s < std::f64::consts::PI) {
                            return Err(LtiError::Invalid(format!(
                                "prewarp_rad_s: expected 0 < ω_p < π/T = {:.4} rad/s, found {w}",
                                std::f64::consts::PI / sample_s
                            )));
                        }
                        w / (w * sample_s / 2.0).tan()
                    }
                    None => 2.0 / sample_s,
                };
                ([c, -c], [1.0, 1.0])
            }
            Method::ForwardEuler => ([1.0, -1.0], [0.0, sample_s]),
            Method::BackwardEuler => ([1.0, -1.0], [sample_s, 0.0]),
        };
        let n = tf.den().len() - 1;
        let map = |p: &[f64]| -> Vec<f64> {
            let deg = p.len() - 1;
            let mut acc = vec![0.0; n + 1];
            for (i, c) in p.iter().enumerate() {
                let k = deg - i; // power of s
                let mut term = vec![*c];
                for _ in 0..k {
                    term = poly::mul(&term, &a);
                }
                for _ in 0..n - k {
                    term = poly::mul(&term, &b);
                }
                let off = acc.len() - term.len();
                for (j, t) in term.iter().enumerate() {
                    acc[off + j] += t;
                }
            }
            acc
        };
        Self::new(map(tf.num()), map(tf.den()), sample_s)
    }

    /// H(z) at a point of the z-plane.
    pub fn eval_z(&self, z: Complex64) -> Complex64 {
        let horner = |p: &[f64]| p.iter().fold(Complex64::new(0.0, 0.0), |acc, c| acc * z + *c);
        horner(&self.num) / horner(&self.den)
    }

    /// H(e^(jωT)): the frequency response at ω (rad/s).
    pub fn eval(&self, omega: f64) -> Complex64 {
        self.eval_z(Complex64::new(0.0, omega * self.sample_s).exp())
    }

    /// Order (denominator degree).
    pub fn order(&self) -> usize {
        self.den.len() - 1
    }

    /// The controllable canonical realisation x[k+1] = A x[k] + B u[k], y[k] = C x[k] + D u[k]
    /// as (A row-major n×n, B n, C n, D).
    pub fn realisation(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
        let n = self.order();
        let d = self.num[0];
        let mut a = vec![0.0; n * n];
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        if n > 0 {
            for j in 0..n {
                a[j] = -self.den[j + 1];
                c[j] = self.num[j + 1] - d * self.den[j + 1];
            }
            for i in 1..n {
                a[i * n + i - 1] = 1.0;
            }
            b[0] = 1.0;
        }
        (a, b, c, d)
    }

    /// Poles (roots of the denominator in z).
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        poly::roots(&self.den)
    }
}

impl Block {
    /// A discrete transfer function from `input` to `output`, run every `sample_s`: its states
    /// are signals `<name>.x<k>` written each sample and read back one sample later (a delay of
    /// T is z⁻¹), so the diagram evaluates it at z = e^(sT) exactly.
    pub fn discrete(name: &str, input: &str, output: &str, h: &DiscreteTf) -> Result<Self, DiagramError> {
        let n = h.order();
        let (a, b, c, d) = h.realisation();
        // Outputs [y; x⁺] = [D C; B A] [u; x], x = x⁺ delayed by one sample.
        let mut m = DMatrix::zeros(n + 1, n + 1);
        m[(0, 0)] = d;
        for j in 0..n {
            m[(0, j + 1)] = c[j];
            m[(j + 1, 0)] = b[j];
            for k in 0..n {
                m[(j + 1, k + 1)] = a[j * n + k];
            }
        }
        let states: Vec<String> = (1..=n).map(|k| format!("{name}.x{k}")).collect();
        let inputs: Vec<String> = std::iter::once(input.to_string()).chain(states.iter().cloned()).collect();
        let outputs: Vec<String> = std::iter::once(output.to_string()).chain(states.iter().cloned()).collect();
        let delays: Vec<f64> = std::iter::once(0.0).chain(std::iter::repeat_n(h.sample_s, n)).collect();
        let ss = Ss::gain(m)
            .and_then(|s| s.with_names(Vec::new(), inputs, outputs))
            .and_then(|s| s.with_input_delays(delays))
            .map_err(|e| DiagramError::block(name, ErrorKind::Invalid, e.to_string()))?;
        Ok(Self { name: name.into(), kind: BlockKind::Discrete(h.clone()), ss })
    }

    /// The zero-order hold of a loop sampled every `sample_s`, with unit DC gain:
    /// ẋ = (u(t) − u(t − T))/T, y = x, whose response is exactly [`zoh_response`].
    pub fn zoh(name: &str, input: &str, output: &str, sample_s: f64) -> Result<Self, DiagramError> {
        if !(sample_s.is_finite() && sample_s > 0.0) {
            return Err(DiagramError::block(name, ErrorKind::Invalid, format!("sample_s: expected a positive sample period, found {sample_s}")));
        }
        let ss = Ss::new(
            DMatrix::zeros(1, 1),
            DMatrix::from_row_slice(1, 2, &[1.0 / sample_s, -1.0 / sample_s]),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 2),
        )
        .and_then(|s| s.with_names(vec![format!("{name}.x1")], vec![input.into(), input.into()], vec![output.into()]))
        .and_then(|s| s.with_input_delays(vec![0.0, sample_s]))
        .map_err(|e| DiagramError::block(name, ErrorKind::Invalid, e.to_string()))?;
        Ok(Self { name: name.into(), kind: BlockKind::Zoh(sample_s), ss })
    }
}

/// The zero-order hold's response with unit DC gain, (1 − e^(−jωT))/(jωT) = e^(−jωT/2)·sinc(ωT/2):
/// a half-sample delay and a small gain droop.
pub fn zoh_response(omega: f64, sample_s: f64) -> Complex64 {
    let x = omega * sample_s / 2.0;
    let sinc = if x.abs() < 1e-8 { 1.0 - x * x / 6.0 } else { x.sin() / x };
    Complex64::from_polar(sinc, -x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Complex64, b: Complex64, tol: f64) -> bool {
        (a - b).norm() <= tol * (1.0 + b.norm())
    }

    #[test]
    fn tustin_with_prewarp_is_exact_at_the_prewarp_frequency() {
        // A PI and a second-order command model at 50 Hz, pre-warped at 5 and 20 rad/s.
        let t = 0.02;
        for (tf, wp) in [(Tf::new(vec![9.0, 2.0], vec![1.0, 0.0]).unwrap(), 5.0), (Tf::new(vec![9.0], vec![1.0, 4.8, 9.0]).unwrap(), 20.0)] {
            let d = DiscreteTf::from_tf(&tf, t, Method::Tustin { prewarp_rad_s: Some(wp) }).unwrap();
            let exact = tf.eval(wp);
            assert!(close(d.eval(wp), exact, 1e-12), "{} vs {exact}", d.eval(wp));
            // Without pre-warp it is not exact there (the test can fail).
            let plain = DiscreteTf::from_tf(&tf, t, Method::Tustin { prewarp_rad_s: None }).unwrap();
            assert!(!close(plain.eval(wp), exact, 1e-6));
        }
    }

    #[test]
    fn euler_integrators_are_the_firmware_forms() {
        let t = 0.004;
        let i = Tf::new(vec![1.0], vec![1.0, 0.0]).unwrap();
        let fe = DiscreteTf::from_tf(&i, t, Method::ForwardEuler).unwrap();
        assert_eq!((fe.num.clone(), fe.den.clone()), (vec![0.0, t], vec![1.0, -1.0])); // T/(z − 1)
        let be = DiscreteTf::from_tf(&i, t, Method::BackwardEuler).unwrap();
        assert_eq!((be.num.clone(), be.den.clone()), (vec![t, 0.0], vec![1.0, -1.0])); // T z/(z − 1)
        // Tustin without pre-warp: (T/2)(z + 1)/(z − 1), python-control c2d(1/s, T, 'tustin').
        let tu = DiscreteTf::from_tf(&i, t, Method::Tustin { prewarp_rad_s: None }).unwrap();
        assert!((tu.num[0] - t / 2.0).abs() < 1e-15 && (tu.num[1] - t / 2.0).abs() < 1e-15);
    }

    #[test]
    fn realisation_reproduces_the_transfer_function() {
        let d = DiscreteTf::new(vec![0.5, -0.2, 0.1], vec![1.0, -1.2, 0.5], 0.01).unwrap();
        let (a, b, c, dd) = d.realisation();
        for w in [0.3, 3.0, 30.0, 250.0] {
            let z = Complex64::new(0.0, w * 0.01).exp();
            // (zI − A)⁻¹B for the 2×2 companion form.
            let m = [z - a[0], Complex64::new(-a[1], 0.0), Complex64::new(-a[2], 0.0), z - a[3]];
            let det = m[0] * m[3] - m[1] * m[2];
            let x0 = (m[3] * b[0] - m[1] * b[1]) / det;
            let x1 = (-m[2] * b[0] + m[0] * b[1]) / det;
            let h = x0 * c[0] + x1 * c[1] + dd;
            assert!(close(h, d.eval(w), 1e-12));
        }
    }

    #[test]
    fn zoh_is_a_half_sample_delay_with_sinc_gain() {
        let t = 0.01;
        let w = 100.0;
        let direct = (Complex64::new(1.0, 0.0) - Complex64::new(0.0, -w * t).exp()) / Complex64::new(0.0, w * t);
        assert!(close(zoh_response(w, t), direct, 1e-14));
        assert!((zoh_response(w, t).arg() + w * t / 2.0).abs() < 1e-14);
    }

    #[test]
    fn a_discrete_block_in_a_diagram_is_evaluated_exactly() {
        use crate::diagram::{Diagram, ExternalInput};
        // e → PI(z) → ZOH → plant 4/(s(s + 2)) → y, fed back; broken at the hold's input.
        let t = 0.02;
        let pi = DiscreteTf::from_tf(&Tf::new(vec![1.5, 0.5], vec![1.0, 0.0]).unwrap(), t, Method::Tustin { prewarp_rad_s: Some(2.0) }).unwrap();
        let plant = Tf::new(vec![4.0], vec![1.0, 2.0, 0.0]).unwrap();
        let blocks = vec![
            Block::sum("err", &["r", "y"], &[1.0, -1.0], "e").unwrap(),
            Block::discrete("pi", "e", "u", &pi).unwrap(),
            Block::zoh("hold", "u", "u_held", t).unwrap(),
            Block::tf("plant", "u_held", "y", &plant).unwrap(),
        ];
        let ext = vec![ExternalInput { name: "r".into(), unit: String::new(), adds_to: None }];
        let d = Diagram::new(blocks, ext, vec!["y".into()]).unwrap();
        let omega = [0.2, 1.0, 3.0, 20.0, 100.0];
        let l = d.loop_response("u", &omega).unwrap();
        for (k, &w) in omega.iter().enumerate() {
            let expected = pi.eval(w) * zoh_response(w, t) * plant.eval(w);
            assert!(close(l.response[k], expected, 1e-10), "ω = {w}: {} vs {expected}", l.response[k]);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let i = Tf::new(vec![1.0], vec![1.0, 0.0]).unwrap();
        assert!(DiscreteTf::from_tf(&i, 0.01, Method::Tustin { prewarp_rad_s: Some(400.0) }).is_err());
        assert!(DiscreteTf::from_tf(&i, 0.0, Method::ForwardEuler).is_err());
        assert!(DiscreteTf::new(vec![1.0, 0.0, 0.0], vec![1.0, 0.5], 0.01).is_err());
    }
}
