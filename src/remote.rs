//! `back remote NAME [--domain N]` (robots.md §8.5): a REPL for a machine of another process.
//! Each line goes to `/back/NAME/program`; the machine's console lines are shown as they
//! arrive, then the data stack of its first state that counts the line, as a `stack:` line;
//! words complete from the state's word list; Ctrl-C sends `/back/estop`.

use crate::repl::{show, Printer};
use back_robots::ros2::{drain, machine_topic, Empty, MachineState, NetworkChoice, RosNode, StringMsg, ESTOP_TOPIC};
use rustyline::completion::{Completer, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::DefaultHistory;
use rustyline::validate::Validator;
use rustyline::{Context, Editor, Helper};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long a line waits for a state that counts it (§8.5).
const STATE_WAIT: Duration = Duration::from_secs(2);
/// How long the client waits at start for the machine's word list.
const WORDS_WAIT: Duration = Duration::from_millis(2500);
/// How long the client waits at start for the machine's program subscriber.
const FIND_WAIT: Duration = Duration::from_secs(10);

/// What the listener thread has heard of the machine.
#[derive(Default)]
struct Heard {
    state: Option<MachineState>,
    words: Vec<String>,
}

struct RemoteHelper {
    heard: Arc<Mutex<Heard>>,
}

impl Completer for RemoteHelper {
    type Candidate = Pair;

    fn complete(&self, line: &str, pos: usize, _: &Context<'_>) -> rustyline::Result<(usize, Vec<Pair>)> {
        let words = self.heard.lock().map(|h| h.words.clone()).unwrap_or_default();
        Ok(crate::repl::complete_word(words.iter(), line, pos))
    }
}

impl Hinter for RemoteHelper {
    type Hint = String;
}
impl Highlighter for RemoteHelper {}
impl Validator for RemoteHelper {}
impl Helper for RemoteHelper {}

/// `back remote` arguments: the machine name and `--domain N`.
fn parse(args: &[String]) -> Result<(String, u16), String> {
    let mut name = None;
    let mut domain = 0;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--domain" => {
                let d = it.next().ok_or("--domain needs a number")?;
                domain = d
                    .parse()
                    .ok()
                    .filter(|&d: &u16| d <= 232)
                    .ok_or(format!("--domain: `{d}` is not a domain id (0 to 232)"))?;
            }
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            s if name.is_none() => name = Some(s.to_string()),
            s => return Err(format!("unexpected argument `{s}`")),
        }
    }
    Ok((name.ok_or("usage: back remote NAME [--domain N]")?, domain))
}

pub fn main(args: &[String]) -> i32 {
    let (name, domain) = match parse(args) {
        Ok(p) => p,
        Err(m) => {
            eprintln!("back remote: {m}");
            return 2;
        }
    };
    let node = match RosNode::new(domain, &NetworkChoice::Loopback) {
        Ok(n) => n,
        Err(m) => {
            eprintln!("back remote: {m}");
            return 1;
        }
    };
    let topics = (|| {
        Ok::<_, String>((
            node.publisher::<StringMsg>(&machine_topic(&name, "program"), 32)?,
            node.subscription::<StringMsg>(&machine_topic(&name, "console"), true)?,
            node.subscription::<MachineState>(&machine_topic(&name, "state"), false)?,
            node.publisher::<Empty>(ESTOP_TOPIC, 1)?,
        ))
    })();
    let (program, console, states, estop) = match topics {
        Ok(t) => t,
        Err(m) => {
            eprintln!("back remote: {m}");
            return 1;
        }
    };
    let mut rl: Editor<RemoteHelper, DefaultHistory> = match Editor::new() {
        Ok(rl) => rl,
        Err(e) => {
            eprintln!("back remote: cannot start the line editor: {e}");
            return 2;
        }
    };
    let heard = Arc::new(Mutex::new(Heard::default()));
    rl.set_helper(Some(RemoteHelper { heard: heard.clone() }));
    let printer: Printer = Arc::new(Mutex::new(None));
    if let Ok(p) = rl.create_external_printer() {
        if let Ok(mut slot) = printer.lock() {
            *slot = Some(Box::new(p));
        }
    }
    // The listener: console lines shown as they come, the last state and word list kept.
    let (h2, p2, stop) = (heard.clone(), printer.clone(), Arc::new(AtomicBool::new(false)));
    let stop2 = stop.clone();
    let console_topic = machine_topic(&name, "console");
    let listener = std::thread::spawn(move || {
        while !stop2.load(Ordering::Relaxed) {
            let (lines, _) = drain(&console, &console_topic);
            if !lines.is_empty() {
                show(&p2, lines.into_iter().map(|m| m.data + "\n").collect());
            }
            let (got, _) = drain(&states, "state");
            if let Ok(mut h) = h2.lock() {
                // Word lists come in some states only: keep the newest one of the batch.
                for s in got {
                    if !s.words.is_empty() {
                        h.words = s.words.clone();
                    }
                    h.state = Some(s);
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    });
    if !node.wait_for_subscriber(&program, FIND_WAIT) {
        eprintln!(
            "back remote: no machine `{name}` on domain {domain} (nobody subscribes to {})",
            machine_topic(&name, "program")
        );
        stop.store(true, Ordering::Relaxed);
        let _ = listener.join();
        return 1;
    }
    let ctrl_c = Arc::new(AtomicBool::new(false));
    let flag = ctrl_c.clone();
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed));
    let count = |h: &Arc<Mutex<Heard>>| h.lock().ok().and_then(|h| h.state.as_ref().map(|s| s.received_programs));
    // A first state, so the first line's count has something to exceed, and the word list
    // (it comes at least once a second) for completion.
    let started = Instant::now();
    let ready = |h: &Arc<Mutex<Heard>>| h.lock().is_ok_and(|h| h.state.is_some() && !h.words.is_empty());
    while !ready(&heard) && started.elapsed() < WORDS_WAIT {
        std::thread::sleep(Duration::from_millis(10));
    }
    let prompt = format!("{name}@remote> ");
    let code = loop {
        match rl.readline(&prompt) {
            Ok(line) => {
                let t = line.trim();
                if t == ":quit" || t == ":q" {
                    break 0;
                }
                if t.is_empty() {
                    continue;
                }
                let _ = rl.add_history_entry(line.as_str());
                let before = count(&heard).unwrap_or(0);
                if let Err(e) = program.publish(StringMsg { data: line.clone() }) {
                    show(&printer, format!("back remote: cannot send: {e:?}"));
                    continue;
                }
                let sent = Instant::now();
                let mut report = None;
                while sent.elapsed() < STATE_WAIT {
                    let h = heard.lock().ok();
                    if let Some(s) = h.as_ref().and_then(|h| h.state.as_ref()).filter(|s| s.received_programs > before)
                    {
                        report = Some(stack_line(s));
                        break;
                    }
                    drop(h);
                    std::thread::sleep(Duration::from_millis(10));
                }
                // Console lines of the same line have had the state's time to arrive.
                std::thread::sleep(Duration::from_millis(50));
                show(&printer, report.unwrap_or_else(|| format!("no state from {name}")));
            }
            Err(ReadlineError::Interrupted) => {
                let _ = estop.publish(Empty::default());
                show(&printer, "sent /back/estop".into());
            }
            Err(ReadlineError::Eof) => break 0,
            Err(e) => {
                eprintln!("back remote: {e}");
                break 1;
            }
        }
        if ctrl_c.swap(false, Ordering::Relaxed) {
            let _ = estop.publish(Empty::default());
            show(&printer, "sent /back/estop".into());
        }
    };
    stop.store(true, Ordering::Relaxed);
    let _ = listener.join();
    code
}

/// `stack: 1 "a"`, as the local REPL shows it, plus `(paused)`.
fn stack_line(s: &MachineState) -> String {
    let mut line = "stack:".to_string();
    for v in &s.data_stack {
        line.push(' ');
        line.push_str(v);
    }
    if s.paused {
        line.push_str("   (paused)");
    }
    line
}
