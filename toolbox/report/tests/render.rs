//! The renderers against the document model: determinism, anchors and links, marks carried as
//! classes and text, SVG figures inlined as well-formed XML with titles, bad documents refused.

use idtool_report::{Block, Cell, Column, Document, Figure, Mark, Page, ReportError, Section, Sheet, Table, Tile};

const SVG: &str = r##"<?xml version="1.0"?>
<svg width="200" height="100" viewBox="0 0 200 100" xmlns="http://www.w3.org/2000/svg"><rect x="0" y="0" width="200" height="100" fill="#fff"/><text x="10" y="90">ω [rad/s]</text></svg>"##;

fn sample() -> Document {
    let params = Table::new(vec![Column::new("parameter"), Column::with_unit("value", "1/s"), Column::with_unit("CR bound", "%")])
        .caption("Parameters & bounds")
        .row(vec![Cell::text("Z_w"), Cell::number(-0.3292, 4), Cell::judged(Some(4.25), 2, |v| if v <= 20.0 { Mark::Meets } else { Mark::Breach })])
        .row(vec![Cell::text("M_u").link("chart-a"), Cell::number(0.5, 4), Cell::judged(Some(31.0), 2, |v| if v <= 20.0 { Mark::Meets } else { Mark::Breach })])
        .note("CIFER guideline: CR ≤ 20 %");
    let sheet = Sheet {
        caption: Some("summary".into()),
        tiles: vec![Tile { figure: Figure::svg("tile-a", "spec A", SVG), label: "A roll".into(), mark: Mark::Level(2), link: Some("chart-a".into()) }],
    };
    Document::new("Report <test>")
        .subtitle("sub")
        .provenance("command", "idtool report run")
        .page(Page::new("ident", "Identification").intro("intro").section(Section::new("params", "Parameters").block(Block::Table(params))))
        .page(Page::new("hq", "Handling qualities").section(Section::new("sheet", "Sheet").block(Block::Sheet(sheet))).section(
            Section::new("charts", "Charts").block(Block::Figure(Figure::svg("chart-a", "spec A large", SVG))).block(Block::Warnings(vec!["w".into()])),
        ))
}

#[test]
fn same_document_gives_the_same_bytes() {
    let d = sample();
    assert_eq!(d.to_html().unwrap(), sample().to_html().unwrap());
    assert_eq!(d.to_markdown().unwrap(), sample().to_markdown().unwrap());
}

#[test]
fn html_has_navigation_marks_and_escaped_text() {
    let h = sample().to_html().unwrap();
    assert!(h.starts_with("<!doctype html>"));
    assert!(h.contains("<nav class=\"pages\"><a href=\"#ident\">Identification</a><a href=\"#hq\">Handling qualities</a></nav>"));
    assert!(h.contains("<title>Report &lt;test&gt;</title>"));
    assert!(h.contains("<td class=\"ok\" title=\"meets guideline\">4.25<span class=\"tag\""));
    assert!(h.contains("<td class=\"breach\" title=\"breach\">31.00"));
    assert!(h.contains("<span class=\"unit\">[1/s]</span>"));
    assert!(h.contains("<a class=\"tile l2\" href=\"#chart-a\">"));
    assert!(!h.contains("<?xml"), "XML declarations must not be inside HTML");
    // No resource is fetched: no script, no external stylesheet, no src other than data.
    assert!(!h.contains("<script") && !h.contains("<link") && !h.contains("src=\"http"));
}

#[test]
fn inline_svgs_are_well_formed_and_titled() {
    let h = sample().to_html().unwrap();
    let mut n = 0;
    let mut rest = h.as_str();
    while let Some(a) = rest.find("<svg") {
        let b = rest[a..].find("</svg>").unwrap() + a + 6;
        let doc = roxmltree::Document::parse(&rest[a..b]).expect("inline SVG parses as XML");
        let title = doc.root_element().children().find(|c| c.has_tag_name("title")).and_then(|t| t.text()).unwrap();
        assert!(title.starts_with("spec A"));
        assert_eq!(doc.root_element().attribute("role"), Some("img"));
        n += 1;
        rest = &rest[b..];
    }
    assert_eq!(n, 2);
}

#[test]
fn markdown_carries_tables_with_units_and_marks() {
    let m = sample().to_markdown().unwrap();
    assert!(m.contains("| parameter | value [1/s] | CR bound [%] |"), "{m}");
    assert!(m.contains("| Z_w | -0.3292 | 4.25 ✓ |"));
    assert!(m.contains("| [M_u](#chart-a) | 0.5000 | 31.00 ⚠ |"));
    assert!(m.contains("- A roll L2"));
    assert!(m.contains("*Figure: spec A large*"));
}

#[test]
fn broken_links_duplicate_anchors_bad_rows_and_non_svg_are_refused() {
    let mut d = sample();
    d.pages[1].sections[1].blocks[0] = Block::Figure(Figure::svg("chart-b", "x", SVG));
    assert_eq!(d.to_html(), Err(ReportError::BrokenLink { target: "chart-a".into(), place: "table 'Parameters & bounds'".into() }));
    let mut d = sample();
    d.pages[1].id = "ident".into();
    assert_eq!(d.to_html(), Err(ReportError::DuplicateAnchor { id: "ident".into() }));
    let mut d = sample();
    d.pages[0].id = "a b".into();
    assert!(matches!(d.to_markdown(), Err(ReportError::BadAnchor { .. })));
    let mut d = sample();
    if let Block::Table(t) = &mut d.pages[0].sections[0].blocks[0] {
        t.rows[0].pop();
    }
    assert!(matches!(d.to_html(), Err(ReportError::RowWidth { row: 0, expected: 3, found: 2, .. })));
    let mut d = sample();
    d.pages[1].sections[1].blocks[0] = Block::Figure(Figure::svg("chart-a", "x", "<png>"));
    assert!(matches!(d.to_html(), Err(ReportError::NotSvg { .. })));
}

#[test]
fn cells_format_missing_and_non_finite_values_as_a_dash() {
    assert_eq!(Cell::number(f64::NAN, 2).text, "—");
    assert_eq!(Cell::maybe(None, 2).text, "—");
    let c = Cell::judged(Some(f64::INFINITY), 2, |_| Mark::Breach);
    assert_eq!((c.text.as_str(), c.mark), ("—", Mark::None));
    assert_eq!(Cell::number(1.23456, 3).text, "1.235");
}
