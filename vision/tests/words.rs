//! The Back words of vision.md §18 on a machine with the vision pack: §23 tests 9 and 46 (bad
//! arguments leave the stack and the state as they were), and a scan → render → sweep → depth
//! → images session whose PNGs are read back from a scratch folder.
#![allow(clippy::unwrap_used)]

use back_lang::{builtins_with, CaptureOutput, Value, Vm};
use back_vision::{VisionConfig, VisionPack};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("back-vision-words-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn machine(dir: &std::path::Path) -> (Vm, CaptureOutput) {
    let pack = VisionPack::new(VisionConfig { data_dir: dir.to_path_buf(), ..VisionConfig::default() });
    let b = builtins_with(&[("vision", &pack)]).unwrap();
    let mut vm = Vm::new(b, "vision");
    vm.load_pack_sources().unwrap();
    let out = CaptureOutput::default();
    vm.set_output(Box::new(out.clone()));
    (vm, out)
}

/// Runs text; the error message if it failed.
fn run(vm: &mut Vm, text: &str) -> Option<String> {
    vm.run("<t>", text).err().map(|e| e.render().lines().next().unwrap_or("").to_string())
}

fn stack(vm: &Vm) -> Vec<String> {
    vm.data_stack().iter().map(Value::repr).collect()
}

#[test]
fn bad_arguments_are_refused_and_change_nothing() {
    let d = scratch("bad");
    let (mut vm, _) = machine(&d);
    // §23 test 9: an absurd grid names its cell count and the limit; the old grid stays.
    let e = run(&mut vm, "1e-4 100 100 0 0 lf.setGrid").unwrap();
    assert!(e.contains("`lf.setGrid`") && e.contains("1000002000001") && e.contains("2147483648"), "{e}");
    assert_eq!(stack(&vm).len(), 5, "the arguments are back on the stack");
    vm.clear_stacks();
    let e = run(&mut vm, "0 0.5 0.5 0 0 lf.setGrid").unwrap();
    assert!(e.contains("`lf.setGrid`: a grid needs a positive extent and cell size"), "{e}");
    vm.clear_stacks();
    // The default grid is still there: a point 0.2 m off the centre lies on it (251 × 2 mm).
    assert_eq!(run(&mut vm, "0.2 0.2 lf.heightAt"), None);
    assert_eq!(stack(&vm), ["nan"], "no heights yet, but on the grid");
    vm.clear_stacks();
    // §23 test 46.
    let e = run(&mut vm, "\"a\" lf.render").unwrap();
    assert!(e.contains("`lf.render` expected a number, found \"a\""), "{e}");
    assert_eq!(stack(&vm), ["\"a\""]);
    vm.clear_stacks();
    let e = run(&mut vm, "\"ci_wrist\" lf.setCamera \"flat\" \"point 2\" 1 lf.synthStream pop nan lf.render").unwrap();
    assert!(e.contains("`lf.render`: the plane height must be a finite number"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "2.0 lf.setImageCap").unwrap();
    assert!(e.contains("`lf.setImageCap` expected an integer, found 2.0"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"nowhere\" lf.setCamera").unwrap();
    assert!(e.contains("no camera `nowhere`"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"moon\" \"spiral 4\" 1 lf.synthStream").unwrap();
    assert!(e.contains("unknown scene `moon`"), "{e}");
    assert_eq!(stack(&vm).len(), 3);
    vm.clear_stacks();
    let e = run(&mut vm, "clearStreamBuffers 0 lf.render").unwrap();
    assert!(e.contains("`lf.render`: the stream has no frames"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "lf.depthML").unwrap();
    assert!(e.contains("no focus sweep has run"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "0.1 0 0.01 lf.sweep").unwrap();
    assert!(e.contains("`lf.sweep`"), "{e}");
    assert_eq!(stack(&vm).len(), 3);
}

#[test]
fn a_scan_renders_sweeps_and_writes_its_images() {
    let d = scratch("session");
    let (mut vm, out) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"clampS\" \"spiral 48\" 7 lf.synthStream streamImageBufferSize
        0 lf.render lf.renderReport \"m.png\" sceneSaveObservedMapImage \"v.png\" lf.saveVariance \"c.png\" lf.saveCounts
        0 0.05 0.005 lf.sweep lf.depthML \"d.png\" lf.saveDepth \"r.png\" lf.saveDepthRaw
        0 0 lf.heightAt 0.1 0.1 lf.heightAt";
    assert_eq!(run(&mut vm, program), None);
    let st = stack(&vm);
    assert_eq!(&st[..2], ["48", "48"], "{st:?}");
    assert_eq!(st[3], "0", "no frame skipped");
    let rays: i64 = st[4].parse().unwrap();
    assert!(rays > 1_000_000, "{rays}");
    assert_eq!(st[5], "11", "planes 0 … 0.05");
    // clampS is 1.9 cm tall: the nearest plane is 0.02; the table is 0.
    assert_eq!(&st[6..], ["0.02", "0.0"]);
    assert_eq!(out.text(), "", "the full-image aperture fits: no warning");
    for f in ["m.png", "v.png", "c.png", "d.png"] {
        let img = image::open(d.join(f)).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (251, 251), "{f}");
    }
    let raw = image::open(d.join("r.png")).unwrap().to_luma16();
    // The centre cell (125, 125) is row 125: the clamp's top, 0.02 m → 10200.
    assert_eq!(raw.get_pixel(125, 125).0[0], 10_200);
}

#[test]
fn an_empty_table_rescanned_shows_no_change() {
    // §23 test 47: the end-to-end session, with the full 320 × 200 image as the aperture.
    let d = scratch("change");
    let (mut vm, _) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"flat\" \"spiral 48\" 7 lf.synthStream pop tableInit 0 lf.render
        \"m.png\" sceneSaveObservedMapImage \"v.png\" lf.saveVariance sceneSetBackgroundFromObserved
        clearStreamBuffers \"flat\" \"spiral 48\" 8 lf.synthStream pop 0 lf.render tableUpdateMaps
        0.5 sceneCountDiscrepantCells scenePushTotalDiscrepancy \"dd.png\" sceneSaveDiscrepancyDensityImage";
    assert_eq!(run(&mut vm, program), None);
    let st = stack(&vm);
    let discrepant: f64 = st[0].parse().unwrap();
    for f in ["m.png", "v.png", "dd.png"] {
        assert_eq!(image::open(d.join(f)).unwrap().to_rgb8().dimensions(), (251, 251), "{f}");
    }
    // Valid cells: those both renders cover densely; well over 20 000 on this grid.
    assert!(discrepant <= 0.001 * 20_000.0, "{st:?}");
}

#[test]
fn streams_save_load_and_append_through_the_words() {
    let d = scratch("streams");
    let (mut vm, out) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera \"flat\" \"point 3\" 1 lf.synthStream pop \"s1\" lf.saveStream
        \"s1\" lf.loadStream \"s1\" lf.appendStream streamImageBufferSize";
    assert_eq!(run(&mut vm, program), None);
    assert_eq!(stack(&vm), ["3", "0", "3", "0", "6"]);
    assert_eq!(out.text(), "");
    let e = run(&mut vm, "\"s1\" lf.saveStream").unwrap();
    assert!(e.contains("`lf.saveStream`") && e.contains("is not empty"), "{e}");
    vm.clear_stacks();
    std::fs::remove_file(d.join("s1/images/000001.png")).unwrap();
    assert_eq!(run(&mut vm, "\"s1\" lf.loadStream"), None);
    assert_eq!(stack(&vm), ["2", "1"]);
    assert_eq!(out.text(), "warning: frame 1: image images/000001.png is missing\n");
    vm.clear_stacks();
    let e = run(&mut vm, "\"nowhere\" lf.loadStream").unwrap();
    assert!(e.contains("`lf.loadStream`") && e.contains("stream.json"), "{e}");
}

#[test]
fn ein_style_grids_stacks_registers_cursors_and_map_files() {
    let d = scratch("ein");
    let (mut vm, _) = machine(&d);
    // §23 test 8: nx = 100 gives 101 (the grid's centre cell is then 50).
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"clampS\" \"spiral 48\" 7 lf.synthStream pop
        0.002 100 100 sceneInitDimensions
        0 lf.render scenePushOntoDepthStack 0.02 lf.render scenePushOntoDepthStack
        0.01 lf.render scenePushOntoDepthStack scenePushDepthStackSize
        tableReconstructMaxLikelihoodFromStack 0 0 lf.heightAt 0.08 0.08 lf.heightAt
        tableReconstructMarginalsFromStack 0 0 lf.heightAt
        1 sceneRecallDepthStackIndex 0.08 0.08 lf.heightAt
        \"obs\" sceneSaveObservedMap sceneClearObservedMap \"obs\" sceneLoadObservedMap 0.08 0.08 lf.heightAt
        5 streamSetImageBufferCurrentIdx streamImageBufferCurrentIdx streamPoseForCurrentImage eePosePZ
        5 lf.framePose eePosePZ";
    assert_eq!(run(&mut vm, program), None);
    let st = stack(&vm);
    assert_eq!(st[0], "3", "{st:?}");
    assert_eq!(&st[1..3], ["0.02", "0.0"], "ML over the stack: the clamp's top, the table");
    let marginal: f64 = st[3].parse().unwrap();
    assert!(marginal > 0.0 && marginal <= 0.02, "{st:?}");
    assert_eq!(st[4], "0.02", "plane 1 of the stack is the 0.02 render");
    assert_eq!(st[5], "0.02", "the map file brings the heights back");
    assert_eq!(st[6], "5");
    let ee_z: f64 = st[7].parse().unwrap();
    assert!((ee_z - 0.3883).abs() < 0.003, "the scan's EE height, with encoder noise: {ee_z}");
    let camera_z: f64 = st[8].parse().unwrap();
    assert!((camera_z - (0.3883 - 0.01589)).abs() < 1e-3, "{camera_z}");
    assert!(d.join("maps/obs.lfmap").is_file());
    vm.clear_stacks();
    let e = run(&mut vm, "99 streamSetImageBufferCurrentIdx").unwrap();
    assert!(e.contains("frame 99 is not in the stream of 48 frames"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"../x\" sceneLoadObservedMap").unwrap();
    assert!(e.contains("plain name"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"missing\" sceneLoadBackgroundMap").unwrap();
    assert!(e.contains("`sceneLoadBackgroundMap`") && e.contains("missing.lfmap"), "{e}");
}

#[test]
fn models_are_captured_localized_classified_and_scored_through_the_words() {
    // §23 tests 35 (the background-only half) and 46 (what the words push).
    let d = scratch("models");
    let (mut vm, _) = machine(&d);
    let setup = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"flat\" \"spiral 48\" 1 lf.synthStream pop 0 lf.render sceneSetBackgroundFromObserved
        clearStreamBuffers \"clampS\" \"spiral 48\" 2 lf.synthStream pop 0 lf.render tableUpdateMaps
        \"clampS\" lf.captureModel lf.modelCount
        clearStreamBuffers \"clampS\" \"spiral 48\" 3 lf.synthStream pop 0 lf.render tableUpdateMaps
        \"clampS\" lf.localize";
    assert_eq!(run(&mut vm, setup), None);
    let st: Vec<Value> = vm.data_stack().to_vec();
    assert_eq!(st[0].repr(), "1");
    assert!(st[1..].iter().all(|v| matches!(v, Value::Double(_))), "{st:?}");
    let n = |v: &Value| v.as_f64().unwrap();
    assert!(n(&st[1]).abs() < 0.005 && n(&st[2]).abs() < 0.005, "the clamp is where it was captured: {st:?}");
    assert!(n(&st[4]) > 0.0);
    vm.clear_stacks();
    assert_eq!(run(&mut vm, "lf.classify \"clampS\" lf.setFocusedClass 0 0 0 sceneScoreObjectAtPose"), None);
    let st = stack(&vm);
    assert_eq!(st[0], "\"clampS\"");
    assert_eq!(st.len(), 6);
    vm.clear_stacks();
    // Greedy inference places the clamp once; with it predicted, nothing else scores.
    let infer = "scenePushTotalDiscrepancy 5 lf.inferScene scenePushNumSceneObjects 0 scenePushSceneObjectLabel
        0 scenePushSceneObjectPose eePosePX 0 lf.objectScore scenePushTotalDiscrepancy";
    assert_eq!(run(&mut vm, infer), None);
    let st = stack(&vm);
    assert_eq!(&st[1..4], ["1", "1", "\"clampS\""], "{st:?}");
    assert!(st[4].parse::<f64>().unwrap().abs() < 0.005 && st[5].parse::<f64>().unwrap() > 0.0, "{st:?}");
    let (before, after): (f64, f64) = (st[0].parse().unwrap(), st[6].parse().unwrap());
    assert!(after < before, "the prediction explains the clamp: {before} -> {after}");
    vm.clear_stacks();
    assert_eq!(run(&mut vm, "sceneClearPredictedObjects scenePushNumSceneObjects"), None);
    assert_eq!(stack(&vm), ["0"]);
    vm.clear_stacks();
    // A saved model loads back and finds the clamp as well as before.
    let files = "\"clampS\" lf.localize \"clampS\" lf.saveModel \"clampS\" sceneLoadObjectModel lf.modelCount \"clampS\" lf.localize
        streamWriteBuffersToDisk clearStreamBuffers populateStreamBuffers streamImageBufferSize";
    assert_eq!(run(&mut vm, files), None);
    let st = stack(&vm);
    assert_eq!(st[4], "1", "{st:?}");
    let (a, b): (f64, f64) = (st[3].parse().unwrap(), st[8].parse().unwrap());
    assert!((a - b).abs() <= 1e-3 * a.abs(), "the same score within the f32 density: {a} {b}");
    assert_eq!(st[9], "48");
    assert!(d.join("objects/clampS/model.lfmodel").is_file() && d.join("objects/clampS/stream/stream.json").is_file());
    vm.clear_stacks();
    let empty = "clearStreamBuffers \"flat\" \"spiral 48\" 4 lf.synthStream pop 0 lf.render tableUpdateMaps \"clampS\" lf.localize";
    assert_eq!(run(&mut vm, empty), None);
    let score = vm.data_stack().last().unwrap().as_f64().unwrap();
    assert!(score <= 0.0, "nothing to find on the bare table: {score}");
    vm.clear_stacks();
    assert_eq!(run(&mut vm, "scenePredictBestObject scenePushNumSceneObjects"), None);
    assert_eq!(stack(&vm), ["0"], "an object is never added with a score ≤ 0");
    vm.clear_stacks();
    let e = run(&mut vm, "\"duckie\" lf.localize").unwrap();
    assert!(e.contains("no model named `duckie`"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "2.0 lf.setOrientations").unwrap();
    assert!(e.contains("expected an integer"), "{e}");
}

#[test]
fn calibration_finds_the_magnification_again() {
    // §22 T7 (CI tier) and §23 test 40: μ starts 4 % high; calibrateFullMus brings it back within
    // one step (0.25 %), and the camera keeps the value lf.calibrate returned. A spiral, not the
    // spec's line scan: with the wrist camera's mount (image rows along −x) a scan along x only
    // sees μy; μx (along y) moves no ray between frames of a line along x.
    let d = scratch("calib");
    let (mut vm, _) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"calib\" \"spiral 48\" 5 lf.synthStream pop
        0.0048 1.04 * setCameraMuX 0.0049 1.04 * setCameraMuY calibrateFullMus cameraMuX cameraMuY
        \"muX\" cameraMuX 0.000012 4 lf.calibrate pop cameraMuX";
    assert_eq!(run(&mut vm, program), None);
    let st: Vec<f64> = vm.data_stack().iter().map(|v| v.as_f64().unwrap()).collect();
    let (mx, my) = (st[0], st[1]);
    assert!((mx / 0.0048 - 1.0).abs() <= 0.0025 + 1e-9, "μx {mx}");
    assert!((my / 0.0049 - 1.0).abs() <= 0.0025 + 1e-9, "μy {my}");
    assert_eq!(st[2], st[3], "the camera keeps the returned value");
    vm.clear_stacks();
    let e = run(&mut vm, "\"focal\" 1 1 4 lf.calibrate").unwrap();
    assert!(e.contains("unknown parameter `focal`"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "0 setCameraMuX").unwrap();
    assert!(e.contains("`setCameraMuX`") && e.contains("mux"), "{e}");
}

#[test]
fn epis_and_slabs_are_written_through_the_words() {
    let d = scratch("epi");
    let (mut vm, _) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"flat\" \"line 12\" 1 lf.synthStream pop
        100 \"row.png\" lf.imageEpi 125 0 16 \"epi.png\" lf.epi -0.01 -0.01 0.01 0.01 0 4 \"slab.png\" lf.slab";
    assert_eq!(run(&mut vm, program), None);
    let size = |f: &str| image::open(d.join(f)).unwrap().to_rgb8().dimensions();
    assert_eq!(size("row.png"), (320, 12));
    assert_eq!(size("epi.png"), (251, 16));
    assert_eq!(size("slab.png"), (44, 44), "11 × 11 cells of 4 × 4 bins");
    vm.clear_stacks();
    let e = run(&mut vm, "999 \"x.png\" lf.imageEpi").unwrap();
    assert!(e.contains("row 999 is outside"), "{e}");
}

#[test]
fn scenes_and_scans_can_be_json_files() {
    let d = scratch("json");
    std::fs::write(
        d.join("two.json"),
        r#"{"table": {"uniform": [150, 150, 150]}, "objects": [{"name": "clampS", "x": 0.03, "y": 0.0}, {"name": "duckie", "x": -0.05, "y": 0.02}]}"#,
    )
    .unwrap();
    std::fs::write(d.join("scan.json"), r#"{"line": {"frames": 6, "length": 0.1}}"#).unwrap();
    std::fs::write(d.join("bad.json"), r#"{"objects": [{"name": "unicorn", "x": 0, "y": 0}]}"#).unwrap();
    let (mut vm, _) = machine(&d);
    let program =
        "\"ci_wrist\" lf.setCamera \"two.json\" \"scan.json\" 3 lf.synthStream 200 sceneSetAngularApertureRows
        320 sceneSetAngularApertureCols 0 lf.render 0.03 0 lf.heightAt";
    assert_eq!(run(&mut vm, program), None);
    assert_eq!(stack(&vm)[0], "6");
    vm.clear_stacks();
    let e = run(&mut vm, "\"bad.json\" \"spiral 4\" 1 lf.synthStream").unwrap();
    assert!(e.contains("unknown object `unicorn`"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"missing.json\" \"spiral 4\" 1 lf.synthStream").unwrap();
    assert!(e.contains("missing.json"), "{e}");
}

#[test]
fn reflections_labels_and_poses_go_through_the_words() {
    let d = scratch("glare");
    let (mut vm, _) = machine(&d);
    // Masks need their pass first; a bad glare mode is refused and leaves its argument.
    let e = run(&mut vm, "\"u.png\" lf.saveUnobserved").unwrap();
    assert!(e.contains("`lf.saveUnobserved`") && e.contains("lf.labelRays"), "{e}");
    vm.clear_stacks();
    let e = run(&mut vm, "\"sideways\" lf.setGlareKeep").unwrap();
    assert!(e.contains("`lf.setGlareKeep`") && e.contains("sideways"), "{e}");
    assert_eq!(stack(&vm), ["\"sideways\""]);
    vm.clear_stacks();
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"clampS\" \"spiral 24\" 3 lf.synthStream pop
        0 0.03 0.01 lf.suppressReflections \"g.png\" lf.saveGlareMask \"gd.png\" lf.saveDepth
        \"similar\" lf.setGlareKeep 0 0.03 0.01 lf.suppressReflections
        -0.01 0.03 0.01 lf.labelRays \"u.png\" lf.saveUnobserved \"ld.png\" lf.saveDepth 0 0 lf.heightAt
        5 lf.framePose 0 1 lf.refinePoses lf.resetPoses 5 lf.framePose";
    assert_eq!(run(&mut vm, program), None);
    let st = stack(&vm);
    assert_eq!(st.len(), 7, "{st:?}");
    let (dissimilar, similar): (i64, i64) = (st[0].parse().unwrap(), st[1].parse().unwrap());
    assert!(dissimilar >= 0 && similar >= 0, "{st:?}");
    let changed: f64 = st[2].parse().unwrap();
    assert!((0.0..=1.0).contains(&changed), "{changed}");
    // A labelled height is one of the planes (NaN where no plane kept n_min rays).
    assert!(["nan", "-0.01", "0.0", "0.01", "0.02", "0.03"].contains(&st[3].as_str()), "{st:?}");
    let rms: f64 = st[5].parse().unwrap();
    assert!(rms < 0.002, "{rms}");
    assert_eq!(st[4], st[6], "the recorded pose is back");
    let glare = image::open(d.join("g.png")).unwrap().to_luma8();
    assert_eq!(glare.dimensions(), (251, 251));
    assert!(glare.pixels().all(|p| [0, 64, 255].contains(&p.0[0])));
    assert!(glare.pixels().any(|p| p.0[0] == 64));
    let unobserved = image::open(d.join("u.png")).unwrap().to_luma8();
    assert!(unobserved.pixels().all(|p| [0, 255].contains(&p.0[0])));
    // The spiral of 24 frames leaves the map's corners unobserved and observes cells around the
    // centre.
    assert_eq!(unobserved.get_pixel(0, 0).0[0], 255);
    assert!(unobserved.pixels().filter(|p| p.0[0] == 0).count() > 1000);
    for f in ["gd.png", "ld.png"] {
        assert_eq!(image::open(d.join(f)).unwrap().to_rgb8().dimensions(), (251, 251));
    }
}

/// vision.md §18.1: a long word runs as a job; its machine keeps the word pending (with its job's
/// token in the call stack) and takes new lines on top of it, and a failing job is the word's
/// error with its arguments left on the stack.
#[test]
fn long_words_run_as_jobs_while_their_machine_takes_other_lines() {
    use back_lang::Tick;
    let d = scratch("jobs");
    let (mut vm, _) = machine(&d);
    assert_eq!(run(&mut vm, "\"ci_wrist\" lf.setCamera \"flat\" \"spiral 48\" 7 lf.synthStream pop"), None);
    vm.submit("<t>", "0 lf.render lf.renderReport").unwrap();
    let tick = vm.tick();
    assert!(matches!(tick, Tick::Waiting(_)), "{tick:?}");
    let calls: Vec<String> = vm.call_stack_display().iter().map(Value::repr).collect();
    assert!(calls.iter().any(|c| c.contains("vision job")), "{calls:?}");
    assert!(calls.iter().any(|c| c == "lf.render"), "{calls:?}");
    // A line submitted while the render runs is done first, on top of it.
    assert_eq!(run(&mut vm, "2 3 +"), None);
    let s = stack(&vm);
    assert_eq!(s.len(), 4, "{s:?}");
    assert_eq!(s[0], "5");
    assert_eq!(s[1], "48", "every frame used");
    vm.clear_stacks();

    // Thrown away while pending: the job still ends, and the next words find the state free.
    vm.submit("<t>", "0.01 lf.render").unwrap();
    assert!(matches!(vm.tick(), Tick::Waiting(_)));
    vm.clear_stacks();
    assert_eq!(run(&mut vm, "0 lf.render lf.renderReport"), None);
    assert_eq!(stack(&vm)[0], "48");
    vm.clear_stacks();

    // A job that fails: the word's error, its argument back on the stack.
    let e = run(&mut vm, "\"no-such-stream\" lf.loadStream").unwrap();
    assert!(e.contains("`lf.loadStream`"), "{e}");
    assert_eq!(stack(&vm), ["\"no-such-stream\""]);
}

/// `lf.setEinCompat` switches the † items to Ein's choices and back: here the marginal's
/// weights (1/√E instead of Π var^(−1/2)) move the marginal height; turning it off gives the
/// default result again, bit for bit.
#[test]
fn ein_compat_switches_eins_choices_on_and_off() {
    let d = scratch("compat");
    let (mut vm, _) = machine(&d);
    assert_eq!(run(&mut vm, "\"ci_wrist\" lf.setCamera \"clampS\" \"spiral 16\" 3 lf.synthStream pop"), None);
    let marginal = "0 0.03 0.01 lf.sweep pop lf.depthMarginal 0.02 0.01 lf.heightAt";
    assert_eq!(run(&mut vm, marginal), None);
    assert_eq!(run(&mut vm, &format!("1 lf.setEinCompat {marginal} 0 lf.setEinCompat {marginal}")), None);
    let s = stack(&vm);
    assert_eq!(s.len(), 3, "{s:?}");
    assert_ne!(s[0], s[1], "Ein's weights move the marginal: {s:?}");
    assert_eq!(s[0], s[2], "off again is the default: {s:?}");
    vm.clear_stacks();
    let e = run(&mut vm, "lf.setEinCompat").unwrap();
    assert!(e.contains("`lf.setEinCompat`"), "{e}");
}

#[test]
fn a_raster_of_heights_becomes_a_north_up_colormap_png() {
    let d = scratch("rows");
    let (mut vm, _) = machine(&d);
    // Two rows of three readings: row 0 is the south row, and NaN is black.
    assert_eq!(run(&mut vm, "( ( 0 0.05 0.1 ) ( 0.1 nan 0 ) ) 0 0.1 \"h.png\" lf.saveHeightRows"), None);
    assert!(stack(&vm).is_empty());
    let img = image::open(d.join("h.png")).unwrap().to_rgb8();
    // 256 / 3 = 85 pixels per reading.
    assert_eq!(img.dimensions(), (255, 170));
    let at = |i: u32, j: u32| img.get_pixel(i * 85 + 40, (1 - j) * 85 + 40).0;
    assert_eq!(at(0, 0), at(2, 1), "the same height, the same colour");
    assert_eq!(at(2, 0), at(0, 1));
    assert_ne!(at(0, 0), at(2, 0));
    assert_eq!(at(1, 1), [0, 0, 0], "NaN");
    // Bad maps are refused with the stack as it was.
    for (text, want) in [
        ("( ) 0 1 \"x.png\" lf.saveHeightRows", "no readings"),
        ("( ( 1 \"a\" ) ) 0 1 \"x.png\" lf.saveHeightRows", "expected a list of rows of numbers"),
        ("( ( 1 2 ) ) 1 1 \"x.png\" lf.saveHeightRows", "must be finite and rising"),
        ("( ( 1 2 ) ) 0 nan \"x.png\" lf.saveHeightRows", "must be finite and rising"),
        ("( 1 2 ) 0 1 \"x.png\" lf.saveHeightRows", "expected a list of rows of numbers"),
    ] {
        vm.clear_stacks();
        let e = run(&mut vm, text).unwrap();
        assert!(e.contains("`lf.saveHeightRows`") && e.contains(want), "{text}: {e}");
        assert_eq!(stack(&vm).len(), 4, "{text}");
    }
    assert!(!d.join("x.png").exists());
}

#[test]
fn clear_models_forgets_every_model() {
    let d = scratch("clear_models");
    let (mut vm, _) = machine(&d);
    let program = "\"ci_wrist\" lf.setCamera 200 sceneSetAngularApertureRows 320 sceneSetAngularApertureCols
        \"flat\" \"spiral 24\" 3 lf.synthStream pop 0 lf.render sceneSetBackgroundFromObserved clearStreamBuffers
        \"clampS\" \"spiral 24\" 4 lf.synthStream pop 0 lf.render tableUpdateMaps \"clampS\" lf.captureModel
        lf.modelCount lf.clearModels lf.modelCount";
    assert_eq!(run(&mut vm, program), None);
    assert_eq!(stack(&vm), ["1", "0"]);
    let e = run(&mut vm, "\"clampS\" lf.localize").unwrap();
    assert!(e.contains("clampS"), "{e}");
}
