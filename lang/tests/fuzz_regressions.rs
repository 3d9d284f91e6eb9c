//! Replays every input under `tests/fuzz_regressions/` (crashes found by the `run_program` fuzz
//! target in `fuzz/`) through the same procedure as that target. None of them may panic.
//!
//! The procedure lives in `support/fuzz_run.rs`, which the fuzz target includes too.

#[path = "support/fuzz_run.rs"]
mod fuzz_run;

use back_lang::core_builtins;
use fuzz_run::run;
use std::path::Path;

/// Set in the child process that replays one file.
const CHILD_VAR: &str = "BACK_FUZZ_REGRESSION_FILE";
/// Stack of the thread that replays a file. Smaller than the fuzzer's 8 MiB main thread,
/// because the fuzz build's AddressSanitizer frames are several times larger than these.
const STACK: usize = 2 << 20;

fn replay(path: &Path) {
    let data = std::fs::read(path).expect("readable regression input");
    let b = core_builtins();
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(move || run(&b, &data))
        .expect("spawn a thread")
        .join()
        .expect("the input ran without a panic");
}

/// Each file runs in a child process (this test binary again), so that an abort or a stack
/// overflow fails that file only, and every failing file is listed.
#[test]
fn fuzz_regressions_do_not_panic() {
    if let Some(file) = std::env::var_os(CHILD_VAR) {
        replay(Path::new(&file));
        return;
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/fuzz_regressions exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "back"))
        .collect();
    files.sort();
    let exe = std::env::current_exe().expect("the test binary's path");
    let mut failed = vec![];
    for path in &files {
        let out = std::process::Command::new(&exe)
            .args(["--exact", "fuzz_regressions_do_not_panic", "--nocapture", "--test-threads=1"])
            .env(CHILD_VAR, path)
            .output()
            .expect("run the test binary");
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            // The panic line and the message after it, or the stack-overflow line.
            let lines: Vec<&str> = err.lines().collect();
            let why = match lines.iter().position(|l| l.contains("panicked at") || l.contains("overflow")) {
                Some(i) => lines[i..lines.len().min(i + 2)].join(" / "),
                None => "(no panic message)".to_string(),
            };
            failed.push(format!("{} ({}): {why}", path.display(), out.status));
        }
    }
    assert!(failed.is_empty(), "{} of {} fuzz regressions failed:\n{}", failed.len(), files.len(), failed.join("\n"));
}
