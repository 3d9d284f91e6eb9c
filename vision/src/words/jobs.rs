//! The vision pool (vision.md §18.1): a long word checks its arguments on the machine, then its
//! work runs as a job on another thread, holding the vision state; the word stays pending
//! (`Ctx::wait`, language.md §8) and is polled until the job ends, so only the calling machine
//! waits while other machines, the REPL and the simulator go on.
//!
//! A pending word carries a token for its job on top of its arguments (it shows in the call
//! stack as `"⟨vision job N⟩"`). A word thrown away while pending (`clearStacks`) cannot stop
//! its job: the work still finishes and changes the vision state, and its values are dropped.

use super::{warn, Shared, VisionState};
use back_lang::{Ctx, RuntimeError, Value};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, TryLockError};
use std::thread::JoinHandle;

/// How long a pending word waits before it looks at its job again (seconds of machine time).
pub(super) const POLL: f64 = 0.005;

/// Finished jobs whose words were thrown away are forgotten beyond this many.
const KEEP_FINISHED: usize = 64;

/// What a job hands back to its word: lines to print as warnings and values to push, in order.
#[derive(Debug, Default)]
pub(super) struct Reply {
    pub warnings: Vec<String>,
    pub pushes: Vec<Out>,
}

impl Reply {
    pub fn warnings(warnings: Vec<String>) -> Reply {
        Reply { warnings, pushes: vec![] }
    }

    pub fn push(mut self, v: Out) -> Reply {
        self.pushes.push(v);
        self
    }
}

/// A value a job pushes (`Value` belongs to the machine's thread).
#[derive(Debug)]
pub(super) enum Out {
    Int(i64),
    Double(f64),
    Str(String),
}

/// The part of a long word that runs on the pool, with the state locked; an error is the word's
/// message (the arguments stay on the stack).
pub(super) type Work = Box<dyn FnOnce(&mut VisionState) -> Result<Reply, String> + Send>;

/// A long word's check on the machine: the arguments (not popped) against the state as it is.
pub(super) type Prepare = fn(&Ctx, &VisionState) -> Result<Work, RuntimeError>;

struct Job {
    machine: String,
    word: &'static str,
    handle: JoinHandle<Result<Reply, String>>,
}

/// The jobs started and not yet collected by their words.
#[derive(Default)]
pub(super) struct Jobs {
    next: u64,
    running: BTreeMap<u64, Job>,
}

pub(super) type SharedJobs = Arc<Mutex<Jobs>>;

fn token(id: u64) -> Value {
    Value::str(format!("⟨vision job {id}⟩"))
}

fn token_id(v: &Value) -> Option<u64> {
    match v {
        Value::Str(s) => s.strip_prefix("⟨vision job ")?.strip_suffix('⟩')?.parse().ok(),
        _ => None,
    }
}

/// Runs a word that does not start a job, on the state; while a job holds the state the word
/// waits with its `inputs` arguments.
pub(super) fn run_now(
    ctx: &mut Ctx,
    state: &Shared,
    inputs: usize,
    f: fn(&mut Ctx, &mut VisionState) -> Result<(), RuntimeError>,
) -> Result<(), RuntimeError> {
    match state.try_lock() {
        Ok(mut s) => {
            s.pump();
            f(ctx, &mut s)
        }
        Err(TryLockError::WouldBlock) => {
            let at = ctx.now() + POLL;
            ctx.wait(inputs, Some(at));
            Ok(())
        }
        Err(TryLockError::Poisoned(_)) => Err(poisoned(ctx)),
    }
}

fn poisoned(ctx: &Ctx) -> RuntimeError {
    ctx.error("the vision state was poisoned by an earlier panic")
}

/// Runs a long word: collects its finished job (pushing its values), keeps waiting for a running
/// one, or checks the arguments and starts the job.
pub(super) fn run_long(
    ctx: &mut Ctx,
    state: &Shared,
    jobs: &SharedJobs,
    word: &'static str,
    inputs: usize,
    prepare: Prepare,
) -> Result<(), RuntimeError> {
    let mut table = jobs.lock().map_err(|_| poisoned(ctx))?;
    let polled = ctx.check(1, "a value", |a| Some(token_id(&a[0]))).ok().flatten();
    let ours =
        polled.filter(|id| table.running.get(id).is_some_and(|j| j.machine == ctx.machine_name() && j.word == word));
    if let Some(id) = ours {
        if table.running.get(&id).is_some_and(|j| !j.handle.is_finished()) {
            let at = ctx.now() + POLL;
            ctx.wait(inputs + 1, Some(at));
            return Ok(());
        }
        if let Some(job) = table.running.remove(&id) {
            drop(table);
            ctx.drop_args(1);
            let result = job.handle.join().unwrap_or_else(|_| Err("the job stopped with a panic".into()));
            return match result {
                Ok(reply) => {
                    ctx.drop_args(inputs);
                    warn(ctx, &reply.warnings);
                    for v in reply.pushes {
                        ctx.push(match v {
                            Out::Int(i) => Value::Int(i),
                            Out::Double(d) => Value::Double(d),
                            Out::Str(s) => Value::str(s),
                        });
                    }
                    Ok(())
                }
                Err(message) => Err(ctx.error(message)),
            };
        }
    }
    // A fresh call: check the arguments against the state as it is now.
    let work = match state.try_lock() {
        Ok(mut s) => {
            s.pump();
            prepare(ctx, &s)?
        }
        Err(TryLockError::WouldBlock) => {
            let at = ctx.now() + POLL;
            ctx.wait(inputs, Some(at));
            return Ok(());
        }
        Err(TryLockError::Poisoned(_)) => return Err(poisoned(ctx)),
    };
    let shared = state.clone();
    let handle = std::thread::Builder::new()
        .name(format!("vision {word}"))
        .spawn(move || {
            let mut s = shared.lock().map_err(|_| "the vision state was poisoned by an earlier panic".to_string())?;
            work(&mut s)
        })
        .map_err(|e| ctx.error(format!("cannot start a vision job: {e}")))?;
    let id = table.next;
    table.next += 1;
    table.running.insert(id, Job { machine: ctx.machine_name().to_string(), word, handle });
    forget_abandoned(&mut table);
    ctx.push(token(id));
    let at = ctx.now() + POLL;
    ctx.wait(inputs + 1, Some(at));
    Ok(())
}

/// Drops the oldest finished jobs beyond `KEEP_FINISHED` (their words were thrown away, or will
/// find them gone and say so).
fn forget_abandoned(table: &mut Jobs) {
    let finished: Vec<u64> = table.running.iter().filter(|(_, j)| j.handle.is_finished()).map(|(id, _)| *id).collect();
    for id in finished.iter().take(finished.len().saturating_sub(KEEP_FINISHED)) {
        table.running.remove(id);
    }
}

/// The number of inputs in a stack effect `( a b -- c )`: what a waiting word keeps.
pub(super) fn inputs_of(effect: &str) -> usize {
    let inner = effect.trim().trim_start_matches('(');
    inner.split("--").next().map_or(0, |ins| ins.split_whitespace().count())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_are_counted_from_the_effect() {
        assert_eq!(inputs_of("( h -- )"), 1);
        assert_eq!(inputs_of("( \"scene\" \"scan\" seed -- n )"), 3);
        assert_eq!(inputs_of("( -- \"name\" x y theta score )"), 0);
        assert_eq!(inputs_of("( \"dissimilar\"|\"similar\" -- )"), 1);
    }

    #[test]
    fn tokens_round_trip_and_other_strings_are_not_tokens() {
        assert_eq!(token_id(&token(17)), Some(17));
        assert_eq!(token_id(&Value::str("vision job 3")), None);
        assert_eq!(token_id(&Value::Int(3)), None);
    }
}
