//! Every word the word tables of robots.md §6 list is registered, and `( word ) help` explains
//! every robot word with its stack effect. The list is read from the spec itself, so a word added
//! there and missing here fails this test.
#![allow(clippy::unwrap_used)]

use back_lang::{core_builtins, Value, Vm};
use back_robots::capability::AIBO_JOINTS;
use back_robots::config::SHIPPED_CONFIGS;
use back_robots::words::robot_builtins;

/// The spec, next to the repository (`../shared/spec`), when it is there.
fn spec() -> Option<String> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/spec/robots.md");
    std::fs::read_to_string(p).ok()
}

/// The backticked names in the first column of §6's tables (`…` ranges like `saveRegister1` …
/// `saveRegister6` name both ends; `dog<J>To` stands for one word per Aibo joint). Rows that
/// name a config rather than a word are left out.
fn table_words(spec: &str) -> Vec<String> {
    let start = spec.find("\n## 6.").unwrap();
    let end = spec.find("\n## 7.").unwrap();
    let mut words = vec![];
    for line in spec[start..end].lines().filter(|l| l.starts_with("| `")) {
        let first = line.split('|').nth(1).unwrap_or("");
        for (k, part) in first.split('`').enumerate() {
            if k % 2 == 1 && part.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) && !part.contains(' ') {
                if SHIPPED_CONFIGS.iter().any(|(name, _)| *name == part) {
                    continue;
                }
                if part.contains("<J>") {
                    words.extend(AIBO_JOINTS.iter().map(|j| part.replace("<J>", j)));
                } else {
                    words.push(part.to_string());
                }
            }
        }
    }
    words.sort();
    words.dedup();
    words
}

/// The words of §6, as read from the spec when this file was last refreshed (the spec lives
/// outside the repository, so CI reads this copy).
const SPEC_WORDS: &str = include_str!("fixtures/spec_words.txt");

#[test]
fn the_copy_of_the_spec_word_list_is_current() {
    let Some(spec) = spec() else {
        eprintln!("robots.md is not next to the repository: the committed copy is used as it is");
        return;
    };
    let words = table_words(&spec).join("\n") + "\n";
    if std::env::var_os("BACK_REFRESH_SPEC_WORDS").is_some() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/spec_words.txt");
        std::fs::write(p, &words).unwrap();
    }
    assert_eq!(words, SPEC_WORDS, "robots.md §6 changed: rerun with BACK_REFRESH_SPEC_WORDS=1");
}

#[test]
fn every_word_of_the_spec_tables_is_registered() {
    let b = robot_builtins().unwrap();
    let words: Vec<String> = SPEC_WORDS.lines().map(str::to_string).collect();
    assert!(words.len() > 150, "{}", words.len());
    let missing: Vec<&String> = words.iter().filter(|w| b.lookup(w).is_none()).collect();
    assert!(missing.is_empty(), "listed in §6 but not registered: {missing:?}");
}

#[test]
fn help_explains_every_robot_word_with_its_stack_effect() {
    let core = core_builtins();
    let b = robot_builtins().unwrap();
    let robot_words: Vec<&str> = b.all_names().into_iter().filter(|n| core.lookup(n).is_none()).collect();
    assert!(robot_words.len() > 200, "{}", robot_words.len());
    let mut vm = Vm::new(b.clone(), "help");
    for w in robot_words {
        vm.clear_stacks();
        vm.run("<help>", &format!("\"{w}\" pushHelp")).unwrap();
        let Some(Value::Str(h)) = vm.data_stack().last() else { panic!("{w}: no help") };
        assert!(h.starts_with(w) && h.contains("( ") && h.contains(" -- ") || h.contains("(--"), "{w}: {h}");
    }
}
