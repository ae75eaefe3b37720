//! The HTML renderer: one file, its style sheet inline, every SVG inline, no script and no
//! network access, so the report opens from disk anywhere and prints as an engineering report
//! (navigation hidden, each page on a new sheet, marks kept as text as well as colour so a
//! black-and-white print still says which cell breaches its guideline).

use crate::document::{Block, Cell, Document, Figure, FigureContent, Mark, Page, Section, Sheet, Table};
use std::fmt::Write as _;

/// `s` escaped for HTML text and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

const STYLE: &str = r#"
:root { --ink: #1d2330; --muted: #5b6475; --rule: #c9ced8; --head: #eef1f5; --nav: #1f2a3c;
        --ok: #dff0df; --ok-ink: #1e6b2a; --l2: #fff3c4; --l2-ink: #7a5b00; --l3: #f8d7d3; --l3-ink: #9b1c12; }
* { box-sizing: border-box; }
body { margin: 0; font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; color: var(--ink); line-height: 1.45; background: #fafbfc; }
header.doc { background: #fff; border-bottom: 3px solid var(--nav); padding: 1.2em 2em 0.8em; }
header.doc h1 { margin: 0 0 0.15em; font-size: 1.55em; letter-spacing: 0.01em; }
header.doc .subtitle { color: var(--muted); margin: 0 0 0.6em; }
table.provenance { border: none; margin: 0.3em 0; font-size: 0.82em; }
table.provenance th, table.provenance td { border: none; background: none; padding: 0.05em 0.8em 0.05em 0; text-align: left; font-weight: normal; }
table.provenance th { color: var(--muted); }
.key { font-size: 0.8em; color: var(--muted); margin-top: 0.4em; }
.key span.mark { margin-right: 0.9em; }
nav.pages { position: sticky; top: 0; z-index: 10; background: var(--nav); padding: 0 2em; display: flex; flex-wrap: wrap; }
nav.pages a { color: #e8edf5; text-decoration: none; padding: 0.6em 1em; font-size: 0.92em; border-bottom: 3px solid transparent; }
nav.pages a:hover { background: #2d3b53; border-bottom-color: #8fb3ff; }
main { max-width: 1180px; margin: 0 auto; padding: 0 2em 3em; }
section.page { background: #fff; border: 1px solid #e3e6eb; margin: 1.5em 0; padding: 0.4em 1.8em 1.4em; scroll-margin-top: 3em; }
section.page > h2 { font-size: 1.35em; border-bottom: 2px solid var(--nav); padding-bottom: 0.25em; margin: 0.7em 0 0.5em; }
section.section { scroll-margin-top: 3em; }
section.section > h3 { font-size: 1.08em; margin: 1.4em 0 0.4em; color: #24324a; }
p { margin: 0.4em 0 0.6em; }
p.note { color: var(--muted); font-size: 0.86em; }
figure { margin: 0.8em 0 1.2em; scroll-margin-top: 3em; break-inside: avoid; }
figure svg, figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e6e8ec; background: #fff; }
figure.large svg, figure.large img { width: 860px; }
figcaption { font-size: 0.86em; color: var(--muted); margin-top: 0.3em; }
figcaption b { color: var(--ink); }
table.data { border-collapse: collapse; margin: 0.5em 0 0.3em; font-size: 0.86em; font-variant-numeric: tabular-nums; }
table.data caption { caption-side: top; text-align: left; font-weight: bold; padding-bottom: 0.3em; font-size: 1.02em; }
table.data th, table.data td { border: 1px solid var(--rule); padding: 0.22em 0.6em; text-align: right; vertical-align: top; }
table.data th { background: var(--head); font-weight: 600; }
table.data th .unit { display: block; font-weight: normal; color: var(--muted); font-size: 0.88em; }
table.data td.text, table.data th.text { text-align: left; }
td.ok { background: var(--ok); } td.breach, td.l3 { background: var(--l3); } td.l2 { background: var(--l2); }
span.tag { font-size: 0.78em; margin-left: 0.35em; font-weight: 600; }
td.ok span.tag, .mark.ok { color: var(--ok-ink); } td.l2 span.tag, .mark.l2 { color: var(--l2-ink); }
td.breach span.tag, td.l3 span.tag, .mark.breach, .mark.l3 { color: var(--l3-ink); }
a { color: #1f4fa8; }
ul.warnings { background: var(--l2); border-left: 4px solid #d9a400; padding: 0.5em 0.8em 0.5em 2em; font-size: 0.9em; }
div.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(520px, 1fr)); gap: 14px 18px; margin: 0.6em 0 1.2em; }
div.gallery figure { margin: 0; } div.gallery figure svg { width: 100%; }
div.sheet { display: grid; grid-template-columns: repeat(auto-fill, minmax(205px, 1fr)); gap: 10px; margin: 0.6em 0 1.2em; }
div.sheet a.tile { display: block; text-decoration: none; color: var(--ink); border: 1px solid var(--rule); border-top: 5px solid var(--rule); background: #fff; padding: 3px; }
div.sheet a.tile.ok { border-top-color: #3f9b4f; } div.sheet a.tile.l2 { border-top-color: #e0b400; } div.sheet a.tile.l3, div.sheet a.tile.breach { border-top-color: #c8372b; }
div.sheet figure { margin: 0; } div.sheet figure svg { width: 100%; border: none; }
div.sheet .label { font-size: 0.76em; padding: 0.15em 0.2em; display: flex; justify-content: space-between; gap: 0.4em; }
@media print {
  body { background: #fff; font-size: 10pt; }
  nav.pages { display: none; }
  main { max-width: none; padding: 0; }
  section.page { border: none; margin: 0; padding: 0; break-before: page; }
  section.page:first-of-type { break-before: auto; }
  table.data, figure, div.sheet a.tile { break-inside: avoid; }
  figure.large svg, figure.large img { width: 100%; }
  div.sheet { grid-template-columns: repeat(4, 1fr); }
  div.gallery { grid-template-columns: repeat(2, 1fr); }
  * { -webkit-print-color-adjust: exact; print-color-adjust: exact; }
  a { color: inherit; text-decoration: none; }
}
"#;

fn mark_span(m: Mark) -> String {
    if m == Mark::None { String::new() } else { format!("<span class=\"tag\" title=\"{}\">{}</span>", esc(&m.label()), esc(&m.tag())) }
}

fn cell(h: &mut String, c: &Cell) {
    let mut classes = Vec::new();
    if c.is_text {
        classes.push("text");
    }
    if c.mark != Mark::None {
        classes.push(c.mark.class());
    }
    let class = if classes.is_empty() { String::new() } else { format!(" class=\"{}\"", classes.join(" ")) };
    let title = if c.mark == Mark::None { String::new() } else { format!(" title=\"{}\"", esc(&c.mark.label())) };
    let text = match &c.link {
        Some(l) => format!("<a href=\"#{}\">{}</a>", esc(l), esc(&c.text)),
        None => esc(&c.text),
    };
    let _ = write!(h, "<td{class}{title}>{text}{}</td>", mark_span(c.mark));
}

fn table(h: &mut String, t: &Table) {
    h.push_str("<table class=\"data\">");
    if let Some(c) = &t.caption {
        let _ = write!(h, "<caption>{}</caption>", esc(c));
    }
    h.push_str("<thead><tr>");
    for (k, col) in t.columns.iter().enumerate() {
        // A column of text reads left-aligned, its header too.
        let text_column = !t.rows.is_empty() && t.rows.iter().all(|r| r.get(k).is_none_or(|c| c.is_text && c.mark == Mark::None));
        let class = if text_column { " class=\"text\"" } else { "" };
        let unit = col.unit.as_ref().map(|u| format!("<span class=\"unit\">[{}]</span>", esc(u))).unwrap_or_default();
        let _ = write!(h, "<th{class}>{}{unit}</th>", esc(&col.name));
    }
    h.push_str("</tr></thead><tbody>");
    for r in &t.rows {
        h.push_str("<tr>");
        for c in r {
            cell(h, c);
        }
        h.push_str("</tr>");
    }
    h.push_str("</tbody></table>");
    if let Some(n) = &t.note {
        let _ = write!(h, "<p class=\"note\">{}</p>", esc(n));
    }
}

fn picture(f: &Figure) -> String {
    match &f.content {
        FigureContent::Svg(s) => crate::svg::inline(s, &f.caption),
        FigureContent::File(p) => format!("<img src=\"{}\" alt=\"{}\">", esc(p), esc(&f.caption)),
    }
}

fn figure(h: &mut String, f: &Figure) {
    let _ = write!(h, "<figure class=\"large\" id=\"{}\">{}<figcaption>{}</figcaption></figure>", esc(&f.id), picture(f), esc(&f.caption));
}

fn sheet(h: &mut String, s: &Sheet) {
    if let Some(c) = &s.caption {
        let _ = write!(h, "<p class=\"note\">{}</p>", esc(c));
    }
    h.push_str("<div class=\"sheet\">");
    for t in &s.tiles {
        let class = t.mark.class();
        let href = t.link.as_ref().map(|l| format!(" href=\"#{}\"", esc(l))).unwrap_or_default();
        let _ = write!(
            h,
            "<a class=\"tile {class}\"{href}><figure id=\"{}\">{}</figure><div class=\"label\"><span>{}</span><span class=\"mark {class}\">{}</span></div></a>",
            esc(&t.figure.id),
            picture(&t.figure),
            esc(&t.label),
            esc(&t.mark.tag())
        );
    }
    h.push_str("</div>");
}

fn section(h: &mut String, s: &Section) {
    let _ = write!(h, "<section class=\"section\" id=\"{}\"><h3>{}</h3>", esc(&s.id), esc(&s.title));
    for b in &s.blocks {
        match b {
            Block::Text(t) => {
                let _ = write!(h, "<p>{}</p>", esc(t));
            }
            Block::Note(t) => {
                let _ = write!(h, "<p class=\"note\">{}</p>", esc(t));
            }
            Block::List(items) | Block::Warnings(items) => {
                let class = if matches!(b, Block::Warnings(_)) { " class=\"warnings\"" } else { "" };
                let _ = write!(h, "<ul{class}>");
                for i in items {
                    let _ = write!(h, "<li>{}</li>", esc(i));
                }
                h.push_str("</ul>");
            }
            Block::Table(t) => table(h, t),
            Block::Figure(f) => figure(h, f),
            Block::Sheet(sh) => sheet(h, sh),
            Block::Gallery(figs) => {
                h.push_str("<div class=\"gallery\">");
                for f in figs {
                    let _ = write!(h, "<figure id=\"{}\">{}<figcaption>{}</figcaption></figure>", esc(&f.id), picture(f), esc(&f.caption));
                }
                h.push_str("</div>");
            }
        }
    }
    h.push_str("</section>\n");
}

fn page(h: &mut String, p: &Page) {
    let _ = write!(h, "<section class=\"page\" id=\"{}\"><h2>{}</h2>", esc(&p.id), esc(&p.title));
    if let Some(i) = &p.intro {
        let _ = write!(h, "<p>{}</p>", esc(i));
    }
    for s in &p.sections {
        section(h, s);
    }
    h.push_str("</section>\n");
}

pub(crate) fn render(d: &Document) -> String {
    let mut h = String::with_capacity(1 << 20);
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>{}</title>\n<style>{STYLE}</style></head>\n<body>\n<header class=\"doc\"><h1>{}</h1>",
        esc(&d.title),
        esc(&d.title)
    );
    if let Some(s) = &d.subtitle {
        let _ = write!(h, "<p class=\"subtitle\">{}</p>", esc(s));
    }
    if !d.provenance.is_empty() {
        h.push_str("<table class=\"provenance\">");
        for (k, v) in &d.provenance {
            let _ = write!(h, "<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
        }
        h.push_str("</table>");
    }
    h.push_str("<div class=\"key\">Marks: ");
    for m in [Mark::Meets, Mark::Breach, Mark::Level(1), Mark::Level(2), Mark::Level(3)] {
        let _ = write!(h, "<span class=\"mark {}\">{} {}</span>", m.class(), esc(&m.tag()), esc(&m.label()));
    }
    h.push_str("</div></header>\n<nav class=\"pages\">");
    for p in &d.pages {
        let _ = write!(h, "<a href=\"#{}\">{}</a>", esc(&p.id), esc(&p.title));
    }
    h.push_str("</nav>\n<main>\n");
    for p in &d.pages {
        page(&mut h, p);
    }
    h.push_str("</main>\n</body></html>\n");
    h
}
