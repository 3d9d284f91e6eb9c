//! Runs the library's own Back tests (`stdlib/tests/*.back`) as `back test` does, so that
//! `cargo test` covers them: each file in a fresh machine with the library loaded.

use back_lang::{core_builtins, CaptureOutput, Vm};
use back_stdlib::{find_test_files, install, run_test_file};
use std::path::PathBuf;
use std::time::Duration;

#[test]
fn the_library_passes_its_back_tests() {
    let dir = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests"));
    let files = find_test_files(&[dir]).expect("the test folder");
    assert!(files.len() >= 8, "expected a Back test file per topic, found {files:?}");
    let b = core_builtins();
    let (mut passed, mut failures) = (0, vec![]);
    for file in &files {
        let mut vm = Vm::new(b.clone(), "main");
        vm.set_output(Box::new(CaptureOutput::default()));
        if let Err(e) = install(&mut vm) {
            panic!("the library does not load: {}", e.render());
        }
        let outcomes = run_test_file(file, &mut vm, Duration::from_secs(60), None, &mut |_| {});
        assert!(!outcomes.is_empty(), "{} registers no tests", file.display());
        for o in outcomes {
            match o.failure {
                None => passed += 1,
                Some(_) => failures.push(o.line()),
            }
        }
    }
    assert!(failures.is_empty(), "{} Back tests failed:\n{}", failures.len(), failures.join("\n"));
    assert!(passed >= 150, "only {passed} Back tests ran");
}
