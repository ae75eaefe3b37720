//! `Tf`: a SISO transfer function num(s)/den(s) · e^(−τs).

use crate::{Frd, LtiError};
use num_complex::Complex64;

/// SISO transfer function `num(s)/den(s) · e^(−delay_s·s)`, coefficients in descending powers of s.
///
/// Invariants (checked by [`Tf::new`]): finite coefficients, a nonzero denominator, leading zeros
/// stripped, numerator degree ≤ denominator degree (proper), `delay_s ≥ 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tf {
    num: Vec<f64>,
    den: Vec<f64>,
    delay_s: f64,
}

fn strip_leading_zeros(p: &[f64]) -> Vec<f64> {
    let first = p.iter().position(|c| *c != 0.0).unwrap_or(p.len());
    p[first..].to_vec()
}

fn check_finite(field: &str, p: &[f64]) -> Result<(), LtiError> {
    match p.iter().position(|c| !c.is_finite()) {
        Some(index) => Err(LtiError::NonFinite { field: field.into(), index }),
        None => Ok(()),
    }
}

/// Evaluates a polynomial (descending powers) at a complex point by Horner's rule.
pub fn polyval(p: &[f64], s: Complex64) -> Complex64 {
    p.iter().fold(Complex64::new(0.0, 0.0), |acc, c| acc * s + c)
}

impl Tf {
    /// A transfer function without delay. Fails on non-finite coefficients, a zero denominator or
    /// an improper ratio.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self, LtiError> {
        check_finite("num", &num)?;
        check_finite("den", &den)?;
        let den = strip_leading_zeros(&den);
        if den.is_empty() {
            return Err(LtiError::ZeroDenominator);
        }
        let mut num = strip_leading_zeros(&num);
        if num.is_empty() {
            num.push(0.0);
        }
        if num.len() > den.len() {
            return Err(LtiError::Improper { num_degree: num.len() - 1, den_degree: den.len() - 1 });
        }
        Ok(Self { num, den, delay_s: 0.0 })
    }

    /// The same transfer function with an input delay `delay_s` (s, ≥ 0, finite).
    pub fn with_delay(mut self, delay_s: f64) -> Result<Self, LtiError> {
        if !delay_s.is_finite() || delay_s < 0.0 {
            return Err(LtiError::Invalid(format!("delay_s: expected a finite value ≥ 0, found {delay_s}")));
        }
        self.delay_s = delay_s;
        Ok(self)
    }

    /// Numerator coefficients, descending powers of s.
    pub fn num(&self) -> &[f64] {
        &self.num
    }

    /// Denominator coefficients, descending powers of s.
    pub fn den(&self) -> &[f64] {
        &self.den
    }

    /// Input delay τ (s).
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    /// The value at an arbitrary complex `s`, delay included.
    pub fn eval_s(&self, s: Complex64) -> Complex64 {
        polyval(&self.num, s) / polyval(&self.den, s) * (-s * self.delay_s).exp()
    }

    /// The frequency response at `omega` (rad/s): `H(jω)`.
    pub fn eval(&self, omega: f64) -> Complex64 {
        self.eval_s(Complex64::new(0.0, omega))
    }

    /// The frequency response on a grid (rad/s), as an [`Frd`] without coherence.
    pub fn freqresp(&self, omega: &[f64]) -> Frd {
        Frd::new(omega.to_vec(), omega.iter().map(|w| self.eval(*w)).collect())
            .expect("a grid evaluated pointwise has matching lengths")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_lag_at_its_corner() {
        let g = Tf::new(vec![1.0], vec![1.0, 1.0]).unwrap();
        let h = g.eval(1.0);
        approx::assert_relative_eq!(h.norm(), 0.5f64.sqrt(), max_relative = 1e-12);
        approx::assert_relative_eq!(h.arg(), -std::f64::consts::FRAC_PI_4, max_relative = 1e-12);
    }

    #[test]
    fn rejects_bad_coefficients() {
        assert!(matches!(Tf::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0]), Err(LtiError::Improper { .. })));
        assert!(matches!(Tf::new(vec![f64::NAN], vec![1.0]), Err(LtiError::NonFinite { .. })));
        assert!(matches!(Tf::new(vec![1.0], vec![0.0, 0.0]), Err(LtiError::ZeroDenominator)));
    }
}
