//! The CSV log writer: a [`TimeSeries`] as text with a `# units:` comment line, a header row and
//! one row per sample, numbers printed so that they parse back to the same `f64`.
//!
//! ```text
//! # units: t=s, u=m/s, theta1s=rad
//! t,u,theta1s
//! 0,0.5,1.2e-7
//! ```
//!
//! The binary writes the returned text with `write_atomic`; reading CSV logs is `idtool-logs`'
//! job.

use idtool_signal::TimeSeries;
use std::fmt::Write as _;

/// Shortest text that parses back to exactly `v` (Rust's float formatting is round-trip exact),
/// in positional notation for 1e-5 ≤ |v| < 1e15 and exponent notation outside.
pub fn format_number(v: f64, out: &mut String) {
    let a = v.abs();
    if v == 0.0 || (1e-5..1e15).contains(&a) || !v.is_finite() {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

/// Quotes a CSV field when it contains a separator, a quote or a line break (RFC 4180).
fn field(s: &str, out: &mut String) {
    if s.contains([',', '"', '\n', '\r']) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// The CSV text of `series`: `# units: t=s, name=unit, ...`, the header `t,name,...`, then one row
/// per sample. Channels with an empty unit are written `name=`.
pub fn to_csv(series: &TimeSeries) -> String {
    let ncol = series.channels.len() + 1;
    let mut out = String::with_capacity(64 + series.len() * ncol * 14);
    out.push_str("# units: t=s");
    for c in &series.channels {
        out.push_str(", ");
        out.push_str(&c.name.replace([',', '='], "_"));
        out.push('=');
        out.push_str(&c.unit.replace(',', "_"));
    }
    out.push('\n');
    out.push('t');
    for c in &series.channels {
        out.push(',');
        field(&c.name, &mut out);
    }
    out.push('\n');
    for (k, &t) in series.time.iter().enumerate() {
        format_number(t, &mut out);
        for c in &series.channels {
            out.push(',');
            format_number(c.data[k], &mut out);
        }
        out.push('\n');
    }
    out
}

/// Writes [`to_csv`] of `series` to `w`.
pub fn write_csv<W: std::io::Write>(series: &TimeSeries, mut w: W) -> std::io::Result<()> {
    w.write_all(to_csv(series).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        let values = [0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, -2.5e-7, 6.02214076e23, 1e-300, f64::MAX, f64::MIN_POSITIVE, 71.35, 123456789.12345679];
        for v in values {
            let mut s = String::new();
            format_number(v, &mut s);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} printed as {s}");
        }
    }

    #[test]
    fn csv_has_units_line_header_and_rows() {
        let mut ts = TimeSeries::new(vec![0.0, 0.01]);
        ts.push("p", "rad/s", vec![0.5, -1e-9]).unwrap();
        ts.push("a,b", "", vec![1.0, 2.0]).unwrap();
        let csv = to_csv(&ts);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "# units: t=s, p=rad/s, a_b=");
        assert_eq!(lines[1], "t,p,\"a,b\"");
        assert_eq!(lines[2], "0,0.5,1");
        assert_eq!(lines[3], "0.01,-1e-9,2");
        assert_eq!(lines.len(), 4);
    }
}
