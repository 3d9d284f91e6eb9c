//! `back eval` (the end-to-end issue): the quick run of every program on the simulator, at the
//! default seed and another one, with its table, its figures and its files checked.

mod common;

use common::{scratch, text};
use std::process::Command;

/// Runs `back eval --quick` with `args` into a fresh folder; its stdout, stderr, exit status and
/// folder.
fn eval(name: &str, args: &[&str]) -> (String, String, Option<i32>, std::path::PathBuf) {
    let d = scratch(name);
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["eval", "--quick", "--out", out.to_str().expect("a path")])
        .args(args)
        .output()
        .expect("runs back");
    (text(&o.stdout), text(&o.stderr), o.status.code(), out)
}

/// The rows of the figures' table (after its header and rule) split into cells.
fn rows(out: &str) -> Vec<Vec<String>> {
    out.lines()
        .skip_while(|l| !l.starts_with("program "))
        .skip(2)
        .take_while(|l| !l.starts_with("files: "))
        .map(|l| l.split(" | ").map(|c| c.trim().to_string()).collect())
        .collect()
}

/// The first number in a cell.
fn number(cell: &str) -> f64 {
    let s: String = cell.chars().take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-').collect();
    s.parse().unwrap_or(f64::NAN)
}

fn row<'a>(rows: &'a [Vec<String>], program: &str, metric: &str) -> &'a [String] {
    rows.iter()
        .find(|r| r[0] == program && r[1].starts_with(metric))
        .unwrap_or_else(|| panic!("no {program}: {metric}"))
}

#[test]
fn every_program_runs_and_meets_its_targets_at_two_seeds() {
    for seed in ["1", "5"] {
        let (out, err, code, dir) = eval(&format!("eval-{seed}"), &["--seed", seed]);
        assert_eq!(code, Some(0), "seed {seed}:\n{out}{err}");
        let rows = rows(&out);
        assert!(rows.len() >= 25, "{out}");
        for r in &rows {
            assert_eq!(r.len(), 6, "{r:?}");
            assert!(r[5] == "PASS" || r[5] == "REPORTED", "seed {seed}: {r:?}");
        }
        let programs: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
        for p in [
            "raster",
            "light-field",
            "infinite-scan",
            "table-5.1",
            "point-vs-line",
            "fork",
            "two-arms",
            "pr2",
            "aibo",
            "drone",
        ] {
            assert!(programs.contains(&p), "{p} missing:\n{out}");
        }
        // The figures are measurements, not constants: the raster's noisy IR leaves a small error,
        // the refocused top is sharper than the one at the table's height.
        let rms = number(&row(&rows, "raster", "height map RMS error")[2]);
        assert!(rms > 0.1 && rms <= 2.0, "{rms}");
        let sharper = number(&row(&rows, "light-field", "box top sharper")[2]);
        assert!(sharper >= 2.0, "{sharper}");
        // The reduced Table 5.1 run localizes to under 3 mm, and its report has a row per object.
        let error = number(&row(&rows, "table-5.1", "mean localization error")[2]);
        assert!(error > 0.0 && error < 3.0, "{error}");
        assert!(out.contains("Table 5.1 (simulated)"), "{out}");
        for object in ["clampS ", "strawberry ", "duploY "] {
            assert!(out.lines().any(|l| l.starts_with(object) && l.contains(" cm |")), "{object}:\n{out}");
        }
        // Fig. 5.6: the line scan localizes the transparent objects better than the point scan
        // and picks at least as often; its report has a row per object with both scans.
        let lower = &row(&rows, "point-vs-line", "mean localization error on the transparent")[2];
        let (line, point) = lower.split_once(" < ").expect("line < point");
        assert!(number(line) < number(point), "{lower}");
        assert!(out.contains("Fig. 5.6 (simulated)"), "{out}");
        assert!(out.lines().any(|l| l.starts_with("glassPuck ") && l.contains("| transparent |")), "{out}");
        // The fork under running water is found to within the target and picked.
        let fork = number(&row(&rows, "fork", "fork localization error")[2]);
        assert!(fork > 0.0 && fork <= 5.0, "{fork}");
        assert_eq!(row(&rows, "fork", "fork picks")[2], "100.0 %");
        // The Infinite Scan saved one model per block (two blocks in the quick run).
        for model in ["object1", "object2"] {
            assert!(dir.join("objects").join(model).join("model.lfmodel").is_file(), "{model}");
        }
        for png in ["raster-height.png", "lf-table.png", "lf-top.png", "lf-depth.png"] {
            let img = image::open(dir.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
            assert!(img.width() > 50 && img.height() > 50, "{png}");
        }
        // Every picking trial is kept, one row each after the header.
        for (record, rows) in [
            ("trials-table-5.1.csv", 6),
            ("trials-point-vs-line--point-scan.csv", 2),
            ("trials-point-vs-line--line-scan.csv", 2),
            ("trials-fork.csv", 1),
        ] {
            let csv = std::fs::read_to_string(dir.join(record)).unwrap_or_else(|e| panic!("{record}: {e}"));
            assert_eq!(csv.lines().count(), rows + 1, "{record}:\n{csv}");
            assert!(csv.starts_with("object,others,true_x"), "{record}");
            // A pick names what the simulator saw lifted.
            for row in csv.lines().skip(1) {
                let cells: Vec<&str> = row.split(',').collect();
                assert_eq!(cells[11] == "1", !cells[12].is_empty(), "{record}: {row}");
            }
        }
        // And the parameters the picking program ran with, to run its trials again by hand.
        let params = std::fs::read_to_string(dir.join("params-table-5.1.back")).expect("the Table 5.1 params");
        assert!(params.contains("\"trials\" store") && params.contains("\"clampS\""), "{params}");
        // The scenes the programs ran on are written next to their images.
        for scene in [
            "raster.toml",
            "light_field.toml",
            "infinite_scan.toml",
            "two_arms.toml",
            "pr2_room.toml",
            "room.toml",
            "floor.toml",
            "point_vs_line.toml",
            "sink.toml",
        ] {
            assert!(dir.join("scenes").join(scene).is_file(), "{scene}");
        }
    }
}

#[test]
fn another_seed_moves_the_scenes_and_a_program_can_be_run_alone() {
    let (_, _, _, a) = eval("eval-seed-a", &["--only", "raster", "--seed", "2"]);
    let (out, _, code, b) = eval("eval-seed-b", &["--only", "raster", "--seed", "3"]);
    assert_eq!(code, Some(0), "{out}");
    assert!(rows(&out).iter().all(|r| r[0] == "raster"), "{out}");
    let scene = |d: &std::path::Path| std::fs::read_to_string(d.join("scenes/raster.toml")).expect("scene");
    assert_ne!(scene(&a), scene(&b), "the seed places the objects");
}
