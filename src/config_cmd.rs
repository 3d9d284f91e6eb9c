//! `back config show --robot NAME | --config FILE …`: prints resolved configs, or every error (exit 2).

use back_robots::config::{config_sources, load_configs, show, Backend};

const USAGE: &str = "\
usage: back config show --robot NAME [--backend sim|ros2] [--scene FILE]
       back config show --config FILE [FILE …] [--backend sim|ros2] [--scene FILE]
";

/// What the command line asks for.
#[derive(Debug, Default, PartialEq)]
struct Request {
    robots: Vec<String>,
    files: Vec<String>,
    backend: Option<Backend>,
    scene: Option<String>,
}

fn parse(args: &[String]) -> Result<Request, String> {
    // Accept the arguments with or without the leading `config` of the subcommand.
    let args = match args.first().map(String::as_str) {
        Some("config") => &args[1..],
        _ => args,
    };
    match args.first().map(String::as_str) {
        Some("show") => {}
        Some(other) => return Err(format!("unknown `config` command `{other}`")),
        None => return Err("`config` needs a command".into()),
    }
    let mut req = Request::default();
    let mut it = args[1..].iter().peekable();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--robot" => req.robots.push(it.next().ok_or("--robot needs a name")?.clone()),
            "--config" => {
                let before = req.files.len();
                // `--config A B C`: every argument up to the next option is a file.
                while let Some(f) = it.next_if(|f| !f.starts_with("--")) {
                    req.files.push(f.clone());
                }
                if req.files.len() == before {
                    return Err("--config needs a file".into());
                }
            }
            "--backend" => {
                let b = it.next().ok_or("--backend needs sim or ros2")?;
                req.backend = Some(
                    Backend::parse(b).ok_or_else(|| format!("unknown backend `{b}` (expected one of: sim, ros2)"))?,
                );
            }
            "--scene" => req.scene = Some(it.next().ok_or("--scene needs a file")?.clone()),
            other => return Err(format!("unknown option `{other}`")),
        }
    }
    if req.robots.is_empty() && req.files.is_empty() {
        return Err("`config show` needs --robot NAME or --config FILE".into());
    }
    Ok(req)
}

/// Runs `back config …` with the arguments after `back`'s own (`show --robot baxter`, with or
/// without the leading `config`); returns the exit code.
pub fn main(args: &[String]) -> i32 {
    let req = match parse(args) {
        Ok(r) => r,
        Err(msg) => {
            eprintln!("back config: {msg}\n{USAGE}");
            return 2;
        }
    };
    let sources = match config_sources(&req.robots, &req.files) {
        Ok(s) => s,
        Err(msg) => {
            eprintln!("back: {msg}");
            return 2;
        }
    };
    match load_configs(&sources, req.backend, req.scene) {
        Ok(configs) => {
            let shown: Vec<String> = configs.iter().map(|c| format!("# {}\n{}", c.name(), show(c))).collect();
            print!("{}", shown.join("\n"));
            0
        }
        Err(errs) => {
            for e in errs {
                eprintln!("{e}");
            }
            2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn the_command_line() {
        let r = parse(&args("config show --robot baxter")).ok();
        assert_eq!(r.map(|r| r.robots), Some(vec!["baxter".to_string()]));
        let r = parse(&args("show --config a.toml b.toml --backend sim --scene scenes/floor.toml")).ok();
        let Some(r) = r else { panic!("parses") };
        assert_eq!(r.files, ["a.toml", "b.toml"]);
        assert_eq!(r.backend, Some(Backend::Sim));
        assert_eq!(r.scene.as_deref(), Some("scenes/floor.toml"));
        assert!(parse(&args("show")).is_err());
        assert!(parse(&args("show --config")).is_err());
        assert!(parse(&args("list")).is_err());
        assert!(parse(&args("show --robot baxter --backend gazebo")).is_err());
    }
}
