//! The interactive REPL (language.md §9): the real `back` binary driven in a pseudo-terminal with
//! `rexpect`. Every test starts its own process with its own `HOME` (so `~/.back_history` lands in
//! a scratch directory) and waits for each prompt before typing, as a person would.
//!
//! The terminal's escape sequences are stripped from the output, so a settled line reads
//! `…typed text\r\nstack: 1 2\r\n\r\rback> `.

#![cfg(unix)]

use rexpect::process::WaitStatus;
use rexpect::session::{spawn_with_options, Options, PtySession};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

/// Generous: a working REPL answers in well under a second, so this only matters when it hangs.
const TIMEOUT_MS: u64 = 10_000;
const PROMPT: &str = "back> ";
const CONT_PROMPT: &str = "....> ";

/// A scratch `HOME`, removed when the test ends.
struct Home(PathBuf);

impl Home {
    fn new(name: &str) -> Home {
        let dir = std::env::temp_dir().join(format!("back-repl-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the scratch HOME");
        Home(dir)
    }

    fn history(&self) -> PathBuf {
        self.0.join(".back_history")
    }
}

impl Drop for Home {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

struct Repl {
    s: PtySession,
    /// Everything read so far, for failure messages.
    seen: String,
    /// The prompt `prompt()` waits for.
    prompt: String,
}

impl Repl {
    /// Starts `back` in a terminal and waits for its first prompt.
    fn start(home: &Path) -> Repl {
        Repl::start_with(home, &[], PROMPT)
    }

    /// Starts `back ARGS…` in a terminal and waits for `prompt`.
    fn start_with(home: &Path, args: &[&str], prompt: &str) -> Repl {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_back"));
        cmd.args(args).env("HOME", home).env("TERM", "xterm").env_remove("BACK_PATH").current_dir(home);
        let opts = Options::new().timeout_ms(Some(TIMEOUT_MS)).strip_ansi_escape_codes(true);
        let s = spawn_with_options(cmd, opts).expect("spawn back in a pty");
        let mut r = Repl { s, seen: String::new(), prompt: prompt.to_string() };
        r.prompt();
        r
    }

    fn fail(&self, what: &str, e: rexpect::error::Error) -> ! {
        panic!("REPL: expected {what}\n--- error ---\n{e}\n--- output so far ---\n{}", self.seen)
    }

    /// Waits for `needle`; returns the output before it.
    fn expect(&mut self, needle: &str) -> String {
        match self.s.exp_string(needle) {
            Ok(before) => {
                self.seen.push_str(&before);
                self.seen.push_str(needle);
                before
            }
            Err(e) => self.fail(&format!("{needle:?}"), e),
        }
    }

    /// Waits for the regex; returns the output before it and the matched text.
    fn expect_re_split(&mut self, re: &str) -> (String, String) {
        match self.s.exp_regex(re) {
            Ok((before, m)) => {
                self.seen.push_str(&before);
                self.seen.push_str(&m);
                (before, m)
            }
            Err(e) => self.fail(&format!("regex {re:?}"), e),
        }
    }

    /// Waits for the regex; returns the matched text.
    fn expect_re(&mut self, re: &str) -> String {
        self.expect_re_split(re).1
    }

    fn prompt(&mut self) -> String {
        let p = self.prompt.clone();
        self.expect(&p)
    }

    /// Types raw keys (no Enter).
    fn keys(&mut self, k: &str) {
        self.s.send(k).expect("write to the pty");
        self.s.flush().expect("flush the pty");
    }

    /// Types a line and presses Enter.
    fn line(&mut self, text: &str) {
        self.keys(&format!("{text}\r"));
    }

    /// Types a line and waits for its stack report to be exactly `stack:` + `want`, then for
    /// the next prompt.
    fn run(&mut self, text: &str, want: &str) {
        self.line(text);
        self.stack(want);
        self.prompt();
    }

    /// Waits for a line that starts with `text`. (A report that comes late is printed above an
    /// already drawn prompt, after a carriage return rather than a newline.)
    /// Returns the output before it.
    fn expect_line_start(&mut self, text: &str) -> String {
        self.expect_re_split(&format!(r"(?:^|[\r\n]){}", re_escape(text))).0
    }

    /// Waits for the stack report `stack:` + `want` as a whole line.
    fn stack(&mut self, want: &str) {
        self.expect_re(&format!(r"(?:^|[\r\n])stack:{}\r\n", re_escape(&spaced(want))));
    }

    fn ctrl_c(&mut self) {
        self.keys("\x03");
    }

    /// Ctrl-D on an empty line: the REPL must exit with status 0.
    fn ctrl_d_exits_0(mut self) {
        self.keys("\x04");
        if let Err(e) = self.s.exp_eof() {
            self.fail("end of output after Ctrl-D", e);
        }
        match self.s.process().wait() {
            Ok(WaitStatus::Exited(_, code)) => assert_eq!(code, 0, "exit status after Ctrl-D"),
            other => panic!("back did not exit normally after Ctrl-D: {other:?}"),
        }
    }
}

/// `"1 2"` → `" 1 2"`, `""` → `""`: what follows `stack:`.
fn spaced(want: &str) -> String {
    if want.is_empty() {
        String::new()
    } else {
        format!(" {want}")
    }
}

/// Escapes the characters that are special in a regex.
fn re_escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if "\\.+*?()|[]{}^$#&-~".contains(c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

fn pause(ms: u64) {
    std::thread::sleep(Duration::from_millis(ms));
}

// 1. ---------------------------------------------------------------------------------------------

#[test]
fn a_line_runs_and_the_stack_is_shown() {
    let home = Home::new("line");
    let mut r = Repl::start(&home.0);
    r.run("1 2 +", "3");
    // The next line lands on the same machine, on top of the old stack.
    r.run("10 \"a\"", "3 10 \"a\"");
    r.run("", "3 10 \"a\"");
    r.ctrl_d_exits_0();
}

// 2. ---------------------------------------------------------------------------------------------

#[test]
fn incomplete_input_asks_for_a_continuation_line() {
    let home = Home::new("cont");
    let mut r = Repl::start(&home.0);
    r.line("( 1 2");
    let before = r.expect(CONT_PROMPT);
    assert!(
        !before.contains("stack:") && !before.contains("error"),
        "an incomplete line is neither run nor reported: {before:?}"
    );
    r.run("3 )", "( 1 2 3 )");
    // Several continuation lines, and an unterminated string.
    r.line("[ 1");
    r.expect(CONT_PROMPT);
    r.line("2");
    r.expect(CONT_PROMPT);
    r.run("3 ]", "( 1 2 3 ) ( 1 2 3 )");
    r.line("\"ab");
    r.expect(CONT_PROMPT);
    r.run("cd\"", "( 1 2 3 ) ( 1 2 3 ) \"ab\\ncd\"");
    r.ctrl_d_exits_0();
}

// 3. ---------------------------------------------------------------------------------------------

#[test]
fn help_for_builtins_and_defined_words() {
    let home = Home::new("help");
    let mut r = Repl::start(&home.0);
    r.line("( dup ) help");
    r.expect_line_start("dup ( x -- x x ): ");
    r.stack("");
    r.prompt();
    r.run("( 1 + ) \"Add one\" \"inc1\" define", "");
    r.line("( inc1 ) help");
    r.expect_line_start("inc1: Add one\r\n");
    r.stack("");
    r.prompt();
    r.run("41 inc1", "42");
    r.ctrl_d_exits_0();
}

// 4. ---------------------------------------------------------------------------------------------

#[test]
fn tab_completes_builtins_and_variables() {
    let home = Home::new("tab");
    let mut r = Repl::start(&home.0);
    // A builtin: the completed word is really in the line (it runs).
    r.keys("( 7 ) 2 repli\t");
    r.expect("replicateWord");
    r.line("");
    r.stack("7 7");
    r.prompt();
    // A variable stored earlier.
    r.run("clearStacks", "");
    r.run("5 \"myvariable\" store", "");
    r.keys("myvar\t");
    r.expect("myvariable");
    r.line("");
    r.stack("5");
    r.prompt();
    r.ctrl_d_exits_0();
}

// 5. ---------------------------------------------------------------------------------------------

#[test]
fn ctrl_c_interrupts_a_running_program() {
    let home = Home::new("ctrlc");
    let mut r = Repl::start(&home.0);
    r.run("7 8", "7 8");
    r.line("( 1 ) ( ) whileCollapsed");
    // The loop never ends: the stack is shown after 100 ms, and the prompt comes back.
    r.expect_line_start("stack: 7 8");
    r.prompt();
    pause(300);
    r.ctrl_c();
    r.expect("interrupted\r\n");
    r.prompt();
    // The data stack is intact. The interrupt may land between the loop's condition and its
    // test, leaving the condition's `1` on top, and `depth` resumes the loop (any new line does,
    // §4.2), which may show the next condition's `1` as well.
    r.line("depth");
    r.expect_re(r"[\r\n]stack: 7 8 (2|1 3)( 1)?\r\n");
    r.prompt();
    r.run("clearStacks", "");
    // Nothing is left running: the machine is idle and answers at once.
    r.run("depth", "0");
    r.run("1 2 +", "0 3");
    r.ctrl_d_exits_0();
}

#[test]
fn ctrl_c_right_after_enter_interrupts_too() {
    // Ctrl-C pressed just after Enter, before the stack is shown and the prompt is back: the
    // editor is not reading then, so the terminal turns it into a signal. It must interrupt all
    // the same. (It is sent a moment after the Enter: see `typeahead_is_kept` for why.)
    let home = Home::new("ctrlc2");
    let mut r = Repl::start(&home.0);
    r.line("( 1 ) ( ) whileCollapsed");
    pause(30);
    r.ctrl_c();
    r.expect("interrupted\r\n");
    r.prompt();
    r.run("clearStacks", "");
    r.run("5", "5");
    r.ctrl_d_exits_0();
}

#[test]
fn ctrl_c_when_idle_clears_the_line_and_a_continuation() {
    let home = Home::new("ctrlc3");
    let mut r = Repl::start(&home.0);
    r.keys("1 2");
    r.expect("1 2");
    r.ctrl_c();
    r.prompt();
    r.run("3", "3");
    r.line("( 4");
    r.expect(CONT_PROMPT);
    r.ctrl_c();
    r.prompt();
    r.run("5", "3 5");
    r.ctrl_d_exits_0();
}

// 6. ---------------------------------------------------------------------------------------------

#[test]
fn errors_are_reported_and_pause_the_machine() {
    let home = Home::new("error");
    let mut r = Repl::start(&home.0);
    r.line("1 foo 2");
    let before = r.expect_line_start("error: unknown word `foo`");
    assert!(!before.contains("stack:"), "the error comes before the stack: {before:?}");
    // Paused: the stack line shows the data stack and then what is left to run.
    let rest = r.expect_line_start("stack: 1");
    assert!(rest.contains("<repl1>:1:3"), "error location: {rest:?}");
    let tail = r.expect("\r\n");
    assert!(tail.is_empty() || tail.contains('2'), "paused stack line: {tail:?}");
    r.prompt();
    // An empty line resumes the paused machine.
    r.run("", "1 2");
    // A compile error changes nothing and is reported.
    r.line("1 ]");
    r.expect("unmatched `]`");
    r.prompt();
    r.run("", "1 2");
    r.ctrl_d_exits_0();
}

// 7. ---------------------------------------------------------------------------------------------

#[test]
fn repl_commands_and_ctrl_d() {
    let home = Home::new("commands");
    let mut r = Repl::start(&home.0);
    r.line(":help");
    let help = r.prompt();
    for needle in [":disasm", ":stacks", ":quit", "help"] {
        assert!(help.contains(needle), ":help mentions {needle}: {help:?}");
    }

    r.line(":disasm 1 2 +");
    let listing = r.prompt();
    let ops: Vec<&str> = listing
        .lines()
        .skip(1) // the echoed command
        .map(str::trim)
        .filter(|l| l.split_whitespace().next().is_some_and(|w| w.parse::<u32>().is_ok()))
        .collect();
    assert!(
        ops.len() == 3 && ops[0].starts_with('0') && ops[2].starts_with('2'),
        ":disasm 1 2 + lists three ops numbered 0..2: {listing:?}"
    );
    // It was only disassembled, not run.
    r.run("depth", "0");

    r.line(":disasm ( 1");
    let bad = r.prompt();
    assert!(bad.contains("incomplete"), "bad :disasm program: {bad:?}");

    r.run("clearStacks", "");
    r.run("1 2", "1 2");
    r.line(":stacks");
    r.expect_line_start("data: 1 2\r\n");
    r.expect("call:");
    r.prompt();

    r.line(":nonsense");
    let unknown = r.prompt();
    assert!(unknown.contains("unknown REPL command"), "unknown command: {unknown:?}");
    r.run("3", "1 2 3");
    r.ctrl_d_exits_0();
}

#[test]
fn quit_command_exits_0() {
    let home = Home::new("quit");
    let mut r = Repl::start(&home.0);
    r.run("1", "1");
    r.line(":quit");
    if let Err(e) = r.s.exp_eof() {
        r.fail("end of output after :quit", e);
    }
    match r.s.process().wait() {
        Ok(WaitStatus::Exited(_, code)) => assert_eq!(code, 0, "exit status after :quit"),
        other => panic!("back did not exit normally after :quit: {other:?}"),
    }
}

// 8. ---------------------------------------------------------------------------------------------

#[test]
fn history_is_kept_in_home() {
    let home = Home::new("history");
    let mut r = Repl::start(&home.0);
    r.run("1 2 +", "3");
    r.line("( 4");
    r.expect(CONT_PROMPT);
    r.run("5 )", "3 ( 4 5 )");
    r.line(":help");
    r.prompt();
    r.run("( 6 7 ) size", "3 ( 4 5 ) 2");
    r.ctrl_d_exits_0();

    let text = std::fs::read_to_string(home.history()).expect("~/.back_history was written");
    let lines: Vec<&str> = text.lines().collect();
    for want in ["1 2 +", "( 4", "5 )", ":help", "( 6 7 ) size"] {
        assert!(lines.contains(&want), "history has {want:?}: {text:?}");
    }

    // A new session reads it back: Up recalls the last line.
    let mut r = Repl::start(&home.0);
    r.keys("\x1b[A");
    r.expect("( 6 7 ) size");
    r.line("");
    r.stack("2");
    r.prompt();
    r.ctrl_d_exits_0();
}

// 9. ---------------------------------------------------------------------------------------------

#[test]
fn a_running_while_loop_goes_on_while_the_user_types() {
    let home = Home::new("while");
    let mut r = Repl::start(&home.0);
    r.line("0 \"n\" store ( 1 ) ( n 1 + \"n\" store ) while");
    r.expect_line_start("stack:");
    r.prompt();
    // A new line runs on top of the loop, which has counted past 0 by now.
    r.line("n 0 >");
    r.expect_re(r"[\r\n]stack: 1[ \r]");
    r.prompt();
    // ... and the loop still counts: two looks at `n`, a moment apart, differ.
    let first = read_last_n(&mut r);
    pause(200);
    let second = read_last_n(&mut r);
    assert!(second > first, "n went on counting: {first} then {second}");
    r.ctrl_c();
    r.expect("interrupted\r\n");
    r.prompt();
    r.run("clearStacks", "");
    r.run("n 0 >", "1");
    r.ctrl_d_exits_0();
}

/// Runs `n` and returns the number it pushed (the top of the shown stack).
fn read_last_n(r: &mut Repl) -> i64 {
    r.line("n");
    let m = r.expect_re(r"[\r\n]stack:[^\r\n]*\r\n");
    r.prompt();
    m.split_whitespace()
        .last()
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("a number on top of the stack: {m:?}"))
}

// Typeahead (needs rustyline's `buffer-redux` feature, on in the workspace) -----------------------

#[test]
fn typeahead_is_kept() {
    // Lines typed faster than the REPL answers (not pasted: a terminal brackets a paste, and
    // that arrives as one multi-line entry) must all run.
    let home = Home::new("typeahead");
    let mut r = Repl::start(&home.0);
    r.keys("1\r2\r3\r");
    r.stack("1");
    r.stack("1 2");
    r.stack("1 2 3");
    r.prompt();
    r.ctrl_d_exits_0();
}

#[test]
fn a_bracketed_paste_of_several_lines_is_one_entry() {
    let home = Home::new("paste");
    let mut r = Repl::start(&home.0);
    r.keys("\x1b[200~1 2\r3\x1b[201~\r");
    r.stack("1 2 3");
    r.prompt();
    r.ctrl_d_exits_0();
}

// The standard library in the REPL ---------------------------------------------------------------

#[test]
fn library_words_are_there_with_help_and_completion() {
    let home = Home::new("stdlib");
    let mut r = Repl::start(&home.0);
    r.line("( sortBy ) help");
    r.expect_line_start("sortBy: ( l key -- l' ) ");
    r.stack("");
    r.prompt();
    // `flatt` only completes to the library's `flatten`.
    r.keys("( ( 1 2 ) 3 ) flatt\t");
    r.expect("flatten");
    r.line("");
    r.stack("( 1 2 3 )");
    r.prompt();
    // A library word fails where it was called, with the stack as it was.
    r.line("clearData 5 reverse");
    r.expect_line_start("error: `reverse` expected a list, found 5");
    r.expect_line_start(" --> <repl");
    r.stack("5");
    r.prompt();
    r.ctrl_d_exits_0();
}

#[test]
fn robot_machines_name_the_prompt_switch_with_machine_and_ctrl_c_is_the_estop() {
    // robots.md §2.1 and §5.2 on a simulated Baxter: two machines, one focused.
    let home = Home::new("robots");
    let mut r = Repl::start_with(&home.0, &["--robot", "baxter", "--fast"], "baxter_left> ");
    r.run("machineName", "\"baxter_left\"");
    r.line(":machine baxter_right");
    r.expect("talking to baxter_right");
    r.prompt = "baxter_right> ".into();
    r.prompt();
    r.run("machineName", "\"baxter_right\"");
    // A wait that would take a minute: Ctrl-C holds every robot and pauses every machine.
    r.line("1 simBlock 0.1 setGridSize xUp waitUntilAtCurrentPosition");
    std::thread::sleep(Duration::from_millis(300));
    r.ctrl_c();
    r.expect("E-STOP");
    r.line("xUp");
    r.expect("e-stop is engaged; run `estopReset` first");
    r.prompt();
    r.line("clearStacks");
    r.prompt();
    r.run("estopReset 0 simBlock 1", "1");
    r.ctrl_d_exits_0();
}

// ROS 2 -----------------------------------------------------------------------------------------

#[cfg(feature = "ros2")]
#[test]
fn back_remote_completes_words_from_the_remote_machine() {
    let home = Home::new("remote");
    let domain = back_robots::ros2::test_domain().to_string();
    let mut served = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--serve", "--domain", &domain])
        .env("HOME", &home.0)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("a served machine");
    let mut r = Repl::start_with(&home.0, &["remote", "baxter_left", "--domain", &domain], "baxter_left@remote> ");
    // A builtin of the remote machine.
    r.keys("0.02 setGridSize xU\t");
    r.expect("xUp");
    r.line("");
    r.expect("stack:");
    r.prompt();
    // A variable made over there: its name comes back in the state's word list.
    r.line("5 \"remoteVariable\" store");
    r.expect("stack:");
    r.prompt();
    std::thread::sleep(Duration::from_millis(300));
    r.keys("remoteVar\t");
    r.expect("remoteVariable");
    r.line("");
    r.expect("stack: 5");
    r.prompt();
    r.line(":quit");
    let _ = served.kill();
    let _ = served.wait();
}
