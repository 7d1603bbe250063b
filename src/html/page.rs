//! The page model and its template: a [`Page`] is a title and a list of [`Section`]s,
//! each printed on its own A4 page, made of [`Block`]s (paragraphs, key facts, tables,
//! plots). [`render`] fills the `minijinja` template `page.html` (auto-escaping every
//! string; only the SVG plots, which [`super::plots`] made, are inserted as markup).
//!
//! The page is self-contained and offline: one inline `<style>`, no script, no font, no
//! image file, no link; its Content-Security-Policy (`default-src 'none'`, inline styles
//! only) forbids the browser to fetch anything. `<meta name="mountopt-pages">` states
//! the number of printed pages the layout is made for (one per section), which the
//! Chromium check compares with the PDF.

use serde::Serialize;

/// A table cell: its text and a style class (`""`, `"pass"`, `"fail"`, `"num"`, `"warn"`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Cell {
    /// Text.
    pub text: String,
    /// CSS class.
    pub class: &'static str,
}

impl Cell {
    /// A plain cell.
    pub fn text(t: impl Into<String>) -> Self {
        Self {
            text: t.into(),
            class: "",
        }
    }
    /// A right-aligned number cell.
    pub fn num(t: impl Into<String>) -> Self {
        Self {
            text: t.into(),
            class: "num",
        }
    }
    /// A pass (true) or fail (false) cell.
    pub fn verdict(ok: bool, t: impl Into<String>) -> Self {
        Self {
            text: t.into(),
            class: if ok { "pass" } else { "fail" },
        }
    }
}

/// A block of a section.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Block {
    /// A paragraph.
    Text {
        /// The text.
        text: String,
    },
    /// A highlighted note (warnings, caveats).
    Note {
        /// The text.
        text: String,
    },
    /// Key facts as a definition list.
    Facts {
        /// `(label, value)` pairs.
        items: Vec<(String, Cell)>,
    },
    /// A table.
    Table {
        /// Caption (states units).
        caption: String,
        /// Header cells.
        header: Vec<String>,
        /// Rows.
        rows: Vec<Vec<Cell>>,
    },
    /// Plots (SVG documents), `columns` to a row.
    Plots {
        /// The SVGs.
        svgs: Vec<String>,
        /// Plots per row.
        columns: usize,
    },
}

/// One printed page.
#[derive(Debug, Clone, Serialize)]
pub struct Section {
    /// Heading.
    pub heading: String,
    /// Content.
    pub blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub fn new(heading: impl Into<String>) -> Self {
        Self {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }
    /// Add a block.
    pub fn push(&mut self, b: Block) -> &mut Self {
        self.blocks.push(b);
        self
    }
    /// Add a paragraph.
    pub fn text(&mut self, t: impl Into<String>) -> &mut Self {
        self.push(Block::Text { text: t.into() })
    }
    /// Add plots, `columns` to a row.
    pub fn plots(&mut self, svgs: Vec<String>, columns: usize) -> &mut Self {
        self.push(Block::Plots { svgs, columns })
    }
}

/// The whole page.
#[derive(Debug, Clone, Serialize)]
pub struct Page {
    /// Document title.
    pub title: String,
    /// Which directories it was made from.
    pub sources: Vec<String>,
    /// mountopt version.
    pub version: &'static str,
    /// The sections.
    pub sections: Vec<Section>,
}

const TEMPLATE: &str = include_str!("page.html");

/// Render the page to HTML.
pub fn render(page: &Page) -> Result<String, minijinja::Error> {
    let mut env = minijinja::Environment::new();
    env.add_template("page.html", TEMPLATE)?;
    let t = env.get_template("page.html")?;
    t.render(minijinja::context! {
        page => page,
        pages => page.sections.len(),
    })
}
