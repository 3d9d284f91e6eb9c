//! The command-line contract (language.md §9 and the §11.15 rows), driving the real binary.

mod common;

use common::{scratch, text};
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn back(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_back")).args(args).output().expect("runs back")
}

#[test]
fn spec_11_15_rows() {
    let o = back(&["-e", "1 2 +", "--stack"]);
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("3\n", Some(0)));

    let o = back(&["-e", "\"hi\" print 5 6", "--stack"]);
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("hi\n5\n6\n", Some(0)));

    let o = back(&["-e", "1 \"x\" store", "-e", "x x +", "--stack"]);
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("2\n", Some(0)));

    let o = back(&["-e", "1 foo 2", "--stack"]);
    let err = text(&o.stderr);
    assert!(err.starts_with("error: unknown word `foo`"), "{err}");
    assert!(err.contains(" --> <e1>:1:3"), "{err}");
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("1\n", Some(1)));

    let o = back(&["-e", "\"ok\" print 1 2 @"]);
    assert!(text(&o.stderr).starts_with("syntax error: invalid token `@`"));
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("", Some(1)));

    // A machine's mail to itself is delivered between ticks (§8).
    let o = back(&["-e", "\"1 2 +\" \"main\" sendProgram 5", "--stack"]);
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("5\n3\n", Some(0)));

    let o = back(&["-e", "1 pause 2", "--stack"]);
    assert_eq!(text(&o.stderr), "back: paused (1 left to run)\n");
    assert_eq!((text(&o.stdout).as_str(), o.status.code()), ("1\n", Some(0)));
}

#[test]
fn files_and_expressions_run_in_order_and_stop_at_the_first_error() {
    let d = scratch("order");
    let a = d.join("a.back");
    let b = d.join("b.back");
    let c = d.join("c.back");
    std::fs::write(&a, "1 \"x\" store \"a\" print").expect("a");
    std::fs::write(&b, "\"b\" print\nx oops").expect("b");
    std::fs::write(&c, "\"c\" print").expect("c");
    let (a, b, c) = (a.to_str().unwrap_or(""), b.to_str().unwrap_or(""), c.to_str().unwrap_or(""));
    let o = back(&[a, "-e", "\"e\" print", b, c, "--stack"]);
    assert_eq!(text(&o.stdout), "a\ne\nb\n1\n");
    let err = text(&o.stderr);
    assert!(err.starts_with("error: unknown word `oops`"), "{err}");
    assert!(err.contains(&format!(" --> {b}:2:3")), "{err}");
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn stdin_is_a_dash() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["-", "--stack"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn");
    child.stdin.take().expect("stdin").write_all(b"2 3 *\n").expect("write");
    let o = child.wait_with_output().expect("wait");
    assert_eq!(text(&o.stdout), "6\n");
}

#[test]
fn bad_usage_and_unreadable_files_exit_2() {
    assert_eq!(back(&["--bogus"]).status.code(), Some(2));
    assert_eq!(back(&["-e"]).status.code(), Some(2));
    let o = back(&["/nonexistent/prog.back"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("/nonexistent/prog.back"));
}

#[test]
fn help_version_and_reserved_subcommands() {
    let o = back(&["--help"]);
    assert!(text(&o.stdout).contains("usage:"));
    assert_eq!(o.status.code(), Some(0));
    let o = back(&["--version"]);
    assert!(text(&o.stdout).starts_with("back "));
    for args in [&["sim"][..], &["eval", "--frobnicate"], &["eval", "--only", "nothing"]] {
        let o = back(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
    // A file with a subcommand's name runs when given as a path.
    let d = scratch("sub");
    std::fs::write(d.join("eval"), "\"ran\" print").expect("file");
    let p = d.join("eval");
    let o = Command::new(env!("CARGO_BIN_EXE_back")).arg("./eval").current_dir(&d).output().expect("runs");
    assert_eq!(text(&o.stdout), "ran\n", "{}", p.display());
}

#[test]
fn disasm_prints_ops_with_source_lines_and_does_not_run() {
    let o = back(&["--disasm", "-e", "\"no\" print\n( 1 + ) \"f\" store 2 f"]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0));
    assert!(!out.contains("\nno\n"), "the program must not run");
    assert!(out.contains("word print"), "{out}");
    assert!(out.contains("symbol f"), "{out}");
    assert!(out.contains("line 2"), "{out}");
    assert!(out.contains("fast Add"), "nested compound listed: {out}");
}

#[test]
fn waits_sleep_and_output_is_flushed_in_order() {
    let o = back(&["-e", "\"a\" print 0.05 waitForSeconds \"b\" print"]);
    assert_eq!(text(&o.stdout), "a\nb\n");
}

#[test]
fn ctrl_c_interrupts_with_status_130() {
    let child = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["-e", "( 1 ) ( ) whileCollapsed"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().expect("kill");
    let o = child.wait_with_output().expect("wait");
    assert_eq!(text(&o.stderr), "interrupted\n");
    assert_eq!(o.status.code(), Some(130));
}

#[test]
fn import_finds_files_next_to_the_importing_file_and_on_back_path() {
    let d = scratch("import");
    std::fs::create_dir_all(d.join("lib")).expect("lib");
    std::fs::create_dir_all(d.join("other")).expect("other");
    std::fs::write(d.join("lib/main.back"), "\"helper\" import 5 helper print").expect("main");
    std::fs::write(d.join("lib/helper.back"), "( 1 + ) \"helper\" store").expect("helper");
    std::fs::write(d.join("other/far.back"), "\"far\" print").expect("far");
    let main = d.join("lib/main.back");
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .arg(&main)
        .args(["-e", "\"far\" import"])
        .env("BACK_PATH", d.join("other"))
        .output()
        .expect("runs");
    assert_eq!(text(&o.stdout), "6\nfar\n", "{}", text(&o.stderr));
}

#[test]
fn the_rendering_example_of_spec_5_3() {
    let d = scratch("render");
    std::fs::write(d.join("prog.back"), "( 1 \"a\" - ) \"f\" store\n5 f\n").expect("prog");
    let o = Command::new(env!("CARGO_BIN_EXE_back")).arg("prog.back").current_dir(&d).output().expect("runs");
    assert_eq!(
        text(&o.stderr),
        "error: `-` expected two numbers, found 1 and \"a\"\n --> prog.back:1:9\n  |\n1 | ( 1 \"a\" - ) \"f\" store\n  |         ^\n  = in `f`, called at prog.back:2:3\n"
    );
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn the_standard_library_is_loaded_unless_no_stdlib() {
    let o = back(&["--stack", "-e", "( 3 1 2 ) sort"]);
    assert_eq!(text(&o.stdout), "( 1 2 3 )\n");
    let o = back(&["--no-stdlib", "-e", "( 3 1 2 ) sort"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).starts_with("error: unknown word `sort`"), "{}", text(&o.stderr));
}

#[test]
fn vision_eval_prints_its_rows_and_writes_them_as_json() {
    // vision.md §23 test 49, on the quick targets (every family's CI rows are asserted through
    // the same `eval::run_target` in back-vision's `targets.rs`).
    let d = scratch("vision-eval");
    let json = d.join("rows.json");
    let o = back(&["vision-eval", "--tier", "ci", "--only", "T0,T10", "--json", json.to_str().expect("a path")]);
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    let lines: Vec<&str> = out.lines().collect();
    assert!(lines[0].starts_with("id ") && lines[0].ends_with("status"), "{out}");
    let rows: Vec<&str> = lines[2..].to_vec();
    assert_eq!(rows.len(), 10, "{out}");
    assert!(rows[..4].iter().all(|r| r.starts_with("T0 ") && r.ends_with("PASS")), "{out}");
    for (r, id) in rows[4..].iter().zip(["T10a", "T10b", "T10c", "T10d", "T10e", "T10f"]) {
        assert!(r.starts_with(id) && r.ends_with("FULL-ONLY"), "{r}");
    }
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("valid");
    let ids: Vec<&str> = written.as_array().expect("rows").iter().filter_map(|r| r["id"].as_str()).collect();
    assert_eq!(ids.len(), 10);
    assert_eq!((ids[0], ids[9]), ("T0", "T10f"));
    let o = back(&["vision-eval", "--tier", "medium"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("unknown tier `medium`"), "{}", text(&o.stderr));
}

#[test]
fn ros2_options_without_robots_and_bad_subcommand_arguments_exit_2() {
    for args in [&["--serve", "-e", "1"][..], &["--domain", "7"], &["--domain", "300", "--robot", "baxter_left"]] {
        let o = back(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert_eq!(text(&o.stdout), "", "{args:?}: nothing runs");
    }
    for args in [&["sim"][..], &["sim", "--robot", "baxtor"], &["sim", "--bogus"], &["remote"], &["remote", "a", "b"]] {
        let o = back(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(!text(&o.stderr).is_empty(), "{args:?} says why");
    }
}
