//! vision.md §20 as a property: random sequences of vision words with random, also absurd,
//! arguments never panic: each word works or is a runtime error, and the pack keeps answering.
#![allow(clippy::unwrap_used)]

use back_lang::{builtins_with, Vm};
use back_vision::{VisionConfig, VisionPack};
use proptest::prelude::*;

fn arg() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "-3", "0", "1", "2", "7", "0.5", "0.05", "-0.01", "1e9", "nan", "inf", "\"a\"", "\"m\"", "\"muX\"",
    ])
}

fn word() -> impl Strategy<Value = String> {
    let words: Vec<(&str, usize)> = vec![
        ("lf.render", 1),
        ("lf.sweep", 3),
        ("lf.setGrid", 5),
        ("lf.heightAt", 2),
        ("sceneSetAngularApertureRows", 1),
        ("sceneSetAngularBaffleCols", 1),
        ("sceneSetCellCountThreshold", 1),
        ("sceneSetMinSigmaSquared", 1),
        ("lf.setMaxTilt", 1),
        ("lf.setImageCap", 1),
        ("sceneSetBackgroundFromObserved", 0),
        ("sceneComposePredictedMap", 0),
        ("sceneUpdateDiscrepancy", 0),
        ("sceneCountDiscrepantCells", 1),
        ("lf.discrepancyAt", 2),
        ("lf.captureModel", 1),
        ("lf.localize", 1),
        ("lf.depthML", 0),
        ("lf.depthMarginal", 0),
        ("lf.setMarginalSharpness", 1),
        ("sceneInitDimensions", 3),
        ("lf.framePose", 1),
        ("streamSetImageBufferCurrentIdx", 1),
        ("lf.setOrientations", 1),
        ("lf.setSurround", 1),
        ("lf.setRefineCandidates", 1),
        ("lf.setHeightSigma", 1),
        ("setCameraMuX", 1),
        ("lf.calibrate", 4),
        ("sceneUpdateObservedFromStreamBufferAtZNoRecalcAll", 2),
        ("lf.setTableZ", 1),
        ("scenePushOntoDepthStack", 0),
        ("sceneMinDepthStackIntoRegister", 0),
        ("sceneRecallFromRegister", 0),
        ("sceneRecallDepthStackIndex", 1),
        ("lf.inferScene", 1),
        ("lf.inferDistinctObjects", 1),
        ("lf.setFocusedClass", 1),
        ("sceneAddPredictedFocusedObject", 3),
        ("scenePushSceneObjectPose", 1),
    ];
    (prop::sample::select(words), prop::collection::vec(arg(), 5))
        .prop_map(|((w, n), args)| format!("{} {w}", args[..n].join(" ")))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_vision_words_never_panic(words in prop::collection::vec(word(), 1..12)) {
        let pack = VisionPack::new(VisionConfig { data_dir: std::env::temp_dir(), ..VisionConfig::default() });
        let b = builtins_with(&[("vision", &pack)]).unwrap();
        let mut vm = Vm::new(b, "prop");
        vm.set_output(Box::new(std::io::sink()));
        vm.run("<setup>", "\"ci_wrist\" lf.setCamera \"clampS\" \"point 3\" 1 lf.synthStream pop 0.004 0.2 0.2 0 0 lf.setGrid").unwrap();
        for text in &words {
            // Whatever the arguments, the word works or is a runtime error; a panic fails the
            // property. Afterwards the pack still answers.
            let _ = vm.run("<prop>", text);
            vm.clear_stacks();
        }
        prop_assert!(vm.run("<after>", "streamImageBufferSize").is_ok());
    }
}
