//! The path words (§6.10): variadic over `endArgs`, top first. `followPath` drives the end
//! effector; the others only rearrange or compute poses, so any machine may use them.

use super::state::RobotRef;
use super::{w, Needs, RobotWord};
use crate::capability::Capability;
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, Value};
use nalgebra::{Isometry3, Translation3};
use std::rc::Rc;

/// The values above the nearest `endArgs`, bottom first, without touching the stack.
fn above_marker(ctx: &Ctx) -> Result<Vec<Value>, RuntimeError> {
    let marker = ctx.builtins().lookup("endArgs").map(|s| s.word);
    let st = ctx.stack();
    let pos = st.iter().rposition(|v| matches!(v, Value::Word(w) if Some(w.word) == marker));
    match pos {
        Some(p) => Ok(st[p + 1..].to_vec()),
        None => Err(ctx.error("found no `endArgs` on the stack")),
    }
}

fn poses(ctx: &Ctx, items: &[Value]) -> Result<Vec<[f64; 7]>, RuntimeError> {
    items
        .iter()
        .map(|v| v.as_pose().copied().ok_or_else(|| ctx.error(format!("expected a pose, found {}", v.short_repr()))))
        .collect()
}

fn word(ctx: &Ctx, name: &str) -> Result<Value, RuntimeError> {
    ctx.builtins().lookup(name).map(Value::Word).ok_or_else(|| RuntimeError::internal("path word missing"))
}

fn follow(ctx: &mut Ctx, _r: &RobotRef) -> Result<(), RuntimeError> {
    let items = above_marker(ctx)?;
    poses(ctx, &items)?;
    let assume = word(ctx, "assumePose")?;
    let mut elems = vec![];
    for p in items.iter().rev() {
        elems.push(p.clone());
        elems.push(assume.clone());
    }
    ctx.pop_variadic()?;
    ctx.exec(Value::compound(elems));
    Ok(())
}

pub const WORDS: &[RobotWord] = &[w(
    "followPath",
    "( endArgs p1 … pn -- )",
    Needs::Cap(Capability::EndEffector),
    "visit pn, then pn−1 … p1 (the top first), each as assumePose",
    follow,
)];

/// The geodesic angle between two poses' orientations.
fn angle(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    a.rotation.angle_to(&b.rotation)
}

fn interpolate(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let items = above_marker(ctx)?;
    let ps = poses(ctx, &items)?;
    let depth = ctx.depth();
    let below = depth - items.len() - 1;
    if below < 2 {
        return Err(ctx.error("needs angTol and posTol below `endArgs`"));
    }
    let st = ctx.stack();
    let (ang, pos) = match (st[below - 2].as_f64(), st[below - 1].as_f64()) {
        (Some(a), Some(p)) if a > 0.0 && p > 0.0 && a.is_finite() && p.is_finite() => (a, p),
        _ => return Err(ctx.error("angTol and posTol must be positive numbers")),
    };
    let isos: Vec<Isometry3<f64>> = ps
        .iter()
        .map(|p| crate::kinematics::isometry_from_pose(p).ok_or_else(|| ctx.error("a pose of the path is not finite")))
        .collect::<Result<_, _>>()?;
    let mut out = vec![];
    for (k, p) in isos.iter().enumerate() {
        if k > 0 {
            let a = &isos[k - 1];
            let d = (p.translation.vector - a.translation.vector).norm();
            let parts = ((d / pos).ceil().max((angle(a, p) / ang).ceil()).max(1.0)) as usize;
            if parts > 100_000 {
                return Err(ctx.error(format!("would make {parts} poses of one segment (at most 100000)")));
            }
            for i in 1..parts {
                let s = i as f64 / parts as f64;
                let t = a.translation.vector.lerp(&p.translation.vector, s);
                let q = a.rotation.slerp(&p.rotation, s);
                out.push(Isometry3::from_parts(Translation3::from(t), q));
            }
        }
        out.push(*p);
    }
    ctx.pop_variadic()?;
    ctx.drop_args(2);
    for p in out {
        ctx.push(Value::EePose(Rc::new(crate::kinematics::pose_from_isometry(&p))));
    }
    Ok(())
}

fn reverse(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let items = above_marker(ctx)?;
    ctx.pop_variadic()?;
    for v in items.into_iter().rev() {
        ctx.push(v);
    }
    Ok(())
}

fn below_code(ctx: &Ctx, items: usize) -> Result<Value, RuntimeError> {
    let depth = ctx.depth();
    if depth < items + 2 {
        return Err(ctx.error("needs a code value below `endArgs`"));
    }
    Ok(ctx.stack()[depth - items - 2].clone())
}

fn transform(ctx: &mut Ctx) -> Result<(), RuntimeError> {
    let items = above_marker(ctx)?;
    poses(ctx, &items)?;
    let code = below_code(ctx, items.len())?;
    let exec = word(ctx, "exec")?;
    let mut elems = vec![];
    for p in &items {
        elems.push(p.clone());
        elems.push(code.clone());
        elems.push(exec.clone());
    }
    ctx.pop_variadic()?;
    ctx.drop_args(1);
    ctx.exec(Value::compound(elems));
    Ok(())
}

fn interlace(ctx: &mut Ctx, code_first: bool) -> Result<(), RuntimeError> {
    let items = above_marker(ctx)?;
    let code = below_code(ctx, items.len())?;
    ctx.pop_variadic()?;
    ctx.drop_args(1);
    for v in items.into_iter().rev() {
        if code_first {
            ctx.push(code.clone());
            ctx.push(v);
        } else {
            ctx.push(v);
            ctx.push(code.clone());
        }
    }
    Ok(())
}

/// The path words that need no robot.
pub fn install_pure(registry: &mut Registry) -> Result<(), RegistryError> {
    registry
        .word("interpolatePath", "( angTol posTol endArgs p1 … pn -- p1 … pn )")
        .doc("splits every segment into the fewest equal parts with position step ≤ posTol and angle step ≤ angTol")
        .native(interpolate)?;
    registry
        .word("reversePath", "( endArgs p1 … pn -- pn … p1 )")
        .doc("reverses the items above endArgs")
        .native(reverse)?;
    registry
        .word("transformPath", "( code endArgs p1 … pn -- p1' … pn' )")
        .doc("runs code on each pose, p1 first")
        .native(transform)?;
    registry
        .word("interlaceTop", "( code endArgs w1 … wn -- code wn … code w1 )")
        .doc("interleaves code before each item, as Ein did")
        .native(|c| interlace(c, true))?;
    registry
        .word("interlaceBottom", "( code endArgs w1 … wn -- wn code … w1 code )")
        .doc("interleaves code after each item")
        .native(|c| interlace(c, false))?;
    Ok(())
}
