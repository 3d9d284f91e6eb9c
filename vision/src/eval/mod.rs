//! The acceptance evaluation of vision.md §22: one row per target T0–T10 at the CI or the full
//! tier, measured on synthetic corpora regenerated from a seed, printed as a table or written as
//! JSON. The `eval` example and `back vision-eval` both run `main`; the CI-tier tests assert
//! the rows of `run_target`.

mod corpus;
mod perf;
mod targets;

pub use corpus::{uniform, Setup};
pub use targets::{
    determinism, kernel_floor_mismatches, pixel_hit, random_pose, reference_kernel, reordered, round_trips,
};

use crate::render::Progress;
use std::fmt::Write as _;

/// Which corpora and targets (§22).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tier {
    Ci,
    Full,
}

impl Tier {
    pub fn name(self) -> &'static str {
        match self {
            Tier::Ci => "ci",
            Tier::Full => "full",
        }
    }
}

/// A row's verdict.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Pass,
    Fail,
    /// A stretch target that was not reached (never gates).
    Stretch,
    /// Measured and printed, with no target at this tier.
    Reported,
    /// The target has no data at this tier.
    FullOnly,
}

impl Status {
    pub fn label(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::Stretch => "STRETCH",
            Status::Reported => "REPORTED",
            Status::FullOnly => "FULL-ONLY",
        }
    }
}

/// One line of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The target, e.g. `T3m` or `T10a`.
    pub id: String,
    pub tier: Tier,
    pub metric: String,
    pub measured: String,
    pub target: String,
    pub status: Status,
    /// Performance rows gate only with `--strict-perf`.
    pub perf: bool,
}

impl Row {
    fn new(id: &str, tier: Tier, metric: &str, measured: String, target: &str, pass: bool) -> Row {
        Row {
            id: id.into(),
            tier,
            metric: metric.into(),
            measured,
            target: target.into(),
            status: if pass { Status::Pass } else { Status::Fail },
            perf: false,
        }
    }

    fn full_only(id: &str, metric: &str) -> Row {
        Row {
            id: id.into(),
            tier: Tier::Ci,
            metric: metric.into(),
            measured: "—".into(),
            target: "full tier only".into(),
            status: Status::FullOnly,
            perf: false,
        }
    }

    /// Whether this row makes the run fail.
    pub fn gates(&self, strict_perf: bool) -> bool {
        self.status == Status::Fail && (!self.perf || strict_perf)
    }
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    pub tier: Tier,
    /// Target families to run (`T4`, `T10`…); all when empty.
    pub only: Vec<String>,
    /// 0 is the fixed default corpora; any other value regenerates every corpus from it.
    pub seed: u64,
    pub strict_perf: bool,
    pub json: Option<std::path::PathBuf>,
    /// Scans record their true poses (a diagnostic: what §17.5's encoder noise costs).
    pub exact_poses: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { tier: Tier::Ci, only: vec![], seed: 0, strict_perf: false, json: None, exact_poses: false }
    }
}

/// The target families, in the table's order.
pub const TARGETS: [&str; 11] = ["T0", "T1", "T2", "T3", "T4", "T5", "T6", "T7", "T8", "T9", "T10"];

/// Runs one target family (`T3` gives the T3 and T3m rows, `T5` gives T5, T5c, T5d and T5n).
pub fn run_target(id: &str, setup: &Setup) -> Vec<Row> {
    match id {
        "T0" => targets::t0(setup),
        "T1" => targets::t1(setup),
        "T2" => targets::t2(setup),
        "T3" => targets::t3(setup),
        "T4" => targets::t4(setup),
        "T5" => targets::t5(setup),
        "T6" => targets::t6(setup),
        "T7" => targets::t7(setup),
        "T8" => targets::t8(setup),
        "T9" => targets::t9(setup),
        "T10" => perf::t10(setup),
        _ => vec![],
    }
}

/// Runs the chosen targets, reporting progress in targets.
pub fn run(options: &Options, progress: &dyn Progress) -> Vec<Row> {
    let setup = Setup { exact_poses: options.exact_poses, ..Setup::new(options.tier, options.seed) };
    let chosen: Vec<&str> = TARGETS
        .iter()
        .copied()
        .filter(|t| options.only.is_empty() || options.only.iter().any(|o| family(o) == *t))
        .collect();
    progress.start(&format!("vision eval ({} tier)", options.tier.name()), chosen.len() as u64);
    let mut rows = vec![];
    for t in chosen {
        let mut got = run_target(t, &setup);
        // `--only T3m` keeps T3m alone.
        got.retain(|r| options.only.is_empty() || options.only.iter().any(|o| o == t || *o == r.id));
        rows.extend(got);
        progress.advance(1);
    }
    progress.finish();
    rows
}

/// The family of a row id: `T10b` → `T10`, `T3m` → `T3`.
fn family(id: &str) -> &str {
    let digits = id[1..].find(|c: char| !c.is_ascii_digit()).map_or(id.len(), |k| k + 1);
    &id[..digits]
}

/// The rows as an aligned text table.
pub fn table(rows: &[Row]) -> String {
    let head = ["id", "tier", "metric", "measured", "target", "status"];
    let cells: Vec<[String; 6]> = rows
        .iter()
        .map(|r| {
            [
                r.id.clone(),
                r.tier.name().into(),
                r.metric.clone(),
                r.measured.clone(),
                r.target.clone(),
                r.status.label().into(),
            ]
        })
        .collect();
    let mut widths = head.map(|h| h.chars().count());
    for c in &cells {
        for (w, v) in widths.iter_mut().zip(c) {
            *w = (*w).max(v.chars().count());
        }
    }
    let line = |c: &[String]| {
        let mut s = String::new();
        for (k, (v, w)) in c.iter().zip(widths).enumerate() {
            if k > 0 {
                s.push_str(" | ");
            }
            let _ = write!(s, "{v}{}", " ".repeat(w - v.chars().count()));
        }
        s.trim_end().to_string() + "\n"
    };
    let mut out = line(&head.map(String::from));
    out += &line(&widths.map(|w| "-".repeat(w)));
    for c in &cells {
        out += &line(c);
    }
    out
}

/// The rows as a JSON array.
pub fn json(rows: &[Row]) -> String {
    let v: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r.id, "tier": r.tier.name(), "metric": r.metric, "measured": r.measured,
                "target": r.target, "status": r.status.label(), "perf": r.perf,
            })
        })
        .collect();
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// 1 when a gating row failed, else 0.
pub fn exit_code(rows: &[Row], strict_perf: bool) -> i32 {
    i32::from(rows.iter().any(|r| r.gates(strict_perf)))
}

pub const USAGE: &str =
    "usage: vision-eval [--tier ci|full] [--only T4,T7] [--seed N] [--json FILE] [--strict-perf] [--exact-poses]";

/// The command line of the eval example and `back vision-eval` (without the program name).
pub fn parse_args(args: &[String]) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().cloned().ok_or_else(|| format!("{name} needs a value"));
        match a.as_str() {
            "--tier" => {
                o.tier = match value("--tier")?.as_str() {
                    "ci" => Tier::Ci,
                    "full" => Tier::Full,
                    t => return Err(format!("unknown tier `{t}` (ci or full)")),
                }
            }
            "--only" => {
                for id in value("--only")?.split(',').map(str::trim).filter(|s| !s.is_empty()) {
                    let known = id.len() > 1 && id.starts_with('T') && TARGETS.contains(&family(id));
                    if !known {
                        return Err(format!("unknown target `{id}` (T0 … T10, or a row such as T3m)"));
                    }
                    o.only.push(id.to_string());
                }
            }
            "--seed" => {
                let v = value("--seed")?;
                o.seed = v.parse().map_err(|_| format!("--seed takes a non-negative integer, not `{v}`"))?;
            }
            "--json" => o.json = Some(value("--json")?.into()),
            "--strict-perf" => o.strict_perf = true,
            "--exact-poses" => o.exact_poses = true,
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(o)
}

/// Parses the arguments, runs, prints the table (and writes the JSON); the exit code: 0, 1 if a
/// gating target failed, 2 for a bad flag or an unwritable JSON file.
pub fn main(args: &[String], progress: &dyn Progress) -> i32 {
    let options = match parse_args(args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("vision-eval: {e}\n{USAGE}");
            return 2;
        }
    };
    let rows = run(&options, progress);
    print!("{}", table(&rows));
    if let Some(path) = &options.json {
        if let Err(e) = std::fs::write(path, json(&rows)) {
            eprintln!("vision-eval: cannot write {}: {e}", path.display());
            return 2;
        }
    }
    exit_code(&rows, options.strict_perf)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn flags_parse_and_bad_ones_are_refused() {
        let o =
            parse_args(&args("--tier full --only T4,T3m --seed 3 --json x.json --strict-perf --exact-poses")).unwrap();
        assert_eq!(
            (o.tier, o.only.clone(), o.seed, o.strict_perf, o.exact_poses),
            (Tier::Full, vec!["T4".into(), "T3m".into()], 3, true, true)
        );
        assert!(!parse_args(&args("--tier ci")).unwrap().exact_poses);
        assert_eq!(o.json, Some("x.json".into()));
        for bad in ["--tier medium", "--only T11", "--only X1", "--seed -1", "--frobnicate", "--json"] {
            assert!(parse_args(&args(bad)).is_err(), "{bad}");
        }
        assert_eq!((family("T10b"), family("T3m"), family("T5")), ("T10", "T3", "T5"));
    }

    #[test]
    fn exact_poses_record_the_poses_the_frames_were_rendered_at() {
        let worst = |exact: bool| {
            let setup = Setup { exact_poses: exact, ..Setup::new(Tier::Ci, 0) };
            let scan = setup.scan(&setup.preset("flat", 1), "line 8", &crate::scene::ScanOptions::default());
            assert_eq!(scan.stream.len(), 8);
            // Inside the line (the last frame falls between a moving and a stopped sample).
            scan.stream.frames[..7]
                .iter()
                .zip(&scan.true_poses)
                .map(|(f, t)| (f.pose.translation.vector - t.translation.vector).norm())
                .fold(0.0, f64::max)
        };
        assert!(worst(true) < 1e-9, "{}", worst(true));
        assert!(worst(false) > 1e-4, "the encoder noise of §17.5: {}", worst(false));
    }

    #[test]
    fn tables_align_and_failures_gate() {
        let rows = vec![
            Row::new("T2", Tier::Ci, "argmin", "0 mm".into(), "±2 mm", true),
            Row { perf: true, ..Row::new("T10a", Tier::Full, "time", "0.9 s".into(), "≤ 0.6 s", false) },
        ];
        let t = table(&rows);
        assert_eq!(t.lines().count(), 4);
        assert!(t.lines().nth(3).unwrap().ends_with("FAIL"));
        assert_eq!(exit_code(&rows, false), 0, "perf gates only when strict");
        assert_eq!(exit_code(&rows, true), 1);
        let j: serde_json::Value = serde_json::from_str(&json(&rows)).unwrap();
        assert_eq!(j[1]["status"], "FAIL");
    }
}
