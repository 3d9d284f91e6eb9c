//! `back test`: the per-test lines, the closing count, exit statuses, isolation, timeouts and
//! the default folders. The fixture folder fails on purpose; its transcript is pinned by insta.

mod common;

use common::{scratch, text};
use std::process::{Command, Output};

fn back_test(args: &[&str], dir: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_back")).arg("test").args(args).current_dir(dir).output().expect("back runs")
}

fn repo() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn one_line_per_test_and_the_count_last() {
    let o = back_test(&["tests/fixtures/back_test"], &repo());
    assert_eq!(o.status.code(), Some(1), "a failure makes the exit status 1");
    let out = text(&o.stdout);
    assert_eq!(out.lines().last(), Some("7 passed, 6 failed"));
    insta::assert_snapshot!("back_test_fixture", out);
}

#[test]
fn all_passing_exits_0_and_a_missing_path_exits_2() {
    let d = scratch("pass");
    std::fs::write(d.join("ok.back"), "\"one\" ( 1 1 assertEq ) test \"two\" ( 2 sq 4 assertEq ) test").expect("file");
    let o = back_test(&["ok.back"], &d);
    assert_eq!(text(&o.stdout), "ok one\nok two\n2 passed, 0 failed\n");
    assert_eq!(o.status.code(), Some(0));
    let o = back_test(&["nowhere"], &d);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("nowhere"));
}

#[test]
fn default_folders_are_tests_back_and_stdlib_tests() {
    let d = scratch("defaults");
    std::fs::create_dir_all(d.join("tests/back/deeper")).expect("dirs");
    std::fs::create_dir_all(d.join("stdlib/tests")).expect("dirs");
    std::fs::write(d.join("tests/back/deeper/a.back"), "\"from tests/back\" ( ) test").expect("file");
    std::fs::write(d.join("stdlib/tests/b.back"), "\"from stdlib/tests\" ( ) test").expect("file");
    std::fs::write(d.join("tests/back/notes.txt"), "not a test file").expect("file");
    let o = back_test(&[], &d);
    assert_eq!(text(&o.stdout), "ok from tests/back\nok from stdlib/tests\n2 passed, 0 failed\n");
    let empty = scratch("empty");
    let o = back_test(&[], &empty);
    assert_eq!(text(&o.stdout), "0 passed, 0 failed\n");
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn a_test_that_never_ends_times_out_and_the_next_one_runs() {
    let d = scratch("timeout");
    std::fs::write(d.join("t.back"), "\"forever\" ( ( 1 ) ( ) whileCollapsed ) test \"after\" ( 1 1 assertEq ) test")
        .expect("file");
    let o = back_test(&["--timeout", "0.3", "t.back"], &d);
    assert_eq!(text(&o.stdout), "FAIL forever: timed out after 0.3 s\nok after\n1 passed, 1 failed\n");
    let o = back_test(&["--timeout", "zero", "t.back"], &d);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn filter_runs_only_the_tests_whose_name_matches() {
    let d = scratch("filter");
    std::fs::write(d.join("f.back"), "\"sort numbers\" ( ) test \"sort strings\" ( ) test \"zip\" ( ) test")
        .expect("file");
    let o = back_test(&["--filter", "sort", "f.back"], &d);
    assert_eq!(text(&o.stdout), "ok sort numbers\nok sort strings\n2 passed, 0 failed\n");
    let o = back_test(&["--filter"], &d);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn verbose_shows_the_rendered_error() {
    let d = scratch("verbose");
    std::fs::write(d.join("v.back"), "\"bad\" ( ( ) last ) test").expect("file");
    let o = back_test(&["-v", "v.back"], &d);
    let err = text(&o.stderr);
    assert!(err.contains("error: `last` of an empty list") && err.contains(" --> v.back:1:13"), "{err}");
}

#[test]
fn the_repository_back_tests_pass() {
    let o = back_test(&[], &repo());
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(out.lines().last().is_some_and(|l| l.ends_with(" passed, 0 failed")), "{out}");
}

#[test]
fn robot_test_files_run_on_a_fresh_simulated_robot_per_file() {
    // robots.md §10 tests written in Back (see the files for which), on `baxter_left`.
    let o = back_test(&["--robot", "baxter_left", "robots/tests/back/baxter_left"], &repo());
    let out = text(&o.stdout);
    assert!(!out.contains("FAIL"), "{out}{}", text(&o.stderr));
    assert_eq!(out.lines().last(), Some("23 passed, 0 failed"), "{out}");
    assert_eq!(o.status.code(), Some(0));
    // A failing assertion on a robot machine is reported like any other.
    let d = scratch("robot_fail");
    std::fs::write(
        d.join("t.back"),
        "\"moved\" ( 0.1 setGridSize xUp waitUntilAtCurrentPosition truePose beeHome assertEq ) test",
    )
    .expect("file");
    let o = back_test(&["--robot", "baxter_left", "t.back"], &d);
    assert!(text(&o.stdout).starts_with("FAIL moved: `assertEq` failed: got "), "{}", text(&o.stdout));
    assert_eq!(o.status.code(), Some(1));
}
