//! Source texts and byte-offset spans; line and column are computed only when an error is rendered.

use std::rc::Rc;

/// A named source text (a file, `<e1>`, `<repl7>`, `<eval>` …) shared by every chunk compiled from it.
#[derive(Debug)]
pub struct Source {
    pub name: String,
    pub text: String,
}

impl Source {
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Rc<Source> {
        Rc::new(Source { name: name.into(), text: text.into() })
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: u32) -> (usize, usize) {
        let offset = (offset as usize).min(self.text.len());
        let before = self.text.get(..offset).unwrap_or("");
        let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before.get(line_start..).map_or(0, |s| s.chars().count()) + 1;
        (line, col)
    }

    /// The text of the 1-based line `line`, without its line break.
    pub fn line_text(&self, line: usize) -> &str {
        let l = self.text.split('\n').nth(line.saturating_sub(1)).unwrap_or("");
        l.strip_suffix('\r').unwrap_or(l)
    }
}

/// A byte range `start..end` inside one [`Source`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Span {
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Span {
        Span { start: start.min(u32::MAX as usize) as u32, end: end.min(u32::MAX as usize) as u32 }
    }
}

/// A span together with the source it points into.
#[derive(Clone, Debug)]
pub struct Location {
    pub source: Rc<Source>,
    pub span: Span,
}

impl Location {
    /// `NAME:LINE:COL`, as printed after ` --> ` and in traces.
    pub fn short(&self) -> String {
        let (line, col) = self.source.line_col(self.span.start);
        format!("{}:{}:{}", self.source.name, line, col)
    }
}
