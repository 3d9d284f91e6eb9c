//! The command-line contract of language.md §9: options, inputs in order, subcommands.

/// One program input, run in the order given.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    File(String),
    Stdin,
    /// The text of the n-th `-e` (source name `<eN>`).
    Expr(usize, String),
}

#[derive(Clone, Debug, Default)]
pub struct Options {
    pub inputs: Vec<Input>,
    pub stack: bool,
    pub no_stdlib: bool,
    /// `--robot NAME` (a set or a shipped config), in order.
    pub robots: Vec<String>,
    /// `--config FILE`, in order.
    pub configs: Vec<String>,
    pub backend: Option<String>,
    pub scene: Option<String>,
    pub focus: Option<String>,
    /// `--fast`: the sim clock runs as fast as possible (lockstep).
    pub fast: bool,
    /// `--serve`: the machines' topics on the ROS 2 graph (robots.md §8.3).
    pub serve: bool,
    /// `--domain N`: the ROS 2 domain id (default: the configs' `[ros2] domain_id`, else 0).
    pub domain: Option<u16>,
}

impl Options {
    /// Whether robot machines are asked for.
    pub fn has_robots(&self) -> bool {
        !self.robots.is_empty() || !self.configs.is_empty()
    }
}

#[derive(Debug)]
pub enum Command {
    Repl(Options),
    Run(Options),
    Disasm(Options),
    Test(Vec<String>),
    Config(Vec<String>),
    /// `back eval …`: the dissertation's programs end to end on simulated robots.
    Eval(Vec<String>),
    /// `back vision-eval …`: the light-field acceptance evaluation (vision.md §22).
    VisionEval(Vec<String>),
    /// `back sim --config FILE …`: the simulator as a ROS 2 node (robots.md §8.5).
    Sim(Vec<String>),
    /// `back remote NAME …`: a REPL for a machine of another process (robots.md §8.5).
    Remote(Vec<String>),
    Help,
    Version,
}

pub const HELP: &str = "\
back — the Back robot language

usage:
  back                         start the REPL
  back FILE.back [MORE …]      run files in order on one machine (`-` reads stdin)
  back -e 'PROGRAM' [-e …]     run program text (files and -e mix, in order)
  back --disasm FILE|-e PROG   print the bytecode instead of running
  back test [PATHS]            run the Back test files under PATHS (default tests/back
                               and stdlib/tests): one line per test, then `N passed, N failed`
                               options: --timeout SECS (per test, default 60), --verbose,
                               --filter TEXT (only tests whose name contains TEXT);
                               --robot NAME / --config FILE [--scene S] [--focus M]: each file
                               on a fresh simulated robot (lockstep), on the focused machine

  back eval [--quick] [--seed N] [--out DIR] [--only NAME,…]
                               the dissertation's programs on simulated robots, each figure
                               measured against the simulator's truth (exit 1 when one fails)
  back vision-eval [--tier ci|full] [--only T4,T7] [--seed N] [--json FILE] [--strict-perf]
                               the light-field acceptance targets T0–T10, one row each
                               (exit 1 when a gating target fails)

robots (robots.md §2.1):
  back --robot NAME [PROG …]   one machine per config of NAME (baxter, pr2, aibo, pidrone,
                               ardrone, or a shipped config such as baxter_left), on the simulator
  back --config FILE [PROG …]  the same from config files (repeat --config for more)
  back config show --robot NAME | --config FILE …   print the resolved configs as TOML
  back sim --config FILE … [--robot NAME] [--scene FILE] [--domain N] [--test-hooks]
                               the simulator of those configs as a ROS 2 node (SIGINT stops it)
  back remote NAME [--domain N]  a REPL for machine NAME of another process, over ROS 2
  robot options: --backend sim|ros2, --scene FILE, --focus NAME, --fast (lockstep sim clock),
                 --serve (the machines' topics on ROS 2, robots.md §8.3), --domain N (ROS 2 domain)

options:
  --stack        after the run, print the data stack to stdout, one repr per line
  --no-stdlib    start a bare machine without the standard library
  --help         this text
  --version      the version

exit status: 0 ok (or paused), 1 runtime or compile error, 2 bad usage, 130 interrupted
";

pub fn parse(args: Vec<String>) -> Result<Command, String> {
    let rest = || args[1..].to_vec();
    match args.first().map(String::as_str) {
        Some("test") => return Ok(Command::Test(rest())),
        Some("config") => return Ok(Command::Config(rest())),
        Some("eval") => return Ok(Command::Eval(rest())),
        Some("vision-eval") => return Ok(Command::VisionEval(rest())),
        Some("remote") => return Ok(Command::Remote(rest())),
        Some("sim") => return Ok(Command::Sim(rest())),
        _ => {}
    }
    let mut opts = Options::default();
    let mut disasm = false;
    let mut exprs = 0;
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-e" | "--eval" => {
                let text = it.next().ok_or("-e needs a program")?;
                exprs += 1;
                opts.inputs.push(Input::Expr(exprs, text));
            }
            "--stack" => opts.stack = true,
            "--disasm" => disasm = true,
            "--no-stdlib" => opts.no_stdlib = true,
            "--robot" => opts.robots.push(it.next().ok_or("--robot needs a name")?),
            "--config" => opts.configs.push(it.next().ok_or("--config needs a file")?),
            "--backend" => opts.backend = Some(it.next().ok_or("--backend needs sim or ros2")?),
            "--scene" => opts.scene = Some(it.next().ok_or("--scene needs a file")?),
            "--focus" => opts.focus = Some(it.next().ok_or("--focus needs a machine name")?),
            "--fast" => opts.fast = true,
            "--serve" => opts.serve = true,
            "--domain" => {
                let d = it.next().ok_or("--domain needs a number")?;
                opts.domain = Some(
                    d.parse()
                        .ok()
                        .filter(|&d: &u16| d <= 232)
                        .ok_or(format!("--domain: `{d}` is not a domain id (0 to 232)"))?,
                );
            }
            "-h" | "--help" => return Ok(Command::Help),
            "-V" | "--version" => return Ok(Command::Version),
            "-" => opts.inputs.push(Input::Stdin),
            s if s.starts_with('-') => return Err(format!("unknown option `{s}`")),
            _ => opts.inputs.push(Input::File(a)),
        }
    }
    Ok(if disasm {
        if opts.inputs.is_empty() {
            return Err("--disasm needs a file or -e program".into());
        }
        Command::Disasm(opts)
    } else if opts.inputs.is_empty() {
        Command::Repl(opts)
    } else {
        Command::Run(opts)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_keep_their_order() {
        let args = ["-e", "1", "a.back", "-e", "2", "--stack"].map(String::from).to_vec();
        let Ok(Command::Run(o)) = parse(args) else { panic!("not a run") };
        assert_eq!(
            o.inputs,
            vec![Input::Expr(1, "1".into()), Input::File("a.back".into()), Input::Expr(2, "2".into())]
        );
        assert!(o.stack);
    }

    #[test]
    fn subcommands_and_errors() {
        assert!(matches!(parse(vec!["test".into()]), Ok(Command::Test(_))));
        assert!(matches!(parse(vec!["sim".into()]), Ok(Command::Sim(_))));
        assert!(matches!(parse(vec!["eval".into()]), Ok(Command::Eval(_))));
        assert!(matches!(parse(vec!["./sim".into()]), Ok(Command::Run(_))));
        assert!(parse(vec!["--bogus".into()]).is_err());
        assert!(parse(vec!["-e".into()]).is_err());
    }
}
