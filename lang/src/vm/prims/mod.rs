//! The core words of the language (§6), one declarative table per topic. Registration, `help`
//! and the generated word reference all come from these tables.

mod arith;
mod code;
mod compare;
mod control;
mod files;
mod flow;
mod library;
mod lists;
mod poses;
mod stack;
mod strings;
mod vars;

use crate::bytecode::FastOp;
use crate::error::RuntimeError;
use crate::pack::{Ctx, Prim};

/// Every core table, in the order of the spec's sections.
pub(crate) fn all() -> impl Iterator<Item = &'static Prim> {
    [
        arith::PRIMS,
        compare::PRIMS,
        stack::PRIMS,
        code::PRIMS,
        vars::PRIMS,
        control::PRIMS,
        lists::PRIMS,
        strings::PRIMS,
        flow::PRIMS,
        files::PRIMS,
        poses::PRIMS,
        library::PRIMS,
    ]
    .into_iter()
    .flatten()
}

/// A table row without a dedicated op.
pub(crate) const fn p(
    name: &'static str,
    aliases: &'static [&'static str],
    effect: &'static str,
    doc: &'static str,
    f: fn(&mut Ctx) -> Result<(), RuntimeError>,
) -> Prim {
    Prim { name, aliases, effect, doc, f, fast: None }
}

/// A table row whose word also has a dedicated op in the dispatch loop.
pub(crate) const fn fast(
    name: &'static str,
    aliases: &'static [&'static str],
    effect: &'static str,
    doc: &'static str,
    f: fn(&mut Ctx) -> Result<(), RuntimeError>,
    op: FastOp,
) -> Prim {
    Prim { name, aliases, effect, doc, f, fast: Some(op) }
}

/// `` `W` result is too large `` (§5.4).
pub(crate) fn too_large(ctx: &Ctx) -> RuntimeError {
    RuntimeError::new(format!("`{}` result is too large", ctx.word_name()))
}
