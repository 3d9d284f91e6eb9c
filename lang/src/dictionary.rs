//! Names: the process-wide symbol interner and the builtin word table shared by every machine.

use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::Ctx;
use std::collections::HashMap;
use std::sync::{Arc, OnceLock, RwLock};

/// An interned identifier, shared by every machine of the process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SymbolId(pub u32);

#[derive(Default)]
struct Interner {
    ids: HashMap<&'static str, u32>,
    names: Vec<&'static str>,
}

fn interner() -> &'static RwLock<Interner> {
    static INTERNER: OnceLock<RwLock<Interner>> = OnceLock::new();
    INTERNER.get_or_init(Default::default)
}

/// The id of `name`, interning it on first use.
pub fn intern(name: &str) -> SymbolId {
    if let Ok(i) = interner().read() {
        if let Some(&id) = i.ids.get(name) {
            return SymbolId(id);
        }
    }
    let mut i = match interner().write() {
        Ok(i) => i,
        Err(poisoned) => poisoned.into_inner(),
    };
    if let Some(&id) = i.ids.get(name) {
        return SymbolId(id);
    }
    // Names live as long as the process: symbols are few and shared by every machine.
    let leaked: &'static str = Box::leak(name.to_string().into_boxed_str());
    let id = i.names.len() as u32;
    i.names.push(leaked);
    i.ids.insert(leaked, id);
    SymbolId(id)
}

/// The text of an interned symbol.
pub fn symbol_name(id: SymbolId) -> &'static str {
    match interner().read() {
        Ok(i) => i.names.get(id.0 as usize).copied().unwrap_or("?"),
        Err(p) => p.into_inner().names.get(id.0 as usize).copied().unwrap_or("?"),
    }
}

/// Index of a builtin word in its [`Builtins`] table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WordId(pub u32);

/// One spelling (the name or an alias) of a builtin; word references point at one of these.
#[derive(Debug, PartialEq, Eq)]
pub struct Spelling {
    pub word: WordId,
    pub name: &'static str,
}

/// A native word: checks its arguments through [`Ctx`] and acts.
pub type NativeFn = Arc<dyn Fn(&mut Ctx) -> Result<(), RuntimeError> + Send + Sync>;

/// Everything known about one builtin: what `help`, completion and the docs show, and its code.
pub struct WordDef {
    pub name: &'static str,
    pub aliases: Vec<&'static str>,
    /// The stack effect, `( a b -- r )`.
    pub effect: String,
    pub doc: String,
    /// The pack that registered it (`core` for the language's own words).
    pub pack: String,
    pub(crate) native: NativeFn,
    pub(crate) fast: Option<FastOp>,
    pub(crate) spellings: Vec<&'static Spelling>,
}

impl WordDef {
    pub fn spellings(&self) -> &[&'static Spelling] {
        &self.spellings
    }
}

/// Core words the VM itself needs to name (markers, and the §7.3 insertion forms of threads).
#[derive(Clone, Copy)]
pub(crate) struct CoreWords {
    pub quote: &'static Spelling,
    pub open: &'static Spelling,
    pub close: &'static Spelling,
    pub end_args: &'static Spelling,
    pub ift: &'static Spelling,
    pub ifte: &'static Spelling,
    pub yield_: &'static Spelling,
    pub while_: &'static Spelling,
    pub while_collapsed: &'static Spelling,
    pub replicate: &'static Spelling,
    pub pop: &'static Spelling,
    pub now: &'static Spelling,
    pub swap: &'static Spelling,
    pub minus: &'static Spelling,
    pub plus: &'static Spelling,
    pub times: &'static Spelling,
    pub end_catch: &'static Spelling,
}

/// The builtin table shared by every machine of a process; fixed before any code is compiled.
pub struct Builtins {
    pub(crate) words: Vec<WordDef>,
    pub(crate) by_name: HashMap<&'static str, &'static Spelling>,
    /// Back-source words of packs, submitted on each machine before any user text.
    pub(crate) sources: Vec<(String, String)>,
    pub(crate) core: CoreWords,
}

impl Builtins {
    /// The spelling for an exact, case-sensitive name or alias.
    pub fn lookup(&self, name: &str) -> Option<&'static Spelling> {
        self.by_name.get(name).copied()
    }

    pub fn word(&self, id: WordId) -> Option<&WordDef> {
        self.words.get(id.0 as usize)
    }

    pub fn words(&self) -> &[WordDef] {
        &self.words
    }

    /// Every name and alias, sorted (for completion and close matches).
    pub fn all_names(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = self.by_name.keys().copied().collect();
        v.sort_unstable();
        v
    }

    /// The packs' Back-source words, in registration order: `(name, text)`.
    pub fn sources(&self) -> &[(String, String)] {
        &self.sources
    }

    /// The help line of a builtin: `NAME EFFECT: DESCRIPTION`, with the name as spelled.
    pub fn help_line(&self, sp: &Spelling) -> String {
        match self.word(sp.word) {
            Some(w) => format!("{} {}: {}", sp.name, w.effect, w.doc),
            None => format!("{}: (no help)", sp.name),
        }
    }
}
