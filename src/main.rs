//! The `back` command: parses the command line and hands over to the REPL, the runner or a tool.

mod cli;
mod config_cmd;
mod eval;
mod machine;
#[cfg(feature = "ros2")]
mod remote;
mod repl;
mod robots;
mod run;
#[cfg(feature = "ros2")]
mod sim_cmd;
mod test_runner;
mod vision_bridge;

fn main() {
    let code = match cli::parse(std::env::args().skip(1).collect()) {
        Ok(cli::Command::Repl(opts) | cli::Command::Run(opts))
            if !opts.has_robots() && (opts.serve || opts.domain.is_some()) =>
        {
            eprintln!("back: --serve and --domain need robot machines (--robot NAME or --config FILE)");
            2
        }
        Ok(cli::Command::Repl(opts)) if opts.has_robots() => repl::main(&opts),
        Ok(cli::Command::Run(opts)) if opts.has_robots() => robots::run(&opts),
        Ok(cli::Command::Repl(opts)) => repl::main(&opts),
        Ok(cli::Command::Run(opts)) => run::main(&opts),
        Ok(cli::Command::Disasm(opts)) => run::disasm(&opts),
        Ok(cli::Command::Test(paths)) => test_runner::main(&paths),
        Ok(cli::Command::Config(args)) => config_cmd::main(&args),
        Ok(cli::Command::Eval(args)) => eval::main(&args),
        Ok(cli::Command::VisionEval(args)) => {
            back_vision::eval::main(&args, &back_vision::progress_bar::Bar::new(0, "targets"))
        }
        #[cfg(feature = "ros2")]
        Ok(cli::Command::Remote(args)) => remote::main(&args),
        #[cfg(feature = "ros2")]
        Ok(cli::Command::Sim(args)) => sim_cmd::main(&args),

        #[cfg(not(feature = "ros2"))]
        Ok(cli::Command::Remote(args) | cli::Command::Sim(args)) => {
            let _ = args;
            eprintln!("back: `sim` and `remote` need `back` built with the `ros2` feature");
            2
        }
        Ok(cli::Command::Help) => {
            print!("{}", cli::HELP);
            0
        }
        Ok(cli::Command::Version) => {
            println!("back {}", env!("CARGO_PKG_VERSION"));
            0
        }
        Err(msg) => {
            eprintln!("back: {msg}\n(try `back --help`)");
            2
        }
    };
    std::process::exit(code);
}
