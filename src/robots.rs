//! Robot machines from the command line (robots.md §2.1): `--robot` / `--config` become one
//! machine per config on the simulator, scheduled round robin with the world; program files and
//! `-e` texts run on the focused machine, paced to wall time or lockstep with `--fast`.

use crate::cli::Options;
use crate::machine::{builtins, prepare};
use crate::run::read_input;
use back_robots::config::{config_sources, load_configs, Backend};
use back_robots::words::{scene_for, Event, RobotSession};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The session the options ask for, or the message and exit status to stop with.
pub fn session(opts: &Options) -> Result<RobotSession, (String, i32)> {
    let sources = config_sources(&opts.robots, &opts.configs).map_err(|m| (m, 2))?;
    let backend = match opts.backend.as_deref() {
        None => None,
        Some(b) => Some(Backend::parse(b).ok_or((format!("unknown backend `{b}` (expected sim or ros2)"), 2))?),
    };
    let mut configs = load_configs(&sources, backend, opts.scene.clone())
        .map_err(|errs| (errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n"), 2))?;
    // `--domain` overrides every config's `[ros2] domain_id`.
    if let Some(d) = opts.domain {
        for c in &mut configs {
            c.config.ros2.get_or_insert_default().domain_id = Some(d as u32);
        }
    }
    let scene = scene_for(&configs, opts.scene.as_deref()).map_err(|m| (m, 2))?;
    let no_stdlib = opts.no_stdlib;
    let mut s =
        RobotSession::new(builtins(), &configs, scene, &|vm| prepare(vm, no_stdlib)).map_err(|e| (e.to_string(), 2))?;
    crate::vision_bridge::connect(&mut s, crate::machine::vision()).map_err(|m| (format!("scene: {m}"), 2))?;
    if let Some(f) = &opts.focus {
        s.focus = s.machine_index(f).ok_or_else(|| {
            let names: Vec<&str> = s.machines.iter().map(|m| m.name()).collect();
            (format!("--focus: no machine named `{f}` (machines: {})", names.join(", ")), 2)
        })?;
    }
    Ok(s)
}

/// How long a start waits for the first state of robots driven over ROS 2 (§4.6's fresh-state
/// wait).
pub const ROBOT_WAIT: Duration = Duration::from_secs(5);

/// `--serve` (or a ros2 config): the machines' topics on the ROS 2 graph, on the domain of
/// `--domain` or the configs, on the configs' network (loopback unless they say otherwise).
/// Call after the machines' outputs are set: the console topics tap them.
pub fn serve(s: &mut RobotSession, opts: &Options) -> Result<(), (String, i32)> {
    let ros2_config = s.robots.iter().any(|r| r.borrow().handles.config.backend == Backend::Ros2);
    if !opts.serve && !ros2_config {
        return Ok(());
    }
    #[cfg(feature = "ros2")]
    {
        let first = s.robots.first().map(|r| r.borrow().handles.config.clone());
        let ros2 = first.as_ref().and_then(|c| c.config.ros2.clone()).unwrap_or_default();
        let domain = opts.domain.unwrap_or(ros2.domain_id.unwrap_or(0) as u16);
        let network = back_robots::ros2::NetworkChoice::from_config(ros2.network.as_ref());
        s.serve(domain, &network).map_err(|m| (format!("--serve: {m}"), 2))?;
        let names: Vec<&str> = s.machines.iter().map(|m| m.name()).collect();
        eprintln!("back: serving {} on ROS 2 domain {domain}", names.join(", "));
        Ok(())
    }
    #[cfg(not(feature = "ros2"))]
    Err(("--serve needs `back` built with the `ros2` feature".into(), 2))
}

/// A start-up failure as printed: one `WHO: ` line per error (configs report all of theirs).
pub fn marked(who: &str, message: &str) -> String {
    message.lines().map(|l| format!("{who}: {l}\n")).collect()
}

/// What a round reported, as shown to the user: lines of machines other than the focused one
/// carry their name.
pub fn event_text(e: &Event, focus: &str) -> String {
    let tagged = |name: &str, text: String| if name == focus { text } else { format!("[{name}] {text}") };
    match e {
        Event::MailError(name, e) => tagged(name, e.render()),
        Event::Error(name, e) => tagged(name, e.render()),
        Event::Interrupted(name) => tagged(name, "interrupted\n".into()),
        Event::EStop => "E-STOP: every robot holds and every machine is paused; run `estopReset`, then resume\n".into(),
    }
}

/// Prints what a round reported; returns the status a script run stops with, if any.
pub fn report(events: Vec<Event>, focus: &str) -> Option<i32> {
    let mut stop = None;
    for e in &events {
        eprint!("{}", event_text(e, focus));
        match e {
            Event::Error(name, _) if name == focus => stop = Some(1),
            Event::Interrupted(_) => stop = Some(130),
            _ => {}
        }
    }
    stop
}

/// Paced scheduling: rounds as fast as machines need them, the world stepping whenever wall
/// time passes the next tick (sleeping when every machine is parked).
pub fn run_paced(s: &mut RobotSession, started: Instant, sim0: f64) -> Option<i32> {
    loop {
        let events = s.round();
        let focus = s.machines[s.focus].name().to_string();
        if let Some(code) = report(events, &focus) {
            return Some(code);
        }
        if !s.busy() {
            return None;
        }
        if let Some(wait) = s.pace(started.elapsed().as_secs_f64() + sim0) {
            std::thread::sleep(Duration::from_secs_f64(wait.min(0.01)));
        }
    }
}

/// `back --robot NAME PROG.back …`: the programs run in order on the focused machine.
pub fn run(opts: &Options) -> i32 {
    let mut s = match session(opts) {
        Ok(s) => s,
        Err((m, code)) => {
            eprint!("{}", marked("back", &m));
            return code;
        }
    };
    for vm in &mut s.machines {
        vm.set_output(Box::new(std::io::stdout()));
    }
    if let Err((m, code)) = serve(&mut s, opts) {
        eprint!("{}", marked("back", &m));
        return code;
    }
    for notice in s.wait_for_robots(ROBOT_WAIT) {
        eprintln!("back: {notice}");
    }
    // Ctrl-C is the e-stop (§5.2): every robot holds, every machine pauses, and the run ends.
    let flag = s.interrupt_handle();
    let pressed = Arc::new(AtomicBool::new(false));
    let seen = pressed.clone();
    let _ = ctrlc::set_handler(move || {
        flag.store(true, Ordering::SeqCst);
        seen.store(true, Ordering::SeqCst);
    });
    // Served machines keep wall-time pace (§2.2): other processes talk to them.
    let fast = opts.fast && !s.serving();
    let stopped = |code: Option<i32>| if pressed.load(Ordering::SeqCst) { Some(130) } else { code };
    // Preludes and start programs first.
    if let Some(code) = stopped(settle(&mut s, fast)) {
        return code;
    }
    for input in &opts.inputs {
        let (name, text) = match read_input(input) {
            Ok(t) => t,
            Err(m) => {
                eprintln!("back: {m}");
                return 2;
            }
        };
        let f = s.focus;
        if let Err(e) = s.submit(f, &name, &text) {
            eprint!("{}", e.render());
            return 1;
        }
        if let Some(code) = stopped(settle(&mut s, fast)) {
            return code;
        }
    }
    if opts.stack {
        for v in s.machines[s.focus].data_stack() {
            println!("{}", v.repr());
        }
    }
    0
}

/// Runs until every machine is idle or paused.
fn settle(s: &mut RobotSession, fast: bool) -> Option<i32> {
    if fast {
        loop {
            let events = s.run_stepped(60.0);
            let focus = s.machines[s.focus].name().to_string();
            if let Some(code) = report(events, &focus) {
                return Some(code);
            }
            if !s.busy() {
                return None;
            }
        }
    } else {
        let t = s.time();
        run_paced(s, Instant::now(), t)
    }
}
