//! The REPL (§9): rustyline on the main thread; the machine ticks on its own thread, so a
//! running loop goes on while the user types and a new line lands on top of it (§4.2).

use crate::cli::Options;
use crate::machine::{builtins, new_machine};
use back_lang::{disassemble_program, Builtins, Tick, Value, Vm};
use back_robots::words::RobotSession;
use rustyline::completion::{Completer, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::DefaultHistory;
use rustyline::validate::Validator;
use rustyline::{Context, Editor, ExternalPrinter, Helper};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Where program output and reports go: above the prompt when rustyline can, else stdout.
pub(crate) type Printer = Arc<Mutex<Option<Box<dyn ExternalPrinter + Send>>>>;

pub(crate) fn show(printer: &Printer, text: String) {
    if text.is_empty() {
        return;
    }
    let mut p = match printer.lock() {
        Ok(p) => p,
        Err(e) => e.into_inner(),
    };
    // Always end with a newline: rustyline's printer adds one only while it is reading a line
    // (raw mode); between lines it writes the text as it is, and the next prompt (which starts
    // with "\r, clear line") would then erase an unterminated last line.
    let text = if text.ends_with('\n') { text } else { text + "\n" };
    match p.as_mut() {
        Some(ext) => {
            let _ = ext.print(text);
        }
        None => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            let _ = out.flush();
        }
    }
}

/// The machine's output sink: collects bytes and shows them at each flush (end of tick). With
/// several machines, lines of one that is not focused carry its name.
struct PrinterSink {
    buf: Vec<u8>,
    printer: Printer,
    tag: Option<(String, Focus)>,
}

/// The focused machine's name (the prompt), shared by the editor and the machine thread.
type Focus = Arc<Mutex<String>>;

impl Write for PrinterSink {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.buf.extend_from_slice(b);
        Ok(b.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if !self.buf.is_empty() {
            let text = String::from_utf8_lossy(&std::mem::take(&mut self.buf)).into_owned();
            let text = match &self.tag {
                Some((name, focus)) if focus.lock().map(|f| *f != *name).unwrap_or(true) => {
                    text.lines().map(|l| format!("[{name}] {l}\n")).collect()
                }
                _ => text,
            };
            show(&self.printer, text);
        }
        Ok(())
    }
}

enum ToVm {
    /// A line (or joined continuation lines) with its entry number.
    Line(String, u64),
    Stacks,
    /// `:machine NAME`.
    Focus(String),
}

/// What the machine thread drives: one machine, or the robot machines with their simulator.
enum Host {
    One(Box<Vm>),
    Robots { s: Box<RobotSession>, started: Instant, sim0: f64, estop: Arc<AtomicBool>, focus: Focus },
}

impl Host {
    fn vm(&mut self) -> &mut Vm {
        match self {
            Host::One(vm) => vm,
            Host::Robots { s, .. } => s.focused(),
        }
    }

    /// One slice: a tick of the machine, or a scheduler round with the world paced to wall time
    /// (§2.2). Robot machines' errors are shown here; the tick says whether work is left.
    fn tick(&mut self, printer: &Printer) -> Tick {
        match self {
            Host::One(vm) => vm.tick(),
            Host::Robots { s, started, sim0, .. } => {
                let focus = s.machines[s.focus].name().to_string();
                for e in s.round() {
                    show(printer, crate::robots::event_text(&e, &focus));
                }
                for vm in &mut s.machines {
                    vm.flush();
                }
                // The loop sleeps on the `Waiting` below until the next tick is due.
                let _ = s.pace(started.elapsed().as_secs_f64() + *sim0);
                if s.busy() {
                    Tick::Waiting(s.time() + back_robots::sim::DT)
                } else {
                    // The world keeps its wall-time pace while nothing runs.
                    *sim0 = s.time();
                    *started = Instant::now();
                    Tick::Idle
                }
            }
        }
    }

    /// Whether the machines are on the ROS 2 graph: then rounds run even while the REPL waits,
    /// so programs from other processes arrive.
    fn serving(&self) -> bool {
        matches!(self, Host::Robots { s, .. } if s.serving())
    }

    fn set_focus(&mut self, name: &str) -> String {
        match self {
            Host::One(_) => "`:machine` needs robot machines (start with --robot or --config)".into(),
            Host::Robots { s, focus, .. } => match s.machine_index(name) {
                Some(i) => {
                    s.focus = i;
                    if let Ok(mut f) = focus.lock() {
                        *f = name.to_string();
                    }
                    format!("talking to {name}")
                }
                None => {
                    let names: Vec<&str> = s.machines.iter().map(|m| m.name()).collect();
                    format!("no machine named `{name}` (machines: {})", names.join(", "))
                }
            },
        }
    }
}

enum FromVm {
    /// The submission compiled (`None`) or not (rendered error, incomplete?).
    Compiled(Option<(String, bool)>),
    /// Idle, paused or 100 ms passed: the stack line to show.
    Settled(String),
}

/// Shared with the editor's completer: builtin names and the machine's current variables.
struct Names {
    builtins: Vec<String>,
    vars: Mutex<Vec<String>>,
}

struct BackHelper {
    names: Arc<Names>,
}

impl Completer for BackHelper {
    type Candidate = Pair;

    fn complete(&self, line: &str, pos: usize, _: &Context<'_>) -> rustyline::Result<(usize, Vec<Pair>)> {
        let vars = self.names.vars.lock().map(|v| v.clone()).unwrap_or_default();
        Ok(complete_word(self.names.builtins.iter().chain(vars.iter()), line, pos))
    }
}

/// The words among `names` that complete the word before `pos`: where it starts, and the
/// candidates in order (the REPL and `back remote` share it).
pub(crate) fn complete_word<'a>(names: impl Iterator<Item = &'a String>, line: &str, pos: usize) -> (usize, Vec<Pair>) {
    let start = line[..pos].rfind(char::is_whitespace).map_or(0, |i| i + 1);
    let prefix = &line[start..pos];
    if prefix.is_empty() {
        return (start, vec![]);
    }
    let mut c: Vec<&str> = names.map(String::as_str).filter(|n| n.starts_with(prefix)).collect();
    c.sort_unstable();
    c.dedup();
    (start, c.into_iter().map(|n| Pair { display: n.to_string(), replacement: n.to_string() }).collect())
}

impl Hinter for BackHelper {
    type Hint = String;
}
impl Highlighter for BackHelper {}
impl Validator for BackHelper {}
impl Helper for BackHelper {}

/// `stack: 1 2 "a"`, plus the next call-stack items when paused.
fn stack_line(vm: &Vm) -> String {
    let mut s = "stack:".to_string();
    for v in vm.data_stack() {
        s.push(' ');
        s.push_str(&v.short_repr());
    }
    if vm.is_paused() && !vm.is_idle() {
        let next: Vec<Value> = vm.call_stack_display();
        let shown: Vec<String> = next.iter().take(6).map(Value::short_repr).collect();
        s.push_str(&format!("   (paused; next: {}{})", shown.join(" "), if next.len() > 6 { " …" } else { "" }));
    }
    s
}

/// The `:stacks` report: both stacks in full (a huge value cut to a short prefix).
fn stacks_report(vm: &Vm) -> String {
    back_lang::vm::stacks_report(vm.data_stack(), &vm.call_stack_display(), 1 << 20)
}

fn completion_names(b: &Builtins) -> Vec<String> {
    b.all_names().into_iter().map(str::to_string).collect()
}

/// The machine thread's side of the conversation with the editor.
struct Session {
    tx: Sender<FromVm>,
    printer: Printer,
    busy: Arc<AtomicBool>,
    interrupt: Arc<AtomicBool>,
    /// When the stack line of the last line is due (100 ms after it, or when the run stops).
    settle_at: Option<Instant>,
    running: bool,
}

impl Session {
    fn command(&mut self, host: &mut Host, c: ToVm) {
        match c {
            ToVm::Line(text, n) => match host.vm().submit(&format!("<repl{n}>"), &text) {
                Ok(()) => {
                    let _ = self.tx.send(FromVm::Compiled(None));
                    self.settle_at = Some(Instant::now() + Duration::from_millis(100));
                    self.running = true;
                }
                Err(e) => {
                    if !self.running {
                        // The editor marked the machine busy for this line; nothing runs.
                        self.busy.store(false, Ordering::Relaxed);
                        self.interrupt.store(false, Ordering::Relaxed);
                    }
                    let _ = self.tx.send(FromVm::Compiled(Some((e.render(), e.is_incomplete()))));
                }
            },
            ToVm::Stacks => show(&self.printer, stacks_report(host.vm())),
            ToVm::Focus(name) => {
                let msg = host.set_focus(&name);
                show(&self.printer, msg);
            }
        }
    }
}

/// The machine thread: owns the `Vm` (it is not `Send`), ticks it and answers the editor.
fn machine_thread(
    make_host: impl FnOnce(&Printer) -> Result<Host, String>,
    rx: Receiver<ToVm>,
    tx: Sender<FromVm>,
    printer: Printer,
    names: Arc<Names>,
    flag_tx: Sender<Result<Arc<AtomicBool>, String>>,
    busy: Arc<AtomicBool>,
) {
    let mut host = match make_host(&printer) {
        Ok(h) => h,
        Err(e) => {
            let _ = flag_tx.send(Err(e));
            return;
        }
    };
    let interrupt = match &mut host {
        Host::One(vm) => {
            vm.set_output(Box::new(PrinterSink { buf: vec![], printer: printer.clone(), tag: None }));
            vm.interrupt_handle()
        }
        // Ctrl-C with robot machines is the e-stop (robots.md §5.2).
        Host::Robots { estop, .. } => estop.clone(),
    };
    let _ = flag_tx.send(Ok(interrupt.clone()));
    let mut session = Session { tx, printer, busy, interrupt, settle_at: None, running: false };
    // While serving, rounds go on between lines; this is how long to wait for a line first.
    let mut background_wait = Duration::from_millis(10);
    loop {
        let cmd = if session.running {
            match rx.try_recv() {
                Ok(c) => Some(c),
                Err(std::sync::mpsc::TryRecvError::Empty) => None,
                Err(_) => return,
            }
        } else if host.serving() {
            match rx.recv_timeout(background_wait) {
                Ok(c) => Some(c),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => None,
                Err(_) => return,
            }
        } else {
            match rx.recv() {
                Ok(c) => Some(c),
                Err(_) => return,
            }
        };
        if let Some(c) = cmd {
            session.command(&mut host, c);
        }
        if !session.running {
            if host.serving() {
                background_wait = match host.tick(&session.printer) {
                    Tick::Waiting(deadline) => Duration::from_secs_f64((deadline - host.vm().now()).clamp(0.0, 0.01)),
                    Tick::Yielded | Tick::Budget => Duration::ZERO,
                    _ => Duration::from_millis(10),
                };
            }
            continue;
        }
        session.busy.store(true, Ordering::Relaxed);
        // Programs this machine sent itself (`sendProgram`) arrive between ticks (§8).
        if let Host::One(vm) = &mut host {
            for e in vm.deliver_mail() {
                show(&session.printer, e.render());
            }
        }
        let stop = match host.tick(&session.printer) {
            Tick::Idle | Tick::Paused => !host.vm().has_mail(),
            Tick::Yielded | Tick::Budget => false,
            Tick::Waiting(deadline) => {
                // Sleep until the deadline, but wake for a new line.
                let dt = (deadline - host.vm().now()).clamp(0.0, 0.05);
                if let Ok(c) = rx.recv_timeout(Duration::from_secs_f64(dt)) {
                    session.command(&mut host, c);
                }
                false
            }
            Tick::Interrupted => {
                host.vm().flush();
                show(&session.printer, "interrupted".into());
                true
            }
            Tick::Error(e) => {
                host.vm().flush();
                show(&session.printer, e.render());
                true
            }
        };
        if stop {
            session.running = false;
            session.busy.store(false, Ordering::Relaxed);
            // A Ctrl-C that came as the program stopped must not hit the next line.
            session.interrupt.store(false, Ordering::Relaxed);
            if let Ok(mut v) = names.vars.lock() {
                *v = host.vm().variable_names().into_iter().map(str::to_string).collect();
            }
        }
        if let Some(at) = session.settle_at {
            if stop || Instant::now() >= at {
                session.settle_at = None;
                let _ = session.tx.send(FromVm::Settled(stack_line(host.vm())));
            }
        }
    }
}

const REPL_HELP: &str = "\
Type Back code and press Enter; it runs on top of whatever is running.
  ( word ) help       help for a word        :disasm PROGRAM   show bytecode
  :stacks             data and call stacks   :quit (or Ctrl-D)  leave
  :machine NAME       talk to another robot machine (with --robot or --config)
  Ctrl-C              interrupt the running program (or clear the line)";

pub fn main(opts: &Options) -> i32 {
    let b = builtins();
    let names = Arc::new(Names { builtins: completion_names(&b), vars: Mutex::new(vec![]) });
    let mut rl: Editor<BackHelper, DefaultHistory> = match Editor::new() {
        Ok(rl) => rl,
        Err(e) => {
            eprintln!("back: cannot start the line editor: {e}");
            return 2;
        }
    };
    rl.set_helper(Some(BackHelper { names: names.clone() }));
    let history = std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".back_history"));
    if let Some(h) = &history {
        let _ = rl.load_history(h);
    }
    let printer: Printer = Arc::new(Mutex::new(None));
    if let Ok(p) = rl.create_external_printer() {
        if let Ok(mut slot) = printer.lock() {
            *slot = Some(Box::new(p));
        }
    }
    let (to_vm, vm_rx) = channel();
    let (vm_tx, from_vm) = channel();
    let (flag_tx, flag_rx) = channel();
    let busy = Arc::new(AtomicBool::new(false));
    let (p2, n2, b2, builtins2, no_stdlib) = (printer.clone(), names.clone(), busy.clone(), b.clone(), opts.no_stdlib);
    let robot_opts = opts.has_robots().then(|| opts.clone());
    let focus: Focus = Arc::new(Mutex::new(String::new()));
    let focus2 = focus.clone();
    let make_machine = move |printer: &Printer| -> Result<Host, String> {
        let Some(o) = robot_opts else {
            return new_machine(builtins2, no_stdlib).map(|vm| Host::One(Box::new(vm))).map_err(|e| e.render());
        };
        let mut s = crate::robots::session(&o).map_err(|(m, _)| crate::robots::marked("back", &m))?;
        for vm in &mut s.machines {
            let tag = Some((vm.name().to_string(), focus2.clone()));
            vm.set_output(Box::new(PrinterSink { buf: vec![], printer: printer.clone(), tag }));
        }
        crate::robots::serve(&mut s, &o).map_err(|(m, _)| crate::robots::marked("back", &m))?;
        for notice in s.wait_for_robots(crate::robots::ROBOT_WAIT) {
            show(printer, format!("back: {notice}"));
        }
        if let Ok(mut f) = focus2.lock() {
            *f = s.machines[s.focus].name().to_string();
        }
        let sim0 = s.time();
        let estop = s.interrupt_handle();
        Ok(Host::Robots { s: Box::new(s), started: Instant::now(), sim0, estop, focus: focus2 })
    };
    let spawned = std::thread::Builder::new()
        .name("machine".into())
        .stack_size(256 << 20)
        .spawn(move || machine_thread(make_machine, vm_rx, vm_tx, p2, n2, flag_tx, b2));
    if let Err(e) = spawned {
        eprintln!("back: cannot start the machine: {e}");
        return 2;
    }
    let interrupt = match flag_rx.recv() {
        Ok(Ok(f)) => f,
        Ok(Err(msg)) => {
            eprint!("{msg}");
            return 1;
        }
        Err(_) => return 1,
    };
    {
        // Outside the editor's raw mode (while a line settles) Ctrl-C is a signal.
        let (flag, busy) = (interrupt.clone(), busy.clone());
        let _ = ctrlc::set_handler(move || {
            if busy.load(Ordering::Relaxed) {
                flag.store(true, Ordering::Relaxed);
            }
        });
    }
    let mut entry: u64 = 0;
    let mut pending = String::new();
    loop {
        let name = focus.lock().map(|f| f.clone()).unwrap_or_default();
        let prompt = match (pending.is_empty(), name.is_empty()) {
            (true, true) => "back> ".to_string(),
            (true, false) => format!("{name}> "),
            (false, _) => "....> ".to_string(),
        };
        match rl.readline(&prompt) {
            Ok(line) => {
                // Every typed line goes into the history, REPL commands included.
                if !line.trim().is_empty() {
                    let _ = rl.add_history_entry(line.as_str());
                }
                if pending.is_empty() {
                    let t = line.trim();
                    if t == ":quit" || t == ":q" {
                        break;
                    }
                    if t == ":help" {
                        println!("{REPL_HELP}");
                        continue;
                    }
                    if t == ":stacks" {
                        let _ = to_vm.send(ToVm::Stacks);
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                    if let Some(prog) = t.strip_prefix(":disasm") {
                        match disassemble_program(&b, "<disasm>", prog) {
                            Ok(l) => print!("{l}"),
                            Err(e) => eprint!("{}", e.render()),
                        }
                        continue;
                    }
                    if let Some(name) = t.strip_prefix(":machine") {
                        let _ = to_vm.send(ToVm::Focus(name.trim().to_string()));
                        std::thread::sleep(Duration::from_millis(20));
                        continue;
                    }
                    if t.starts_with(':') {
                        eprintln!("unknown REPL command `{t}` (try :help)");
                        continue;
                    }
                }
                let text = if pending.is_empty() { line.clone() } else { format!("{pending}\n{line}") };
                entry += 1;
                // Reports of an earlier line that settled late are shown first.
                while let Ok(FromVm::Settled(s)) = from_vm.try_recv() {
                    show(&printer, s);
                }
                // Busy from now on, so that a Ctrl-C (a signal while the editor is not reading)
                // pressed before the machine's first tick of this line still interrupts it.
                busy.store(true, Ordering::Relaxed);
                if to_vm.send(ToVm::Line(text.clone(), entry)).is_err() {
                    break;
                }
                let compiled = loop {
                    match from_vm.recv() {
                        Ok(FromVm::Settled(s)) => show(&printer, s),
                        other => break other,
                    }
                };
                match compiled {
                    Ok(FromVm::Compiled(None)) => {
                        pending.clear();
                        match from_vm.recv_timeout(Duration::from_millis(500)) {
                            Ok(FromVm::Settled(s)) => show(&printer, s),
                            Ok(FromVm::Compiled(_)) | Err(RecvTimeoutError::Timeout) => {}
                            Err(RecvTimeoutError::Disconnected) => break,
                        }
                    }
                    Ok(FromVm::Compiled(Some((_, true)))) => {
                        entry -= 1;
                        pending = text;
                    }
                    Ok(FromVm::Compiled(Some((msg, false)))) => {
                        pending.clear();
                        show(&printer, msg);
                    }
                    Ok(FromVm::Settled(_)) | Err(_) => break,
                }
            }
            Err(ReadlineError::Interrupted) => {
                if busy.load(Ordering::Relaxed) {
                    interrupt.store(true, Ordering::Relaxed);
                } else {
                    pending.clear();
                }
            }
            Err(ReadlineError::Eof) => break,
            Err(e) => {
                eprintln!("back: {e}");
                break;
            }
        }
    }
    if let Some(h) = &history {
        let _ = rl.save_history(h);
    }
    0
}
