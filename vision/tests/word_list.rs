//! Every word the table of vision.md §18.2 lists is registered, and `( word ) help` explains
//! every vision word with its stack effect. The list is read from the spec itself when it is next
//! to the repository, so a word added there and missing here fails this test.
#![allow(clippy::unwrap_used)]

use back_lang::{builtins_with, core_builtins, Value, Vm};
use back_vision::{VisionConfig, VisionPack};

fn spec() -> Option<String> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/spec/vision.md");
    std::fs::read_to_string(p).ok()
}

/// The backticked names of §18.2's first column. Shorthands: `setCameraMuX/Y` is both axes,
/// `…Cols` and `…Dot` replace the last capitalised part of the name before them
/// (`sceneSetAngularApertureRows`, `…Cols`), and `setCameraR00` … `setCameraR11` is the 2 × 2
/// matrix.
fn table_words(spec: &str) -> Vec<String> {
    let start = spec.find("\n### 18.2").unwrap();
    let end = spec.find("\n### 18.3").unwrap();
    let mut words = vec![];
    for line in spec[start..end].lines().filter(|l| l.starts_with("| `")) {
        let first = line.split('|').nth(1).unwrap_or("");
        let mut previous = String::new();
        for (k, part) in first.split('`').enumerate() {
            if k % 2 == 0 {
                if part.contains('…') && previous.ends_with("R00") {
                    words.pop();
                    words.extend(["00", "01", "10", "11"].map(|s| format!("setCameraR{s}")));
                }
                continue;
            }
            let word = if let Some(tail) = part.strip_prefix('…') {
                let cut = previous.rfind(|c: char| c.is_ascii_uppercase()).unwrap_or(previous.len());
                format!("{}{tail}", &previous[..cut])
            } else {
                part.to_string()
            };
            if let Some(stem) = word.strip_suffix("X/Y") {
                words.push(format!("{stem}X"));
                words.push(format!("{stem}Y"));
            } else if word.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) && !word.contains(' ') {
                words.push(word.clone());
            }
            if !part.starts_with('…') {
                previous = word;
            }
        }
    }
    words.sort();
    words.dedup();
    words
}

const SPEC_WORDS: &str = include_str!("fixtures/spec_words.txt");

#[test]
fn the_copy_of_the_spec_word_list_is_current() {
    let Some(spec) = spec() else {
        eprintln!("vision.md is not next to the repository: the committed copy is used as it is");
        return;
    };
    let words = table_words(&spec).join("\n") + "\n";
    if std::env::var_os("BACK_REFRESH_SPEC_WORDS").is_some() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/spec_words.txt");
        std::fs::write(p, &words).unwrap();
    }
    assert_eq!(words, SPEC_WORDS, "vision.md §18.2 changed: rerun with BACK_REFRESH_SPEC_WORDS=1");
}

#[test]
fn every_word_of_section_18_is_registered_and_explained() {
    let pack = VisionPack::new(VisionConfig::default());
    let b = builtins_with(&[("vision", &pack)]).unwrap();
    let words: Vec<&str> = SPEC_WORDS.lines().collect();
    assert!(words.len() > 120, "{}", words.len());
    let missing: Vec<&&str> = words.iter().filter(|w| b.lookup(w).is_none()).collect();
    assert!(missing.is_empty(), "listed in §18.2 but not registered: {missing:?}");
    let core = core_builtins();
    let ours: Vec<&str> = b.all_names().into_iter().filter(|n| core.lookup(n).is_none()).collect();
    let mut vm = Vm::new(b.clone(), "help");
    for w in ours {
        vm.clear_stacks();
        vm.run("<help>", &format!("\"{w}\" pushHelp")).unwrap();
        let Some(Value::Str(h)) = vm.data_stack().last() else { panic!("{w}: no help") };
        assert!(h.starts_with(w) && h.contains("( ") && h.contains("--"), "{w}: {h}");
    }
}
