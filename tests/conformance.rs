//! The conformance examples of language.md §11 (and our own extra cases): each runs on a fresh
//! machine, is checked against the expected column, and its transcript is pinned by insta.

mod common;

use common::{check, read_rows, run_program, transcript};

fn run_file(file: &str, text: &str) {
    run_file_with(file, text, |_| {});
}

/// Runs every row of `text` on a fresh machine prepared by `setup`.
fn run_file_with(file: &str, text: &str, setup: fn(&mut back_lang::Vm)) {
    let rows = read_rows(text);
    let mut failures = vec![];
    let mut sections: Vec<(String, String)> = vec![];
    for (section, kind, prog, want) in rows {
        if kind != "prog" {
            continue;
        }
        let got = run_program(&prog, setup);
        if let Err(e) = check(&want, &got) {
            failures.push(format!("[{section}] {prog}\n   want: {want}\n   {e}"));
        }
        let t = transcript(&prog, &got);
        match sections.last_mut() {
            Some((s, body)) if *s == section => body.push_str(&t),
            _ => sections.push((section, t)),
        }
    }
    assert!(failures.is_empty(), "{} conformance failures:\n{}", failures.len(), failures.join("\n"));
    for (section, body) in sections {
        let name = format!("{file}__{}", section.split(' ').next().unwrap_or("x").replace('.', "_"));
        insta::assert_snapshot!(name, body);
    }
}

#[test]
fn spec_conformance_examples() {
    run_file("spec", include_str!("conformance/spec_rows.txt"));
}

#[test]
fn extra_cases() {
    run_file("extra", include_str!("conformance/extra_rows.txt"));
}

/// The standard library's behaviour as the machine sees it: errors as the word, `catch`, the
/// checking words (its word-by-word tests are Back files, `stdlib/tests/*.back`).
#[test]
fn stdlib_cases() {
    run_file_with("stdlib", include_str!("conformance/stdlib_rows.txt"), |vm| {
        if let Err(e) = back_stdlib::install(vm) {
            panic!("the library does not load: {}", e.render());
        }
    });
}
