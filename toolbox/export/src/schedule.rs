//! Gain schedules: designs tuned at several operating points become breakpoint tables with
//! declared interpolation (piecewise linear) and clamping (end values hold outside), and the
//! points between breakpoints at which the schedule is graded (the midpoints and a finer grid).

use crate::error::{ExportError, input};

/// A schedule: breakpoints and one value table per named gain.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Breakpoints, strictly increasing.
    pub points: Vec<f64>,
    /// (gain name, value at every breakpoint).
    pub tables: Vec<(String, Vec<f64>)>,
}

impl Schedule {
    /// A schedule from (breakpoint, named values) pairs: every point must name the same gains.
    pub fn new(mut designs: Vec<(f64, Vec<(String, f64)>)>) -> Result<Self, ExportError> {
        if designs.is_empty() {
            return Err(input("schedule", "expected at least one operating point"));
        }
        designs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in designs.windows(2) {
            if w[1].0 <= w[0].0 || w[1].0.is_nan() {
                return Err(input("schedule", format!("breakpoints must differ: {} appears twice", w[0].0)));
            }
        }
        let names: Vec<String> = designs[0].1.iter().map(|(n, _)| n.clone()).collect();
        let mut tables: Vec<(String, Vec<f64>)> = names.iter().map(|n| (n.clone(), Vec::new())).collect();
        for (x, values) in &designs {
            if values.len() != names.len() || values.iter().zip(&names).any(|((a, _), b)| a != b) {
                return Err(input(format!("schedule at {x}"), "every operating point must hold the same gains (the same controller)"));
            }
            for (t, (_, v)) in tables.iter_mut().zip(values) {
                t.1.push(*v);
            }
        }
        Ok(Self { points: designs.iter().map(|d| d.0).collect(), tables })
    }

    /// The gains at `x`: linear between breakpoints, clamped to the end values outside.
    pub fn at(&self, x: f64) -> Vec<(String, f64)> {
        let p = &self.points;
        let (k, f) = if x <= p[0] || p.len() == 1 {
            (0, 0.0)
        } else if x >= p[p.len() - 1] {
            (p.len() - 2, 1.0)
        } else {
            let k = p.windows(2).position(|w| x >= w[0] && x <= w[1]).expect("inside");
            (k, (x - p[k]) / (p[k + 1] - p[k]))
        };
        self.tables
            .iter()
            .map(|(n, t)| {
                let v = if t.len() == 1 { t[0] } else { t[k] + f * (t[(k + 1).min(t.len() - 1)] - t[k]) };
                (n.clone(), v)
            })
            .collect()
    }

    /// Where the schedule is graded: every breakpoint, every midpoint, and `fine` evenly spaced
    /// points inside each interval (sorted, without repeats).
    pub fn grading_points(&self, fine: usize) -> Vec<f64> {
        let mut out = self.points.clone();
        for w in self.points.windows(2) {
            for j in 1..=fine + 1 {
                out.push(w[0] + (w[1] - w[0]) * j as f64 / (fine + 2) as f64);
            }
            out.push(0.5 * (w[0] + w[1]));
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_between_and_clamped_outside() {
        let s = Schedule::new(vec![(10.0, vec![("k".into(), 3.0)]), (0.0, vec![("k".into(), 1.0)]), (20.0, vec![("k".into(), 2.0)])]).unwrap();
        assert_eq!(s.points, vec![0.0, 10.0, 20.0]);
        assert_eq!(s.at(5.0)[0].1, 2.0);
        assert_eq!(s.at(15.0)[0].1, 2.5);
        assert_eq!(s.at(-3.0)[0].1, 1.0);
        assert_eq!(s.at(99.0)[0].1, 2.0);
        assert_eq!(s.grading_points(1), vec![0.0, 10.0 / 3.0, 5.0, 20.0 / 3.0, 10.0, 40.0 / 3.0, 15.0, 50.0 / 3.0, 20.0]);
        assert!(Schedule::new(vec![(0.0, vec![("k".into(), 1.0)]), (1.0, vec![("j".into(), 1.0)])]).is_err());
    }
}
