//! Files and import (§6.9). File handles are shared: copies refer to the same open file.

use super::code::syntax_error;
use super::p;
use crate::error::RuntimeError;
use crate::pack::{Control, Ctx, Prim};
use crate::span::Source;
use crate::value::{FileHandle, FileState, Value};
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;

pub(crate) const PRIMS: &[Prim] = &[
    p("fileOpenInput", &[], "( s -- f )", "opens the path s for reading", |c| open(c, false)),
    p("fileOpenOutput", &[], "( s -- f )", "creates or truncates the path s for writing", |c| open(c, true)),
    p(
        "fileReadLine",
        &[],
        "( f -- s )",
        "the next line without its line break; \"\" at the end (consumes the handle)",
        read_line,
    ),
    p(
        "fileReadAll",
        &[],
        "( f -- s )",
        "the rest of the file (consumes the handle); invalid UTF-8 becomes U+FFFD",
        read_all,
    ),
    p("fileWrite", &[], "( f x -- )", "writes the text of x (consumes both)", |c| write(c, false)),
    p("fileWriteLine", &[], "( f x -- )", "writes the text of x and a newline (consumes both)", |c| write(c, true)),
    p("fileClose", &[], "( f -- )", "flushes and closes the file; closing again does nothing", close),
    p(
        "import",
        &[],
        "( s -- … )",
        "runs s.back, found next to the importing file, then on BACK_PATH, then in the standard library",
        import,
    ),
];

/// The OS message without Rust's ` (os error N)` suffix.
fn os_message(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

fn open(ctx: &mut Ctx, output: bool) -> Result<(), RuntimeError> {
    let path = ctx.check(1, "a string", |a| a[0].as_str().map(str::to_string))?;
    let state = if output {
        File::create(&path).map(|f| FileState::Writer(BufWriter::new(f)))
    } else {
        File::open(&path).map(|f| FileState::Reader(BufReader::new(f)))
    };
    let state = state.map_err(|e| {
        RuntimeError::new(format!(
            "`{}` could not open {}: {}",
            ctx.word_name(),
            Value::str(path.clone()).repr(),
            os_message(&e)
        ))
    })?;
    ctx.drop_args(1);
    ctx.push(Value::File(Rc::new(FileHandle::new(path, state))));
    Ok(())
}

fn handle(ctx: &Ctx, depth: usize, desc: &str) -> Result<Rc<FileHandle>, RuntimeError> {
    ctx.check(depth, desc, |a| match &a[0] {
        Value::File(f) => Some(f.clone()),
        _ => None,
    })
}

fn closed(ctx: &Ctx) -> RuntimeError {
    ctx.error("file is closed")
}

fn read_line(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let f = handle(ctx, 1, "a file")?;
    let mut st = f.state.borrow_mut();
    let line = match &mut *st {
        FileState::Reader(r) => {
            let mut buf = Vec::new();
            r.read_until(b'\n', &mut buf).map_err(|e| ctx.error(os_message(&e)))?;
            if buf.ends_with(b"\n") {
                buf.pop();
                if buf.ends_with(b"\r") {
                    buf.pop();
                }
            }
            String::from_utf8_lossy(&buf).into_owned()
        }
        FileState::Writer(_) => return Err(ctx.error("file is open for writing, not reading")),
        FileState::Closed => return Err(closed(ctx)),
    };
    drop(st);
    ctx.drop_args(1);
    ctx.push(Value::str(line));
    Ok(())
}

fn read_all(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let f = handle(ctx, 1, "a file")?;
    let mut st = f.state.borrow_mut();
    let text = match &mut *st {
        FileState::Reader(r) => {
            let mut buf = Vec::new();
            r.read_to_end(&mut buf).map_err(|e| ctx.error(os_message(&e)))?;
            if buf.len() > ctx.m.limits.string_len {
                return Err(super::too_large(ctx));
            }
            String::from_utf8_lossy(&buf).into_owned()
        }
        FileState::Writer(_) => return Err(ctx.error("file is open for writing, not reading")),
        FileState::Closed => return Err(closed(ctx)),
    };
    drop(st);
    ctx.drop_args(1);
    ctx.push(Value::str(text));
    Ok(())
}

fn write(ctx: &mut Ctx, newline: bool) -> Result<(), RuntimeError> {
    let (f, x) = ctx.check(2, "a file and a value", |a| match &a[0] {
        Value::File(f) => Some((f.clone(), a[1].clone())),
        _ => None,
    })?;
    let mut st = f.state.borrow_mut();
    match &mut *st {
        FileState::Writer(w) => {
            let Some(mut text) = x.to_text_within(ctx.m.limits.string_len) else {
                return Err(super::too_large(ctx));
            };
            if newline {
                text.push('\n');
            }
            w.write_all(text.as_bytes()).map_err(|e| ctx.error(os_message(&e)))?;
        }
        FileState::Reader(_) => return Err(ctx.error("file is open for reading, not writing")),
        FileState::Closed => return Err(closed(ctx)),
    }
    drop(st);
    ctx.drop_args(2);
    Ok(())
}

fn close(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let f = handle(ctx, 1, "a file")?;
    let old = std::mem::replace(&mut *f.state.borrow_mut(), FileState::Closed);
    if let FileState::Writer(mut w) = old {
        w.flush().map_err(|e| ctx.error(os_message(&e)))?;
    }
    ctx.drop_args(1);
    Ok(())
}

/// Where `import` looks, in order (§6.9), and what it found: `(source name, text)`.
fn find_import(ctx: &Ctx, name: &str) -> Option<(String, String)> {
    let file = if name.ends_with(".back") { name.to_string() } else { format!("{name}.back") };
    let path = Path::new(&file);
    if path.is_absolute() {
        return std::fs::read_to_string(path).ok().map(|t| (file.clone(), t));
    }
    let mut dirs: Vec<PathBuf> = vec![];
    match ctx.origin.filter(|s| !s.name.starts_with('<')) {
        Some(src) => dirs.push(Path::new(&src.name).parent().map(Path::to_path_buf).unwrap_or_default()),
        None => dirs.push(ctx.m.base_dir.clone().unwrap_or_default()),
    }
    if let Some(bp) = std::env::var_os("BACK_PATH") {
        dirs.extend(std::env::split_paths(&bp));
    }
    for d in dirs {
        let candidate = if d.as_os_str().is_empty() { PathBuf::from(&file) } else { d.join(&file) };
        if candidate.is_file() {
            if let Ok(text) = std::fs::read_to_string(&candidate) {
                return Some((candidate.display().to_string(), text));
            }
        }
    }
    let base = file.rsplit('/').next().unwrap_or(&file);
    ctx.m.library.iter().find(|(n, _)| *n == file || *n == base).map(|(n, t)| (format!("<stdlib>/{n}"), t.to_string()))
}

fn import(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let name = ctx.check(1, "a string", |a| a[0].as_str().map(str::to_string))?;
    let Some((source_name, text)) = find_import(ctx, &name) else {
        let file = if name.ends_with(".back") { name.clone() } else { format!("{name}.back") };
        return Err(RuntimeError::new(format!("`{}` could not find {}", ctx.word_name(), Value::str(file).repr())));
    };
    let comp =
        (ctx.m.compile)(ctx.builtins, Source::new(source_name, text)).map_err(|e| syntax_error(ctx.word_name(), e))?;
    ctx.drop_args(1);
    ctx.control(Control::Call(comp));
    Ok(())
}
