//! The robot simulator and the vision pack in one program (robots.md §10 test 73): a simulated
//! Baxter scans the raster scene's textured table and block with its wrist camera (drawn by the
//! vision renderer), records the frames into a light-field stream, and renders a synthetic
//! photograph of the table, compared with the scene's true texture, and one at the block's top
//! (5 cm), where the block's footprint is found (at the table's height its top, out of focus,
//! lands shifted away from the cameras).

mod common;

use back_vision::grid::GridSpec;
use back_vision::scene::{GroundTruth, Placed, SceneSpec, Table};
use common::{scratch, text};
use std::process::Command;

const PROGRAM: &str = r#"
"baxter_left_camera" lf.setCamera -0.172 lf.setTableZ
0.002 0.2 0.2 0.57 0.48 lf.setGrid
0.55 0.45 0.2163 0 1 0 0 createEEPose assumePose
activateSensorStreaming 0.02 setGridSize
( ( xUp waitUntilAtCurrentPosition ) 4 replicateWord yUp waitUntilAtCurrentPosition
  ( xDown waitUntilAtCurrentPosition ) 4 replicateWord yUp waitUntilAtCurrentPosition ) 2 replicateWord
deactivateSensorStreaming lf.recordStats
0 lf.render lf.renderReport "table.png" sceneSaveObservedMapImage
0.05 lf.render "top.png" sceneSaveObservedMapImage
"#;

/// `back --robot baxter_left --scene raster.toml --fast PROGRAM [--stack]` in `dir`.
fn run_on_raster_scene(program: &std::path::Path, stack: bool, dir: &std::path::Path) -> std::process::Output {
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/scenes/raster.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_back"));
    cmd.args(["--robot", "baxter_left", "--scene"]).arg(&scene).arg("--fast").arg(program);
    if stack {
        cmd.arg("--stack");
    }
    cmd.current_dir(dir).output().expect("back runs")
}

#[test]
fn a_simulated_arm_scans_the_table_into_a_synthetic_photograph() {
    let d = scratch("robots_vision");
    std::fs::write(d.join("scan.back"), PROGRAM).expect("program");
    let o = run_on_raster_scene(std::path::Path::new("scan.back"), true, &d);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let st: Vec<i64> = text(&o.stdout).lines().map(|l| l.parse().expect("an Int")).collect();
    let (kept, dropped, used, skipped, rays) = (st[0], st[1], st[2], st[3], st[4]);
    assert!(kept >= 20 && dropped == 0, "{st:?}");
    assert_eq!((used, skipped), (kept, 0));
    assert!(rays > 500_000, "{rays}");

    // The truth, in the vision frame (table at Z = 0): the block's footprint and the texture.
    let block = SceneSpec::custom_object("block", [0.04, 0.04, 0.05], false, [200.0, 40.0, 40.0], true);
    let spec = SceneSpec::new(Table::MagicPaper, vec![Placed { kind: block, x: 0.57, y: 0.48, theta: 0.0 }], 1);
    let grid = GridSpec::from_extent(0.002, [0.2, 0.2], [0.57, 0.48, 0.0], 1, u64::MAX).expect("grid");
    let truth = GroundTruth::at_grid(&spec, &grid);
    let photo = image::open(d.join("table.png")).expect("the photograph").to_rgb8();
    assert_eq!(photo.dimensions(), (grid.nx, grid.ny));
    let (mut se, mut n) = (0.0, 0.0);
    let top = image::open(d.join("top.png")).expect("the photograph of the block's top").to_rgb8();
    let (mut red_cols, mut red_rows) = (vec![0u32; grid.nx as usize], vec![0u32; grid.ny as usize]);
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let px = photo.get_pixel(i, grid.ny - 1 - j).0;
            let k = grid.index(i, j);
            let t = top.get_pixel(i, grid.ny - 1 - j).0;
            let is_red = t[0] > 150 && t[1] < 90 && t[2] < 90;
            if is_red {
                red_cols[i as usize] += 1;
                red_rows[j as usize] += 1;
            }
            // PSNR outside the block (1 cm off its edges), where the photograph was observed.
            let (x, y) = grid.cell_centre(i, j);
            let near_block = (x - 0.0).abs() < 0.03 && (y - 0.0).abs() < 0.03;
            if truth.label[k] == 0 && !near_block && px != [0, 0, 0] {
                for (p, a) in px.iter().zip(truth.albedo[k]) {
                    se += (f64::from(*p) - f64::from(a)).powi(2);
                    n += 1.0;
                }
            }
        }
    }
    let psnr = 10.0 * (255.0f64.powi(2) / (se / n)).log10();
    assert!(n > 3.0 * 5000.0, "{n}");
    eprintln!("PSNR {psnr:.1} dB outside the block");
    assert!(psnr >= 25.0, "PSNR {psnr:.1} dB outside the block");
    // The red footprint is the block's: x, y in [−0.02, 0.02] around the grid centre, ± 3 mm.
    // (Columns and rows where at least half the block's 20 cells are red; the table's texture
    // has a few reddish cells of its own.)
    let span = |counts: &[u32]| {
        let on: Vec<u32> = (0..counts.len() as u32).filter(|&k| counts[k as usize] >= 10).collect();
        (*on.first().expect("a red block"), *on.last().expect("a red block"))
    };
    let ((c0, c1), (r0, r1)) = (span(&red_cols), span(&red_rows));
    let red = (c0, c1, r0, r1);
    let (x0, _) = grid.cell_centre(c0, 0);
    let (x1, _) = grid.cell_centre(c1, 0);
    let (_, y0) = grid.cell_centre(0, r0);
    let (_, y1) = grid.cell_centre(0, r1);
    eprintln!("footprint x {x0:.3} … {x1:.3}, y {y0:.3} … {y1:.3}");
    for (got, want) in [(x0, -0.02), (x1, 0.02), (y0, -0.02), (y1, 0.02)] {
        assert!((got - want).abs() <= 0.003 + 0.001, "footprint edge {got:.4} vs {want} ({red:?})");
    }
}

#[test]
fn the_light_field_example_writes_its_two_images() {
    let d = scratch("light_field_example");
    let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/baxter_light_field.back");
    let o = run_on_raster_scene(&example, false, &d);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for f in ["light-field-table.png", "light-field-depth.png"] {
        let img = image::open(d.join(f)).expect(f).to_rgb8();
        assert_eq!(img.dimensions(), (101, 101), "{f}");
    }
}

#[test]
fn an_object_with_a_look_is_drawn_as_that_renderer_object_and_an_unknown_look_is_refused() {
    let d = scratch("look");
    // A 4.4 cm cylinder that the camera sees as the renderer's red strawberry (the sim's own
    // colour for it would be grey).
    let scene =
        "seed = 1\ntable = { surface_z = -0.172, extent = [[-1.0, 1.5], [-1.5, 1.5]], texture = \"magic_paper\" }\n\
                 [[object]]\nname = \"berry\"\nshape = \"cylinder\"\nsize = [0.044, 0.044]\nat = [0.57, 0.48, 0.0]\n\
                 look = \"strawberry\"\ngraspable = true\n";
    std::fs::write(d.join("berry.toml"), scene).expect("scene");
    let program = "\"baxter_left_camera\" lf.setCamera -0.172 lf.setTableZ 0.002 0.1 0.1 0.57 0.48 lf.setGrid
        0.57 0.48 0.2163 0 1 0 0 createEEPose assumePose waitUntilAtCurrentPosition
        0.57 truePose eePosePX + trueCameraPose eePosePX - 0.48 truePose eePosePY + trueCameraPose eePosePY -
        0.2163 0 1 0 0 createEEPose assumePose waitUntilAtCurrentPosition
        activateSensorStreaming 0.5 waitForSeconds deactivateSensorStreaming 0.044 lf.render \"top.png\" sceneSaveObservedMapImage";
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--scene", "berry.toml", "--fast", "-e", program])
        .current_dir(&d)
        .output()
        .expect("back runs");
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let img = image::open(d.join("top.png")).expect("png").to_rgb8();
    let p = img.get_pixel(img.width() / 2, img.height() / 2).0;
    assert!(p[0] > 120 && p[0] > 2 * p[1] && p[0] > 2 * p[2], "the strawberry's red at its middle: {p:?}");
    let bad = scene.replace("strawberry", "raspberry");
    std::fs::write(d.join("bad.toml"), bad).expect("scene");
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--scene", "bad.toml", "-e", "1"])
        .current_dir(&d)
        .output()
        .expect("back runs");
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(err.contains("object `berry` has look = \"raspberry\"") && err.contains("strawberry"), "{err}");
}

/// `back --robot baxter_left --scene robots/scenes/SCENE --fast examples/PROGRAM` in `dir`.
fn run_example(scene: &str, program: &str, dir: &std::path::Path) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--scene"])
        .arg(root.join("robots/scenes").join(scene))
        .arg("--fast")
        .arg(root.join("examples").join(program))
        .current_dir(dir)
        .output()
        .expect("back runs");
    assert_eq!(o.status.code(), Some(0), "{}{}", text(&o.stdout), text(&o.stderr));
}

/// The fraction of the pixels in [x0, x1) × [y0, y1) whose three channels are all ≥ 250.
fn saturated(img: &image::RgbImage, x: std::ops::Range<u32>, y: std::ops::Range<u32>) -> f64 {
    let n = (x.len() * y.len()) as f64;
    let hits = y
        .flat_map(|v| x.clone().map(move |u| (u, v)))
        .filter(|&(u, v)| img.get_pixel(u, v).0.iter().all(|c| *c >= 250));
    hits.count() as f64 / n
}

#[test]
fn a_point_scan_keeps_the_glass_blocks_highlight_and_a_line_scan_spreads_it() {
    // The glass block stands in the middle of the 20 cm photographs (1 mm cells): straight under
    // the still camera its flat top mirrors the light, in every frame; seen from along the
    // 28 cm line, only from a few of them.
    let d = scratch("point_and_line");
    run_example("shiny_and_clear.toml", "point_and_line_photographs.back", &d);
    let point = image::open(d.join("point-scan.png")).expect("point").to_rgb8();
    let line = image::open(d.join("line-scan.png")).expect("line").to_rgb8();
    assert_eq!(point.dimensions(), (201, 201));
    let (p, l) = (saturated(&point, 91..111, 91..111), saturated(&line, 91..111, 91..111));
    assert!(p > 0.5 && l < 0.1, "saturated on the glass block: point {p}, line {l}");
}

#[test]
fn running_water_glints_in_one_frame_and_a_spiral_of_frames_averages_the_glints_out() {
    let d = scratch("sink");
    run_example("sink.toml", "sink_photographs.back", &d);
    let one = image::open(d.join("sink-one-frame.png")).expect("one frame").to_rgb8();
    let spiral = image::open(d.join("sink-spiral.png")).expect("spiral").to_rgb8();
    assert_eq!(one.dimensions(), (241, 201));
    let (w, h) = one.dimensions();
    let (a, b) = (saturated(&one, 0..w, 0..h), saturated(&spiral, 0..w, 0..h));
    assert!(a > 0.02 && b < a / 2.0, "glints: one frame {a}, spiral {b}");
}

/// A scene file of Baxter's textured table with these boxes (name, size, x, look) parked at
/// y 0.8, away from the workspace.
fn write_parked_scene(path: &std::path::Path, seed: u64, boxes: &[(&str, &str, f64, &str)]) {
    let objects: String = boxes
        .iter()
        .map(|(name, size, x, look)| {
            format!("\n[[object]]\nname = \"{name}\"\nshape = \"box\"\nsize = {size}\nat = [{x}, 0.8, 0.0]\nlook = \"{look}\"\n")
        })
        .collect();
    let table = "table = { surface_z = -0.172, extent = [[-1.0, 1.5], [-1.5, 1.5]], texture = \"magic_paper\" }";
    std::fs::write(path, format!("seed = {seed}\n{table}\nfloor = {{ z = -0.9 }}\n{objects}"))
        .expect("writes the scene");
}

#[test]
fn a_tall_object_is_modelled_and_found_on_ml_depth_photographs_and_a_low_one_is_not() {
    // `localize_and_pick.back` measures each object's height when it captures its model; the
    // 12 cm duplo is then photographed all in focus, and found where it stands although it is
    // 3.5 cm from the first photograph's centre (in focus on the table, its top dragged the
    // estimate about 1 cm towards that centre).
    let d = scratch("tall_object");
    let scene = d.join("tall.toml");
    write_parked_scene(
        &scene,
        7,
        &[("duploTall", "[0.032, 0.032, 0.12]", 0.1, "duploTall"), ("clampS", "[0.06, 0.025, 0.019]", 0.24, "clampS")],
    );
    let params = r#"( "duploTall" "clampS" ) "objectNames" store ( ( "duploTall" 0.625 0.275 0.4 ( ) ) ) "trials" store
2 "scanTurns" store 0.02 "scanStep" store"#;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--scene"])
        .arg(&scene)
        .args(["--fast", "-e", params])
        .arg(root.join("examples/localize_and_pick.back"))
        .args(["-e", "' trialResults deref 0 get ' tallObjects deref", "--stack"])
        .current_dir(&d)
        .output()
        .expect("back runs");
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    let lines: Vec<&str> = out.lines().rev().take(2).collect();
    assert_eq!(lines[0], r#"( "duploTall" )"#, "only the duplo is tall:\n{out}");
    let result: Vec<&str> = lines[1].trim_matches(|c| c == '(' || c == ')' || c == ' ').split_whitespace().collect();
    assert_eq!(result[0], r#""duploTall""#, "{out}");
    let (x, y): (f64, f64) = (result[1].parse().expect("x"), result[2].parse().expect("y"));
    let error = 1e3 * (x - 0.625).hypot(y - 0.275);
    assert!(error < 3.0, "found {error:.1} mm off:\n{out}");
    assert_eq!(result[5], r#""duploTall""#, "classified: {out}");
    assert_eq!(result[6], "1", "picked: {out}");
}

#[test]
fn greedy_inference_finds_two_copies_of_an_object_apart_and_the_distinct_kind_only_one() {
    // Two clamps that look alike, one model: `lf.inferScene` places it on each (a cell one
    // placed clamp explains is out of the next search, so the second is not put on the first),
    // `lf.inferDistinctObjects` places it once.
    let d = scratch("distinct_objects");
    let scene = d.join("two_clamps.toml");
    let clamp = "[0.06, 0.025, 0.019]";
    write_parked_scene(&scene, 3, &[("clampA", clamp, 0.1, "clampS"), ("clampB", clamp, 0.3, "clampS")]);
    let program = r#""baxter_left_camera" lf.setCamera 0 currentTableZ - lf.setTableZ tableInit
( "sy" store "sx" store 0.002 0.16 0.16 sx sy lf.setGrid clearStreamBuffers sx sy cameraOver 0.02 setGridSize
  activateSensorStreaming 2 squareSpiral deactivateSensorStreaming 0 lf.render ) "( x y -- )" "photo" define
0.6 0.3 photo sceneSetBackgroundFromObserved
0.6 0.3 0 "clampA" simPlaceObject 0.6 0.3 photo tableUpdateMaps "clamp" lf.captureModel
0.6 0.265 0 "clampA" simPlaceObject 0.6 0.335 0.5 "clampB" simPlaceObject 0.6 0.3 photo tableUpdateMaps
2 lf.inferScene 0 scenePushSceneObjectPose eePosePY 1 scenePushSceneObjectPose eePosePY
sceneClearPredictedObjects tableUpdateMaps 2 lf.inferDistinctObjects"#;
    let o = Command::new(env!("CARGO_BIN_EXE_back"))
        .args(["--robot", "baxter_left", "--scene"])
        .arg(&scene)
        .args(["--fast", "-e", program, "--stack"])
        .current_dir(&d)
        .output()
        .expect("back runs");
    let out = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}{}", text(&o.stderr));
    let st: Vec<&str> = out.lines().collect();
    assert_eq!(st.len(), 4, "the stack, one value a line: {out}");
    assert_eq!(st[0], "2", "both clamps: {out}");
    let mut ys: Vec<f64> = st[1..3].iter().map(|v| v.parse().expect("a y")).collect();
    ys.sort_by(f64::total_cmp);
    assert!((ys[0] - 0.265).abs() < 0.005 && (ys[1] - 0.335).abs() < 0.005, "one on each: {out}");
    assert_eq!(st[3], "1", "distinct: the model once: {out}");
}
