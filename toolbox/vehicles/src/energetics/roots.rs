//! One-dimensional solvers of the energetics chain: Brent's bracketing root finder (idtool-lti's,
//! with this chain's status; for the CFMV angle of attack, the mass factor, and the reference the
//! inflow Newton is tested against) and the golden-section minimiser of (2.42) (the
//! dissertation's choice, ref. [38]).

use super::Status;

/// A root of a scalar function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The root.
    pub x: f64,
    /// The function value there.
    pub fx: f64,
    /// Function evaluations spent (the two bracket ends excluded).
    pub evaluations: usize,
    /// How the search ended.
    pub status: Status,
}

/// Brent's method on a bracket `[a, b]` with known end values `fa`, `fb` of opposite signs (or one
/// zero), `tol` absolute on `x` ([`idtool_lti::search::brent`]). Returns `None` when the ends do
/// not bracket a root.
pub fn brent(f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, tol: f64, max_iter: usize) -> Option<Root> {
    use idtool_lti::search::RootOutcome;
    idtool_lti::search::brent(f, a, b, fa, fb, tol, max_iter).map(|r| Root {
        x: r.x,
        fx: r.fx,
        evaluations: r.evaluations,
        status: match r.outcome {
            RootOutcome::Converged => Status::Converged,
            RootOutcome::MaxIterations => Status::MaxIterations,
            RootOutcome::NonFinite => Status::NumericalError,
        },
    })
}

/// A minimum of a scalar function on an interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Minimum {
    /// The minimiser.
    pub x: f64,
    /// The function value there.
    pub fx: f64,
    /// Function evaluations spent.
    pub evaluations: usize,
    /// How the search ended.
    pub status: Status,
}

/// Golden-section search for the minimum of a unimodal `f` on `[a, b]`, down to an interval of
/// width `tol`. A non-finite value counts as +∞ (an infeasible point is never the minimum).
pub fn golden_section(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, tol: f64, max_iter: usize) -> Minimum {
    const INV_PHI: f64 = 0.618_033_988_749_894_8; // (√5 − 1)/2
    let mut g = |x: f64| {
        let y = f(x);
        if y.is_finite() { y } else { f64::INFINITY }
    };
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x1 = b - INV_PHI * (b - a);
    let mut x2 = a + INV_PHI * (b - a);
    let (mut f1, mut f2) = (g(x1), g(x2));
    let mut evaluations = 2;
    let mut status = Status::MaxIterations;
    while evaluations < max_iter {
        if b - a <= tol {
            status = Status::Converged;
            break;
        }
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - INV_PHI * (b - a);
            f1 = g(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (b - a);
            f2 = g(x2);
        }
        evaluations += 1;
    }
    if b - a <= tol {
        status = Status::Converged;
    }
    let (x, fx) = if f1 <= f2 { (x1, f1) } else { (x2, f2) };
    Minimum { x, fx, evaluations, status: if fx.is_finite() { status } else { Status::NumericalError } }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_the_cube_root_of_two() {
        let r = brent(|x| x * x * x - 2.0, 0.0, 2.0, -2.0, 6.0, 1e-14, 100).unwrap();
        assert_eq!(r.status, Status::Converged);
        assert!((r.x - 2f64.cbrt()).abs() < 1e-13, "{}", r.x);
    }

    #[test]
    fn brent_refuses_a_non_bracket() {
        assert!(brent(|x| x * x + 1.0, -1.0, 1.0, 2.0, 2.0, 1e-12, 50).is_none());
    }

    #[test]
    fn golden_section_finds_the_minimum_of_a_parabola() {
        let m = golden_section(|x| (x - 0.3).powi(2) + 1.0, 0.0, 1.0, 1e-8, 200);
        assert_eq!(m.status, Status::Converged);
        assert!((m.x - 0.3).abs() < 1e-8);
        // ln(1e8)/ln(φ) ≈ 38 reductions.
        assert!(m.evaluations <= 42, "{}", m.evaluations);
    }
}
