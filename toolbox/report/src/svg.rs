//! Preparing an SVG document for inline use: the XML declaration and doctype dropped (they are
//! not allowed inside HTML), a `<title>` (the figure's caption) and `role="img"` added when the
//! figure has none, so that a screen reader and a browser's tooltip name every figure. The
//! drawing itself is not touched: its `viewBox` lets the style sheet scale it to the column.

use crate::document::{Figure, FigureContent};
use crate::error::ReportError;

/// The `<svg …>…</svg>` part of `text`, or what was found instead.
fn body(text: &str) -> Result<&str, String> {
    let start = text.find("<svg").ok_or_else(|| "found no <svg element".to_string())?;
    let head = text[..start].trim();
    if !(head.is_empty() || head.starts_with("<?xml") || head.starts_with("<!")) {
        return Err(format!("found text before <svg: '{}'", head.chars().take(40).collect::<String>()));
    }
    let end = text.rfind("</svg>").ok_or_else(|| "found no closing </svg>".to_string())?;
    Ok(&text[start..end + "</svg>".len()])
}

pub(crate) fn check_figure(f: &Figure) -> Result<(), ReportError> {
    if let FigureContent::Svg(text) = &f.content {
        body(text).map_err(|found| ReportError::NotSvg { id: f.id.clone(), found })?;
    }
    Ok(())
}

/// The figure's SVG ready to sit inside HTML (checked by `Document::validate` beforehand).
pub(crate) fn inline(text: &str, caption: &str) -> String {
    let svg = body(text).unwrap_or(text);
    let open_end = svg.find('>').unwrap_or(svg.len() - 1);
    let (open, rest) = svg.split_at(open_end);
    let mut out = String::with_capacity(svg.len() + caption.len() + 64);
    out.push_str(open);
    if !open.contains("role=") {
        out.push_str(" role=\"img\"");
    }
    // `open` ends just before '>' (or '/>' is impossible for a drawing with content).
    out.push('>');
    let rest = &rest[1..];
    if !rest.trim_start().starts_with("<title") {
        out.push_str("<title>");
        out.push_str(&crate::html::esc(caption));
        out.push_str("</title>");
    }
    out.push_str(rest);
    out
}
