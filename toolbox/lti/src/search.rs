//! One-dimensional root finding and minimisation on a frequency axis, in the variable x = ln ω:
//! bracketing on a grid, then Brent's method (Brent 1973, ch. 4 and 5; the algorithms of
//! `scipy.optimize.brentq` and `fminbound`). Crossings are therefore located to the solver
//! tolerance, never snapped to a grid point. Used by [`crate::margins`] and [`crate::hq`].

/// Relative tolerance on ω of every located crossing and extremum (well inside the 1e-6 asked of
/// the measures).
pub const OMEGA_RTOL: f64 = 1e-10;

/// How a [`brent`] search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RootOutcome {
    /// The bracket shrank below the tolerance (or an exact zero was hit).
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The function returned a non-finite value inside the bracket.
    NonFinite,
}

/// A root of a scalar function found by [`brent`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    /// The root.
    pub x: f64,
    /// The function value there.
    pub fx: f64,
    /// Function evaluations spent (the two bracket ends excluded).
    pub evaluations: usize,
    /// How the search ended.
    pub outcome: RootOutcome,
}

/// Brent's method (van Wijngaarden–Dekker–Brent; Numerical Recipes `zbrent`, scipy `brentq`) on a
/// bracket `[a, b]` with known end values `fa`, `fb` of opposite signs (or one zero). `tol` is
/// absolute on `x`. Returns `None` when the ends do not bracket a root.
pub fn brent(mut f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, tol: f64, max_iter: usize) -> Option<Root> {
    if fa == 0.0 {
        return Some(Root { x: a, fx: fa, evaluations: 0, outcome: RootOutcome::Converged });
    }
    if fb == 0.0 {
        return Some(Root { x: b, fx: fb, evaluations: 0, outcome: RootOutcome::Converged });
    }
    if !(fa.is_finite() && fb.is_finite()) || fa.signum() == fb.signum() {
        return None;
    }
    let (mut a, mut b, mut c) = (a, b, b);
    let (mut fa, mut fb, mut fc) = (fa, fb, fb);
    let (mut d, mut e) = (b - a, b - a);
    for it in 1..=max_iter {
        if fb.signum() == fc.signum() {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Some(Root { x: b, fx: fb, evaluations: it - 1, outcome: RootOutcome::Converged });
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or secant when only two points are distinct.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        if !fb.is_finite() {
            return Some(Root { x: b, fx: fb, evaluations: it, outcome: RootOutcome::NonFinite });
        }
    }
    Some(Root { x: b, fx: fb, evaluations: max_iter, outcome: RootOutcome::MaxIterations })
}

/// A root of g(ln ω) = 0 in [a, b] (rad/s) where g changes sign, by [`brent`] in ln ω to
/// [`OMEGA_RTOL`]. Without a sign change, the end where |g| is smaller.
pub fn brent_root(g: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (fa, fb) = (g(a), g(b));
    match brent(|x| g(x.exp()), a.ln(), b.ln(), fa, fb, OMEGA_RTOL, 200) {
        Some(root) => root.x.exp(),
        None if fa.abs() <= fb.abs() => a,
        None => b,
    }
}

/// Direction of a crossing of a level: the function rises through it or falls through it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Increasing with frequency through the level.
    Rising,
    /// Decreasing with frequency through the level.
    Falling,
}

/// Every crossing of g(ω) = 0 bracketed by the grid (sign changes between neighbours, or exact
/// zeros at grid points), in increasing frequency, each refined by Brent's method.
pub fn zero_crossings(g: impl Fn(f64) -> f64, grid: &[f64]) -> Vec<(f64, Direction)> {
    let vals: Vec<f64> = grid.iter().map(|w| g(*w)).collect();
    let mut out = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        let (va, vb) = (vals[i], vals[i + 1]);
        if !va.is_finite() || !vb.is_finite() {
            continue;
        }
        // A zero exactly at a grid point is counted once, at the interval it starts.
        if va == 0.0 {
            let prev = if i > 0 { vals[i - 1] } else { vb };
            if prev.is_finite() && prev != 0.0 && vb != 0.0 && prev.signum() != vb.signum() {
                out.push((grid[i], if vb > 0.0 { Direction::Rising } else { Direction::Falling }));
            }
            continue;
        }
        if vb == 0.0 || va.signum() == vb.signum() {
            continue;
        }
        let w = brent_root(&g, grid[i], grid[i + 1]);
        out.push((w, if vb > va { Direction::Rising } else { Direction::Falling }));
    }
    out
}

/// Every frequency where the continuous function φ(ω) crosses a value `offset + period·k` for some
/// integer k (e.g. the phase crossing −180° + k·360°), in increasing frequency. Several levels
/// crossed inside one grid interval are each located (φ is taken monotonic within an interval).
pub fn periodic_crossings(phi: impl Fn(f64) -> f64, grid: &[f64], offset: f64, period: f64) -> Vec<(f64, Direction)> {
    let vals: Vec<f64> = grid.iter().map(|w| (phi(*w) - offset) / period).collect();
    let mut out = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        let (va, vb) = (vals[i], vals[i + 1]);
        if !va.is_finite() || !vb.is_finite() || va == vb {
            continue;
        }
        let (lo, hi) = if va < vb { (va, vb) } else { (vb, va) };
        // Integers n with lo < n ≤ hi (a level hit exactly at the right end belongs here, not to
        // the next interval, whose strict left end excludes it).
        let mut n = lo.floor() + 1.0;
        let mut levels = Vec::new();
        while n <= hi {
            levels.push(n);
            n += 1.0;
        }
        if va > vb {
            levels.reverse();
        }
        for n in levels {
            let w = if n == vb { grid[i + 1] } else { brent_root(|w| (phi(w) - offset) / period - n, grid[i], grid[i + 1]) };
            out.push((w, if vb > va { Direction::Rising } else { Direction::Falling }));
        }
    }
    out
}

/// The global minimum of g over [grid₀, grid_last]: the smallest grid sample, refined by Brent's
/// minimiser (golden section with parabolic steps) over its two neighbouring intervals in ln ω.
/// Returns (ω, g(ω)).
pub fn minimize(g: impl Fn(f64) -> f64, grid: &[f64]) -> (f64, f64) {
    let vals: Vec<f64> = grid.iter().map(|w| g(*w)).collect();
    let (imin, _) = vals.iter().enumerate().filter(|(_, v)| v.is_finite()).min_by(|a, b| a.1.total_cmp(b.1)).unwrap_or((0, &f64::NAN));
    let lo = grid[imin.saturating_sub(1)];
    let hi = grid[(imin + 1).min(grid.len() - 1)];
    if lo == hi {
        return (grid[imin], vals[imin]);
    }
    let (w, v) = brent_min(&g, lo.ln(), hi.ln());
    if v <= vals[imin] { (w, v) } else { (grid[imin], vals[imin]) }
}

fn brent_min(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let f = |x: f64| g(x.exp());
    const CGOLD: f64 = 0.381_966_011_250_105;
    let mut x = a + CGOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x);
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let xm = 0.5 * (a + b);
        let tol1 = 0.5 * OMEGA_RTOL + 1e-3 * f64::EPSILON.sqrt() * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 { x + d } else { x + tol1.copysign(d) };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    (x.exp(), fx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_and_minimum_to_tolerance() {
        let w = brent_root(|w| w * w - 2.0, 0.5, 3.0);
        assert!((w - 2f64.sqrt()).abs() < 1e-12);
        let grid: Vec<f64> = (0..30).map(|i| 0.1 * 1.2f64.powi(i)).collect();
        let (w, v) = minimize(|w| (w.ln() - 0.7).powi(2) + 1.0, &grid);
        assert!((w.ln() - 0.7).abs() < 1e-7 && (v - 1.0).abs() < 1e-12);
        let c = periodic_crossings(|w| -w, &[0.5, 10.0], -180.0f64.to_radians(), 360.0f64.to_radians());
        assert_eq!(c.len(), 2);
        assert!((c[0].0 - std::f64::consts::PI).abs() < 1e-9);
        assert!((c[1].0 - 3.0 * std::f64::consts::PI).abs() < 1e-9);
    }
}
