//! Reports for idtool: a document model (pages, sections, tables with units and per-cell status
//! marks, figures, notes, provenance) rendered to **one self-contained HTML file** — every SVG
//! inline, no script, no network access, opened from disk, with a navigation bar and print CSS —
//! and to **Markdown**, for diffs in review.
//!
//! There are no numerics here: the caller computes every value and every status mark (a guideline
//! met or breached, an ADS-33 Level) with its own rule, and hands over text, numbers to print and
//! SVG strings. Rendering is deterministic: the same [`Document`] gives byte-identical output (no
//! timestamps; provenance is whatever the caller puts in it).
//!
//! Where things are: `document` (the model: [`Document`], [`Page`], [`Section`], [`Block`],
//! [`Table`], [`Cell`], [`Mark`], [`Figure`], [`Sheet`]; [`Block::Gallery`] sets figures two to a row), `html` (the HTML renderer and its style
//! sheet), `markdown` (the Markdown renderer), `svg` (preparing an SVG for inline use), `error`.
//!
//! ```
//! use idtool_report::{Block, Cell, Column, Document, Mark, Page, Section, Table};
//!
//! let table = Table::new(vec![Column::new("parameter"), Column::with_unit("CR bound", "%")])
//!     .row(vec![Cell::text("Z_w"), Cell::number(4.2, 1).mark(Mark::Meets)])
//!     .row(vec![Cell::text("M_u"), Cell::number(31.0, 1).mark(Mark::Breach)]);
//! let page = Page::new("identification", "Identification")
//!     .section(Section::new("params", "Parameters").block(Block::Table(table)));
//! let doc = Document::new("Hover identification").page(page);
//! let html = doc.to_html().unwrap();
//! assert!(html.contains("href=\"#identification\"") && html.contains("breach"));
//! assert!(doc.to_markdown().unwrap().contains("| Z_w | 4.2 ✓ |"));
//! ```
#![deny(missing_docs)]

mod document;
mod error;
mod html;
mod markdown;
mod svg;

pub use document::{Block, Cell, Column, Document, Figure, FigureContent, Mark, Page, Section, Sheet, Table, Tile};
pub use error::ReportError;
