//! The document model: a [`Document`] of [`Page`]s (the navigation bar's entries), each a list of
//! [`Section`]s of [`Block`]s — text, notes, [`Table`]s of [`Cell`]s with status [`Mark`]s,
//! [`Figure`]s and spec summary [`Sheet`]s. Builders take and return `self`, so a page reads top
//! to bottom as it will render. Anchors (`id`s) are ASCII words; a cell or tile may link to any
//! anchor of the document, and rendering checks that every such link resolves.

use crate::error::ReportError;

/// A whole report: title, provenance (what made it, from which files — no timestamps, so that the
/// same results give the same bytes), and its pages in navigation order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Document {
    /// Title of the report (the HTML `<title>` and the first heading).
    pub title: String,
    /// One line under the title.
    pub subtitle: Option<String>,
    /// (key, value) lines: command, inputs, versions.
    pub provenance: Vec<(String, String)>,
    /// Pages in order.
    pub pages: Vec<Page>,
}

/// One page: an entry of the navigation bar, a printed page break before it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Page {
    /// Anchor.
    pub id: String,
    /// Heading and navigation label.
    pub title: String,
    /// Text under the heading.
    pub intro: Option<String>,
    /// Sections in order.
    pub sections: Vec<Section>,
}

/// A titled group of blocks within a page.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Section {
    /// Anchor.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Content in order.
    pub blocks: Vec<Block>,
}

/// One piece of content.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of plain text.
    Text(String),
    /// A paragraph in the smaller, grey note style (sources, guidelines, caveats).
    Note(String),
    /// A bulleted list.
    List(Vec<String>),
    /// A list of warnings, highlighted.
    Warnings(Vec<String>),
    /// A table.
    Table(Table),
    /// A figure.
    Figure(Figure),
    /// A grid of small figures (the CONDUIT-style spec summary sheet).
    Sheet(Sheet),
    /// Figures two to a row on screen (one per row in print), e.g. the large spec charts.
    Gallery(Vec<Figure>),
}

/// A table column: its name and the unit of its numbers (shown in the header as `name [unit]`).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header text.
    pub name: String,
    /// Unit of the column's values, if it has one.
    pub unit: Option<String>,
}

impl Column {
    /// A column without a unit.
    pub fn new(name: impl Into<String>) -> Self {
        Self { name: name.into(), unit: None }
    }
    /// A column whose values are in `unit`.
    pub fn with_unit(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self { name: name.into(), unit: Some(unit.into()) }
    }
}

/// The status a cell (or a sheet tile) is marked with, decided by the caller's rule.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Mark {
    /// No mark.
    #[default]
    None,
    /// Inside a guideline (e.g. CR bound ≤ 20 %).
    Meets,
    /// Outside a guideline.
    Breach,
    /// An ADS-33 handling-qualities Level (1, 2 or 3).
    Level(u8),
}

impl Mark {
    /// The words a reader sees for the mark ("meets guideline", "breach", "Level 2").
    pub fn label(self) -> String {
        match self {
            Mark::None => String::new(),
            Mark::Meets => "meets guideline".into(),
            Mark::Breach => "breach".into(),
            Mark::Level(l) => format!("Level {l}"),
        }
    }
    /// The CSS class of the mark.
    pub(crate) fn class(self) -> &'static str {
        match self {
            Mark::None => "",
            Mark::Meets | Mark::Level(1) => "ok",
            Mark::Breach => "breach",
            Mark::Level(2) => "l2",
            Mark::Level(_) => "l3",
        }
    }
    /// The short tag after the value in Markdown and print ("✓", "⚠", "L2").
    pub(crate) fn tag(self) -> String {
        match self {
            Mark::None => String::new(),
            Mark::Meets => "✓".into(),
            Mark::Breach => "⚠".into(),
            Mark::Level(l) => format!("L{l}"),
        }
    }
}

/// One table cell: the text shown (numbers already formatted), a mark, an optional internal link.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Cell {
    /// What the cell shows.
    pub text: String,
    /// Its status mark.
    pub mark: Mark,
    /// Anchor of the document this cell links to (without `#`).
    pub link: Option<String>,
    /// True for text cells (left-aligned); numbers are right-aligned.
    pub is_text: bool,
}

impl Cell {
    /// A text cell.
    pub fn text(text: impl Into<String>) -> Self {
        Self { text: text.into(), is_text: true, ..Self::default() }
    }
    /// A number with `digits` decimals; a non-finite value shows as "—".
    pub fn number(value: f64, digits: usize) -> Self {
        let text = if value.is_finite() { format!("{value:.digits$}") } else { "—".to_string() };
        Self { text, ..Self::default() }
    }
    /// An optional number: `None` shows as "—".
    pub fn maybe(value: Option<f64>, digits: usize) -> Self {
        value.map(|v| Self::number(v, digits)).unwrap_or_else(Self::empty)
    }
    /// A number marked by the caller's `rule` (not applied to a non-finite value).
    pub fn judged(value: Option<f64>, digits: usize, rule: impl Fn(f64) -> Mark) -> Self {
        match value {
            Some(v) if v.is_finite() => Self::number(v, digits).mark(rule(v)),
            _ => Self::empty(),
        }
    }
    /// An empty cell ("—").
    pub fn empty() -> Self {
        Self { text: "—".into(), ..Self::default() }
    }
    /// The cell with `mark`.
    pub fn mark(mut self, mark: Mark) -> Self {
        self.mark = mark;
        self
    }
    /// The cell linking to anchor `id` of the document.
    pub fn link(mut self, id: impl Into<String>) -> Self {
        self.link = Some(id.into());
        self
    }
}

/// A table with a caption, columns with units, rows of cells and a note under it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Caption above the table.
    pub caption: Option<String>,
    /// Columns.
    pub columns: Vec<Column>,
    /// Rows; each has one cell per column.
    pub rows: Vec<Vec<Cell>>,
    /// Note under the table (sources, guidelines).
    pub note: Option<String>,
}

impl Table {
    /// An empty table with these columns.
    pub fn new(columns: Vec<Column>) -> Self {
        Self { columns, ..Self::default() }
    }
    /// The table with a caption.
    pub fn caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = Some(caption.into());
        self
    }
    /// The table with a row appended.
    pub fn row(mut self, cells: Vec<Cell>) -> Self {
        self.rows.push(cells);
        self
    }
    /// The table with a note under it.
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }
}

/// What a figure shows: an SVG document inlined into the page, or a file beside the report
/// (an `<img>` reference; the HTML is then no longer self-contained).
#[derive(Debug, Clone, PartialEq)]
pub enum FigureContent {
    /// SVG text (`<svg …>…</svg>`).
    Svg(String),
    /// Path of an image file, relative to the report.
    File(String),
}

/// A figure with an anchor and a caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Anchor.
    pub id: String,
    /// Caption (also the SVG's `<title>` when it has none).
    pub caption: String,
    /// The picture.
    pub content: FigureContent,
}

impl Figure {
    /// An inline SVG figure.
    pub fn svg(id: impl Into<String>, caption: impl Into<String>, svg: impl Into<String>) -> Self {
        Self { id: id.into(), caption: caption.into(), content: FigureContent::Svg(svg.into()) }
    }
    /// A figure referring to an image file beside the report.
    pub fn file(id: impl Into<String>, caption: impl Into<String>, path: impl Into<String>) -> Self {
        Self { id: id.into(), caption: caption.into(), content: FigureContent::File(path.into()) }
    }
}

/// One tile of a summary sheet: a small figure, a label, a mark (its Level) and a link (usually to
/// the large chart).
#[derive(Debug, Clone, PartialEq)]
pub struct Tile {
    /// The small figure.
    pub figure: Figure,
    /// The line under it (e.g. "StbMgG1 roll — n = 0.41").
    pub label: String,
    /// Status (the tile's border colour).
    pub mark: Mark,
    /// Anchor the tile links to.
    pub link: Option<String>,
}

/// A grid of small figures: CONDUIT's HQ window, one chart per spec.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sheet {
    /// Caption above the grid.
    pub caption: Option<String>,
    /// Tiles in reading order.
    pub tiles: Vec<Tile>,
}

impl Document {
    /// An empty report titled `title`.
    pub fn new(title: impl Into<String>) -> Self {
        Self { title: title.into(), ..Self::default() }
    }
    /// The report with a subtitle.
    pub fn subtitle(mut self, s: impl Into<String>) -> Self {
        self.subtitle = Some(s.into());
        self
    }
    /// The report with a provenance line appended.
    pub fn provenance(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.provenance.push((key.into(), value.into()));
        self
    }
    /// The report with a page appended.
    pub fn page(mut self, page: Page) -> Self {
        self.pages.push(page);
        self
    }

    /// Checks what rendering relies on: unique, well-formed anchors, links that resolve, rows as
    /// wide as their tables, SVG figures that are SVG documents.
    pub fn validate(&self) -> Result<(), ReportError> {
        let mut ids: Vec<&str> = Vec::new();
        let add = |id: &'_ str, ids: &mut Vec<String>| -> Result<(), ReportError> {
            if id.is_empty() || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
                return Err(ReportError::BadAnchor { id: id.to_string() });
            }
            if ids.iter().any(|x| x == id) {
                return Err(ReportError::DuplicateAnchor { id: id.to_string() });
            }
            ids.push(id.to_string());
            Ok(())
        };
        let mut owned: Vec<String> = Vec::new();
        for p in &self.pages {
            add(&p.id, &mut owned)?;
            for s in &p.sections {
                add(&s.id, &mut owned)?;
                for b in &s.blocks {
                    match b {
                        Block::Figure(f) => {
                            add(&f.id, &mut owned)?;
                            crate::svg::check_figure(f)?;
                        }
                        Block::Sheet(sh) => {
                            for t in &sh.tiles {
                                add(&t.figure.id, &mut owned)?;
                                crate::svg::check_figure(&t.figure)?;
                            }
                        }
                        Block::Gallery(figs) => {
                            for f in figs {
                                add(&f.id, &mut owned)?;
                                crate::svg::check_figure(f)?;
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
        ids.extend(owned.iter().map(String::as_str));
        let resolves = |target: &str, place: &str| -> Result<(), ReportError> {
            if ids.contains(&target) { Ok(()) } else { Err(ReportError::BrokenLink { target: target.to_string(), place: place.to_string() }) }
        };
        for p in &self.pages {
            for s in &p.sections {
                for b in &s.blocks {
                    match b {
                        Block::Table(t) => {
                            let name = t.caption.clone().unwrap_or_else(|| "untitled".into());
                            for (k, r) in t.rows.iter().enumerate() {
                                if r.len() != t.columns.len() {
                                    return Err(ReportError::RowWidth { table: name, row: k, expected: t.columns.len(), found: r.len() });
                                }
                                for c in r {
                                    if let Some(l) = &c.link {
                                        resolves(l, &format!("table '{name}'"))?;
                                    }
                                }
                            }
                        }
                        Block::Sheet(sh) => {
                            for t in &sh.tiles {
                                if let Some(l) = &t.link {
                                    resolves(l, &format!("tile '{}'", t.label))?;
                                }
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// The report as one self-contained HTML file.
    pub fn to_html(&self) -> Result<String, ReportError> {
        self.validate()?;
        Ok(crate::html::render(self))
    }

    /// The report as Markdown (figures as captions; inline SVGs are not repeated).
    pub fn to_markdown(&self) -> Result<String, ReportError> {
        self.validate()?;
        Ok(crate::markdown::render(self))
    }
}

impl Page {
    /// An empty page.
    pub fn new(id: impl Into<String>, title: impl Into<String>) -> Self {
        Self { id: id.into(), title: title.into(), ..Self::default() }
    }
    /// The page with intro text.
    pub fn intro(mut self, text: impl Into<String>) -> Self {
        self.intro = Some(text.into());
        self
    }
    /// The page with a section appended.
    pub fn section(mut self, s: Section) -> Self {
        self.sections.push(s);
        self
    }
}

impl Section {
    /// An empty section.
    pub fn new(id: impl Into<String>, title: impl Into<String>) -> Self {
        Self { id: id.into(), title: title.into(), blocks: Vec::new() }
    }
    /// The section with a block appended.
    pub fn block(mut self, b: Block) -> Self {
        self.blocks.push(b);
        self
    }
    /// Appends a block in place.
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }
}
