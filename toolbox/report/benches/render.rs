//! Rendering a report the size of the demo's (four pages, 30 spec charts twice, 20 tables) to
//! HTML and Markdown; the whole `idtool report` command is timed in tests/bench_commands.sh.

use criterion::{Criterion, criterion_group, criterion_main};
use idtool_report::{Block, Cell, Column, Document, Figure, Mark, Page, Section, Sheet, Table, Tile};

fn svg(k: usize) -> String {
    let mut s = String::from("<svg width=\"820\" height=\"640\" viewBox=\"0 0 820 640\" xmlns=\"http://www.w3.org/2000/svg\">");
    for i in 0..2000 {
        s.push_str(&format!("<line x1=\"{i}\" y1=\"{k}\" x2=\"{}\" y2=\"40\" stroke=\"#000\"/>", i + 1));
    }
    s.push_str("</svg>");
    s
}

fn document() -> Document {
    let mut doc = Document::new("bench");
    for p in 0..4 {
        let mut page = Page::new(format!("p{p}"), format!("page {p}"));
        let tiles = (0..30)
            .map(|k| Tile {
                figure: Figure::svg(format!("t{p}-{k}"), "tile", svg(k)),
                label: format!("spec {k}"),
                mark: Mark::Level(1 + (k % 3) as u8),
                link: Some(format!("f{p}-{k}")),
            })
            .collect();
        let mut s = Section::new(format!("s{p}"), "sheet").block(Block::Sheet(Sheet { caption: None, tiles }));
        for k in 0..30 {
            s.push(Block::Figure(Figure::svg(format!("f{p}-{k}"), "chart", svg(k))));
        }
        for t in 0..5 {
            let mut table =
                Table::new(vec![Column::new("name"), Column::with_unit("value", "rad/s"), Column::with_unit("CR", "%")]).caption(format!("table {t}"));
            for r in 0..40 {
                table = table.row(vec![Cell::text(format!("row {r}")), Cell::number(r as f64 * 0.1, 3), Cell::number(r as f64, 1).mark(Mark::Meets)]);
            }
            s.push(Block::Table(table));
        }
        page = page.section(s);
        doc = doc.page(page);
    }
    doc
}

fn bench(c: &mut Criterion) {
    let d = document();
    c.bench_function("report html (4 pages, 240 figures)", |b| b.iter(|| d.to_html().unwrap().len()));
    c.bench_function("report markdown", |b| b.iter(|| d.to_markdown().unwrap().len()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
