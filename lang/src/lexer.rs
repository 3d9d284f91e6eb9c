//! The logos lexer (spec §2.1–2.3): whitespace-separated tokens, strings with escapes, raw comments.
//!
//! Bare tokens are returned unclassified; the compiler decides whether one is a number, a builtin or
//! an identifier, because that depends on the word packs installed.

use crate::error::{CompileError, CompileErrorKind};
use crate::span::{Source, Span};
use logos::Logos;
use std::rc::Rc;

/// Why a callback rejected its token; positions are absolute byte offsets.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum LexFault {
    #[default]
    Unrecognised,
    UnknownEscape {
        at: usize,
        esc: String,
    },
    NotSeparated {
        at: usize,
    },
    UnterminatedString {
        at: usize,
    },
    UnterminatedComment {
        at: usize,
    },
}

#[derive(Logos, Debug, PartialEq)]
#[logos(error = LexFault)]
#[logos(skip r"[ \t\n\r\x0C\x0B]+")]
enum Raw {
    #[token("\"", lex_string)]
    Str(String),
    #[token("/*", lex_comment)]
    Comment,
    /// Any other run of non-whitespace: it may not start with `"`, nor with `/*`.
    #[regex(r#"/|/[^ \t\n\r\x0C\x0B*][^ \t\n\r\x0C\x0B]*|[^ \t\n\r\x0C\x0B"/][^ \t\n\r\x0C\x0B]*"#)]
    Bare,
}

fn is_space(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\n' | '\r' | '\x0C' | '\x0B')
}

/// Checks that a string or comment ending at `end` is followed by whitespace or the end of input.
fn separated(rest: &str, end: usize) -> Result<(), LexFault> {
    match rest.chars().next() {
        Some(c) if !is_space(c) => Err(LexFault::NotSeparated { at: end }),
        _ => Ok(()),
    }
}

fn lex_string(lex: &mut logos::Lexer<Raw>) -> Result<String, LexFault> {
    let open = lex.span().start;
    let rest = lex.remainder();
    let mut out = String::new();
    let mut chars = rest.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '"' => {
                lex.bump(i + 1);
                separated(&rest[i + 1..], lex.span().end)?;
                return Ok(out);
            }
            '\\' => match chars.next() {
                Some((_, 'n')) => out.push('\n'),
                Some((_, 't')) => out.push('\t'),
                Some((_, 'r')) => out.push('\r'),
                Some((_, '"')) => out.push('"'),
                Some((_, '\\')) => out.push('\\'),
                Some((_, other)) => {
                    return Err(LexFault::UnknownEscape { at: open + 1 + i, esc: format!("\\{other}") })
                }
                None => break,
            },
            c => out.push(c),
        }
    }
    Err(LexFault::UnterminatedString { at: open })
}

fn lex_comment(lex: &mut logos::Lexer<Raw>) -> Result<(), LexFault> {
    let open = lex.span().start;
    let rest = lex.remainder();
    match rest.find("*/") {
        Some(i) => {
            lex.bump(i + 2);
            separated(&rest[i + 2..], lex.span().end)
        }
        None => Err(LexFault::UnterminatedComment { at: open }),
    }
}

/// One lexed token. Comments are dropped here; they are not values.
#[derive(Clone, Debug, PartialEq)]
pub enum Token<'a> {
    /// A string literal, escapes resolved.
    Str(String),
    /// Any other token, as written.
    Bare(&'a str),
}

/// Lexes the whole text, stopping at the first error.
pub fn lex<'a>(source: &Rc<Source>, text: &'a str) -> Result<Vec<(Token<'a>, Span)>, CompileError> {
    // A leading byte-order mark is ignored (§2.1).
    let bom = if text.starts_with('\u{feff}') { '\u{feff}'.len_utf8() } else { 0 };
    let body = &text[bom..];
    let mut lexer = Raw::lexer(body);
    let mut out = Vec::new();
    while let Some(tok) = lexer.next() {
        let r = lexer.span();
        let span = Span::new(r.start + bom, r.end + bom);
        let at = |o: usize| Span::new(o + bom, o + bom + 1);
        match tok {
            Ok(Raw::Str(s)) => out.push((Token::Str(s), span)),
            Ok(Raw::Comment) => {}
            Ok(Raw::Bare) => {
                let t = lexer.slice();
                out.push((Token::Bare(t), span))
            }
            Err(fault) => {
                use CompileErrorKind::*;
                let (kind, msg, sp) = match fault {
                    LexFault::UnknownEscape { at: o, esc } => (
                        UnknownEscape,
                        format!("unknown escape `{esc}` in string"),
                        Span::new(o + bom, o + bom + esc.len()),
                    ),
                    LexFault::NotSeparated { at: o } => {
                        (NotSeparated, "string must be followed by whitespace".to_string(), at(o))
                    }
                    LexFault::UnterminatedString { at: o } => {
                        (Incomplete, "incomplete input: unterminated string".to_string(), at(o))
                    }
                    LexFault::UnterminatedComment { at: o } => (
                        Incomplete,
                        "incomplete input: unterminated comment".to_string(),
                        Span::new(o + bom, o + bom + 2),
                    ),
                    LexFault::Unrecognised => (InvalidToken, format!("invalid token `{}`", lexer.slice()), span),
                };
                let msg = if kind == NotSeparated && body[r.start..].starts_with("/*") {
                    "comment must be followed by whitespace".to_string()
                } else {
                    msg
                };
                return Err(CompileError::new(kind, msg, source, sp));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<Token<'_>> {
        let src = Source::new("t", s);
        lex(&src, s).map(|v| v.into_iter().map(|(t, _)| t).collect()).unwrap_or_default()
    }

    #[test]
    fn bare_and_strings() {
        assert_eq!(
            toks("1 a/b / \"x y\" /* c */ z"),
            vec![Token::Bare("1"), Token::Bare("a/b"), Token::Bare("/"), Token::Str("x y".into()), Token::Bare("z")]
        );
        assert_eq!(toks("abc\"def"), vec![Token::Bare("abc\"def")]);
        assert_eq!(toks("*/"), vec![Token::Bare("*/")]);
        assert_eq!(toks("\u{feff}1"), vec![Token::Bare("1")]);
    }

    #[test]
    fn errors() {
        let e = |s: &str| {
            let src = Source::new("t", s);
            lex(&src, s).err().map(|e| (e.kind, e.message, e.location.span.start))
        };
        assert_eq!(
            e("1 \"a\\qb\""),
            Some((CompileErrorKind::UnknownEscape, "unknown escape `\\q` in string".into(), 4))
        );
        assert_eq!(e("\"a\"\"b\"").map(|x| x.0), Some(CompileErrorKind::NotSeparated));
        assert_eq!(e("1 \"abc").map(|x| (x.0, x.2)), Some((CompileErrorKind::Incomplete, 2)));
        assert_eq!(e("/* x").map(|x| x.1), Some("incomplete input: unterminated comment".to_string()));
    }
}
