//! The one error type of this crate: a document that cannot be rendered as it stands (duplicate
//! anchors, a link to an anchor that does not exist, a table row of the wrong width, an SVG
//! figure that is not an SVG document).

use thiserror::Error;

/// Why a document could not be rendered.
#[derive(Debug, Error, PartialEq)]
pub enum ReportError {
    /// Two pages, sections or figures share an anchor.
    #[error("anchor '{id}' is used twice (anchors of pages, sections and figures must be unique)")]
    DuplicateAnchor {
        /// The anchor.
        id: String,
    },
    /// An anchor is empty or holds characters other than ASCII letters, digits, '-' and '_'.
    #[error("anchor '{id}': expected ASCII letters, digits, '-' or '_'")]
    BadAnchor {
        /// The anchor.
        id: String,
    },
    /// An internal link (`#id`) names no page, section or figure of the document.
    #[error("link '#{target}' in {place}: no page, section or figure has that anchor")]
    BrokenLink {
        /// The anchor linked to.
        target: String,
        /// Where the link is (a table caption or a tile label).
        place: String,
    },
    /// A table row does not have one cell per column.
    #[error("table '{table}', row {row}: expected {expected} cells, found {found}")]
    RowWidth {
        /// The table's caption (or "untitled").
        table: String,
        /// Row index from 0.
        row: usize,
        /// Number of columns.
        expected: usize,
        /// Cells in the row.
        found: usize,
    },
    /// An inline figure whose text is not an `<svg …>…</svg>` document.
    #[error("figure '{id}': expected an SVG document (<svg …>…</svg>), {found}")]
    NotSvg {
        /// The figure's anchor.
        id: String,
        /// What was found instead.
        found: String,
    },
}
