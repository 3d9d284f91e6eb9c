//! Embedding the Back VM: a word pack with a native word and a Back-source word, two machines in
//! one host, and the host loop. Run with `cargo run -p back-lang --example embed`.

use back_lang::{builtins_with, Ctx, Host, Registry, RegistryError, RuntimeError, Tick, Value, WordPack};

/// A tiny pack: `triple ( n -- n*3 )` natively, and `sixfold` written in Back on top of it.
struct TriplePack;

impl WordPack for TriplePack {
    fn install(&self, reg: &mut Registry) -> Result<(), RegistryError> {
        reg.word("triple", "( n -- r )").doc("three times n (an Int stays an Int)").native(|ctx: &mut Ctx| {
            // Check before popping, so a failure leaves the stack as it was (the restore rule).
            let v = ctx.check(1, "a number", |a| match &a[0] {
                Value::Int(i) => i.checked_mul(3).map(Value::Int),
                Value::Double(d) => Some(Value::Double(d * 3.0)),
                _ => None,
            })?;
            ctx.drop_args(1);
            ctx.push(v);
            Ok::<(), RuntimeError>(())
        })?;
        reg.source("triple", "( triple 2 * ) \"six times n\" \"sixfold\" define");
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let builtins = builtins_with(&[("triple", &TriplePack)])?;
    let mut host = Host::new(builtins);
    host.add_machine("left");
    host.add_machine("right");
    for name in ["left", "right"] {
        if let Some(vm) = host.machine(name) {
            vm.load_pack_sources()?;
        }
    }
    let left = host.machine("left").ok_or("no left")?;
    left.submit("<embed>", "7 sixfold print ( triple ) help \"2.5 triple print\" \"right\" sendProgram")?;
    for (machine, event) in host.run_until_idle(1000) {
        if let back_lang::HostEvent::Tick(Tick::Error(e)) = event {
            eprintln!("{machine}: {}", e.render());
        }
    }
    // A bad argument is a clear error and the stack is kept.
    let right = host.machine("right").ok_or("no right")?;
    right.submit("<embed>", "\"x\" triple")?;
    if let Tick::Error(e) = right.tick() {
        print!("{}", e.render());
    }
    println!("right's stack: {:?}", right.data_stack().iter().map(Value::repr).collect::<Vec<_>>());
    Ok(())
}
