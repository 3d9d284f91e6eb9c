//! The one error type of the language ([`Error`]: compile or runtime) and its one renderer (§5.3).

use crate::span::{Location, Source, Span};
use std::fmt;
use std::rc::Rc;

/// What went wrong while lexing or compiling (spec §2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompileErrorKind {
    InvalidToken,
    UnknownEscape,
    NotSeparated,
    Unmatched,
    MisplacedBar,
    DanglingQuote,
    NumberOutOfRange,
    TooDeep,
    /// Unterminated string or comment, or an unclosed `(` `{` `[`: the REPL asks for more.
    Incomplete,
}

/// A lexical or compile error: nothing of the submission runs.
#[derive(Clone, Debug)]
pub struct CompileError {
    pub kind: CompileErrorKind,
    pub message: String,
    pub location: Location,
    /// An extra `help: …` line (a close match for an invalid token).
    pub help: Option<String>,
}

impl CompileError {
    pub fn new(kind: CompileErrorKind, message: impl Into<String>, source: &Rc<Source>, span: Span) -> Self {
        CompileError { kind, message: message.into(), location: Location { source: source.clone(), span }, help: None }
    }

    pub fn is_incomplete(&self) -> bool {
        self.kind == CompileErrorKind::Incomplete
    }

    /// The full rendering: `syntax error: …`, location, excerpt with carets.
    pub fn render(&self) -> String {
        let mut out = format!("syntax error: {}\n", self.message);
        render_location(&mut out, Some(&self.location));
        if let Some(h) = &self.help {
            out.push_str(&format!("help: {h}\n"));
        }
        out
    }
}

/// One line of a Back-level trace: a compound frame, innermost first.
#[derive(Clone, Debug)]
pub struct TraceEntry {
    /// The symbol that called the compound, if any.
    pub name: Option<String>,
    pub called_at: Option<Location>,
}

/// A runtime error of one word (spec §5): message, location, trace. Boxed, so that the
/// `Result`s of the VM's hot paths stay one word wide; its fields are reached through `Deref`.
#[derive(Clone, Debug)]
pub struct RuntimeError(Box<RuntimeErrorDetail>);

/// The fields of a [`RuntimeError`].
#[derive(Clone, Debug)]
pub struct RuntimeErrorDetail {
    pub message: String,
    /// An extra `help: …` line (close-match suggestions).
    pub help: Option<String>,
    pub location: Option<Location>,
    pub trace: Vec<TraceEntry>,
    /// The innermost thread as it was before the failing step (`= in thread R`).
    pub thread: Option<String>,
}

impl RuntimeError {
    pub fn new(message: impl Into<String>) -> Self {
        RuntimeError(Box::new(RuntimeErrorDetail {
            message: message.into(),
            help: None,
            location: None,
            trace: Vec::new(),
            thread: None,
        }))
    }

    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// An internal fault that should never happen: reported instead of a panic.
    pub fn internal(what: impl fmt::Display) -> Self {
        RuntimeError::new(format!("internal error: {what} (please file a bug)"))
    }

    pub fn render(&self) -> String {
        let mut out = format!("error: {}\n", self.message);
        render_location(&mut out, self.location.as_ref());
        let shown = self.trace.len().min(10);
        for t in &self.trace[..shown] {
            let what = match &t.name {
                Some(n) => format!("in `{n}`"),
                None => "in (compound)".to_string(),
            };
            match &t.called_at {
                Some(loc) => out.push_str(&format!("  = {what}, called at {}\n", loc.short())),
                None => out.push_str(&format!("  = {what}\n")),
            }
        }
        if self.trace.len() > shown {
            out.push_str(&format!("  = … {} more\n", self.trace.len() - shown));
        }
        if let Some(t) = &self.thread {
            out.push_str(&format!("  = in thread {t}\n"));
        }
        if let Some(h) = &self.help {
            out.push_str(&format!("help: {h}\n"));
        }
        out
    }
}

/// Either kind of error, as returned by the facade.
#[derive(Clone, Debug)]
pub enum Error {
    Compile(CompileError),
    Runtime(RuntimeError),
}

impl Error {
    pub fn render(&self) -> String {
        match self {
            Error::Compile(e) => e.render(),
            Error::Runtime(e) => e.render(),
        }
    }
}

impl From<CompileError> for Error {
    fn from(e: CompileError) -> Self {
        Error::Compile(e)
    }
}

impl From<RuntimeError> for Error {
    fn from(e: RuntimeError) -> Self {
        Error::Runtime(e)
    }
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl fmt::Display for RuntimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::ops::Deref for RuntimeError {
    type Target = RuntimeErrorDetail;

    fn deref(&self) -> &RuntimeErrorDetail {
        &self.0
    }
}

impl std::ops::DerefMut for RuntimeError {
    fn deref_mut(&mut self) -> &mut RuntimeErrorDetail {
        &mut self.0
    }
}

impl std::error::Error for CompileError {}
impl std::error::Error for RuntimeError {}

/// ` --> NAME:L:C`, the excerpt line and the carets under every character of the token. A long
/// line is cut to a window around the token.
fn render_location(out: &mut String, loc: Option<&Location>) {
    const WIDTH: usize = 120;
    let Some(loc) = loc else { return };
    let (line, col) = loc.source.line_col(loc.span.start);
    out.push_str(&format!(" --> {}:{}:{}\n", loc.source.name, line, col));
    let text: Vec<char> = loc.source.line_text(line).chars().collect();
    let num = line.to_string();
    let pad = " ".repeat(num.len());
    let token_chars = loc
        .source
        .text
        .get(loc.span.start as usize..loc.span.end as usize)
        .map_or(1, |t| t.split('\n').next().unwrap_or("").chars().count().max(1));
    let start = col - 1;
    let width = token_chars.min(text.len().saturating_sub(start).max(1)).min(WIDTH);
    let (from, prefix) =
        if start + width > WIDTH && text.len() > WIDTH { (start.saturating_sub(70), "…") } else { (0, "") };
    let to = (from + WIDTH).min(text.len());
    let suffix = if to < text.len() { "…" } else { "" };
    let shown: String = text[from.min(to)..to].iter().collect();
    let caret_at = start - from + prefix.chars().count();
    out.push_str(&format!(
        "{pad} |\n{num} | {prefix}{shown}{suffix}\n{pad} | {}{}\n",
        " ".repeat(caret_at),
        "^".repeat(width)
    ));
}
impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Compile(e) => write!(f, "syntax error: {e}"),
            Error::Runtime(e) => write!(f, "error: {e}"),
        }
    }
}

impl std::error::Error for Error {}
