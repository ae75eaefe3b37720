//! The Markdown renderer: the report's text and tables for a diff in review. Figures appear as
//! their captions (an inline SVG is not repeated; a file figure becomes an image link), and marks
//! as short tags after the value (✓, ⚠, L1/L2/L3), so a changed Level shows in the diff.

use crate::document::{Block, Cell, Document, FigureContent, Mark, Table};
use std::fmt::Write as _;

fn md_cell(c: &Cell) -> String {
    let text = c.text.replace('|', "\\|").replace('\n', " ");
    let text = match &c.link {
        Some(l) => format!("[{text}](#{l})"),
        None => text,
    };
    match (c.mark, text.is_empty()) {
        (Mark::None, _) => text,
        (m, true) => m.tag(),
        (m, false) => format!("{text} {}", m.tag()),
    }
}

fn table(m: &mut String, t: &Table) {
    if let Some(c) = &t.caption {
        let _ = writeln!(m, "**{c}**\n");
    }
    let head: Vec<String> = t
        .columns
        .iter()
        .map(|c| match &c.unit {
            Some(u) => format!("{} [{u}]", c.name),
            None => c.name.clone(),
        })
        .collect();
    let _ = writeln!(m, "| {} |", head.join(" | "));
    let _ = writeln!(m, "|{}", t.columns.iter().map(|_| "---|").collect::<String>());
    for r in &t.rows {
        let _ = writeln!(m, "| {} |", r.iter().map(md_cell).collect::<Vec<_>>().join(" | "));
    }
    m.push('\n');
    if let Some(n) = &t.note {
        let _ = writeln!(m, "*{n}*\n");
    }
}

pub(crate) fn render(d: &Document) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "# {}\n", d.title);
    if let Some(s) = &d.subtitle {
        let _ = writeln!(m, "{s}\n");
    }
    for (k, v) in &d.provenance {
        let _ = writeln!(m, "- {k}: {v}");
    }
    if !d.provenance.is_empty() {
        m.push('\n');
    }
    for p in &d.pages {
        let _ = writeln!(m, "## {}\n", p.title);
        if let Some(i) = &p.intro {
            let _ = writeln!(m, "{i}\n");
        }
        for s in &p.sections {
            let _ = writeln!(m, "### {}\n", s.title);
            for b in &s.blocks {
                match b {
                    Block::Text(t) => {
                        let _ = writeln!(m, "{t}\n");
                    }
                    Block::Note(t) => {
                        let _ = writeln!(m, "*{t}*\n");
                    }
                    Block::List(items) | Block::Warnings(items) => {
                        let lead = if matches!(b, Block::Warnings(_)) { "⚠ " } else { "" };
                        for i in items {
                            let _ = writeln!(m, "- {lead}{i}");
                        }
                        m.push('\n');
                    }
                    Block::Table(t) => table(&mut m, t),
                    Block::Figure(f) => match &f.content {
                        FigureContent::Svg(_) => {
                            let _ = writeln!(m, "*Figure: {}*\n", f.caption);
                        }
                        FigureContent::File(p) => {
                            let _ = writeln!(m, "![{}]({p})\n", f.caption);
                        }
                    },
                    Block::Gallery(figs) => {
                        for f in figs {
                            match &f.content {
                                FigureContent::Svg(_) => {
                                    let _ = writeln!(m, "*Figure: {}*\n", f.caption);
                                }
                                FigureContent::File(p) => {
                                    let _ = writeln!(m, "![{}]({p})\n", f.caption);
                                }
                            }
                        }
                    }
                    Block::Sheet(sh) => {
                        if let Some(c) = &sh.caption {
                            let _ = writeln!(m, "*{c}*\n");
                        }
                        for t in &sh.tiles {
                            let _ = writeln!(m, "- {} {}", t.label, t.mark.tag());
                        }
                        m.push('\n');
                    }
                }
            }
        }
    }
    m
}
