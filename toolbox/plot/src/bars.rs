//! Bar charts: one bar per named quantity (motor and battery mass per configuration), drawn as
//! plain SVG with the value printed on each bar.

use crate::error::PlotError;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A vertical bar chart of `bars` (label, value ≥ 0) with the y-axis label `ylabel`. Returns the
/// SVG text.
pub fn bar_svg(title: &str, ylabel: &str, bars: &[(String, f64)]) -> Result<String, PlotError> {
    if bars.is_empty() {
        return Err(PlotError::Empty { what: "bar list".into() });
    }
    let top = bars.iter().map(|(_, v)| if v.is_finite() { v.max(0.0) } else { 0.0 }).fold(0.0, f64::max);
    let top = if top > 0.0 { top * 1.15 } else { 1.0 };
    let (w, h, left, bottom, head) = (160.0 * bars.len() as f64 + 120.0, 420.0, 80.0, 70.0, 50.0);
    let plot_h = h - bottom - head;
    let slot = (w - left - 40.0) / bars.len() as f64;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    s.push_str(&format!("<text x=\"{}\" y=\"28\" font-size=\"16\" text-anchor=\"middle\">{}</text>\n", w / 2.0, escape(title)));
    s.push_str(&format!(
        "<text x=\"20\" y=\"{}\" font-size=\"13\" text-anchor=\"middle\" transform=\"rotate(-90 20 {})\">{}</text>\n",
        head + plot_h / 2.0,
        head + plot_h / 2.0,
        escape(ylabel)
    ));
    let y_of = |v: f64| head + plot_h * (1.0 - v / top);
    for k in 0..=5 {
        let v = top * k as f64 / 5.0;
        let y = y_of(v);
        s.push_str(&format!("<line x1=\"{left}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\n", w - 40.0));
        s.push_str(&format!("<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{v:.1}</text>\n", left - 6.0, y + 4.0));
    }
    let colours = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
    for (k, (label, v)) in bars.iter().enumerate() {
        let v = if v.is_finite() { v.max(0.0) } else { 0.0 };
        let x = left + slot * k as f64 + slot * 0.15;
        let y = y_of(v);
        s.push_str(&format!(
            "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{}\"/>\n",
            slot * 0.7,
            head + plot_h - y,
            colours[k % colours.len()]
        ));
        s.push_str(&format!("<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{v:.1}</text>\n", x + slot * 0.35, y - 5.0));
        s.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\n",
            x + slot * 0.35,
            head + plot_h + 20.0,
            escape(label)
        ));
    }
    s.push_str(&format!("<line x1=\"{left}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"black\"/>\n", head + plot_h, w - 40.0, head + plot_h));
    s.push_str("</svg>\n");
    Ok(s)
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_bar_per_value_scaled_to_the_largest() {
        let svg = super::bar_svg("m", "kg", &[("a".into(), 10.0), ("b<".into(), 20.0)]).unwrap();
        assert_eq!(svg.matches("<rect x=").count(), 2);
        assert!(svg.contains("b&lt;") && svg.contains(">20.0<"));
        assert!(super::bar_svg("m", "kg", &[]).is_err());
    }
}
