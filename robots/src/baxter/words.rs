//! `BaxterPack`: the Baxter-only words (§6.8): halo and sonar lights, the face screen and the
//! torso fan. The rest of the Baxter set is generic (§6.2–§6.5); the prelude adds `goHome`
//! and `liftArm`.

use super::display::{Display, FaceImage, FACE_SIZE};
use crate::capability::{in_range, RobotError};
use crate::config::Kind;
use crate::words::{fail, register_table, w, Needs, RobotRef, RobotWord};
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, WordPack};
use std::sync::Arc;

const BAXTER: Needs = Needs::Kind(Kind::Baxter);

fn display(ctx: &Ctx, r: &RobotRef) -> Result<Arc<dyn Display>, RuntimeError> {
    let display = r.borrow().handles.display.clone();
    display
        .ok_or_else(|| fail(ctx, RobotError::NoCapability { config: r.borrow().name(), capability: "display".into() }))
}

fn level(ctx: &mut Ctx, what: &str) -> Result<f64, RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    in_range(what, v, 0.0, 100.0, false).map_err(|e| fail(ctx, e))?;
    Ok(v)
}

fn halo(c: &mut Ctx, r: &RobotRef, red: bool) -> Result<(), RuntimeError> {
    let v = level(c, "halo level")?;
    let d = display(c, r)?;
    if red { d.set_halo(Some(v), None) } else { d.set_halo(None, Some(v)) }.map_err(|e| fail(c, e))?;
    c.drop_args(1);
    Ok(())
}

fn face(c: &mut Ctx, r: &RobotRef, name: &str, image: Option<&FaceImage>) -> Result<(), RuntimeError> {
    display(c, r)?.show_face(name, image).map_err(|e| fail(c, e))
}

fn fan(c: &mut Ctx, r: &RobotRef, mode: &str) -> Result<(), RuntimeError> {
    display(c, r)?.set_fan(mode, None).map_err(|e| fail(c, e))
}

pub const WORDS: &[RobotWord] = &[
    w("setRedHalo", "( level -- )", BAXTER, "red halo light, 0..100", |c, r| halo(c, r, true)),
    w("setGreenHalo", "( level -- )", BAXTER, "green halo light, 0..100", |c, r| halo(c, r, false)),
    w("lightsOn", "( -- )", BAXTER, "every light on (halo 100, all sonar LEDs)", |c, r| {
        let d = display(c, r)?;
        d.set_halo(Some(100.0), Some(100.0)).and_then(|_| d.set_sonar_leds(0x0FFF)).map_err(|e| fail(c, e))
    }),
    w("lightsOff", "( -- )", BAXTER, "every light off", |c, r| {
        let d = display(c, r)?;
        d.set_halo(Some(0.0), Some(0.0)).and_then(|_| d.set_sonar_leds(0)).map_err(|e| fail(c, e))
    }),
    w("setSonarLed", "( bits -- )", BAXTER, "the sonar LED bits, 0..65535", |c, r| {
        let v = c.check(1, "an integer", |a| a[0].as_int())?;
        in_range("sonar LED bits", v as f64, 0.0, 65535.0, false).map_err(|e| fail(c, e))?;
        display(c, r)?.set_sonar_leds(v as u16).map_err(|e| fail(c, e))?;
        c.drop_args(1);
        Ok(())
    }),
    w("switchSonarLed", "( value led -- )", BAXTER, "one sonar LED: value 0|1, led 0..11", |c, r| {
        let (v, led) = c.check(2, "two integers", |a| Some((a[0].as_int()?, a[1].as_int()?)))?;
        if !(0..=1).contains(&v) {
            return Err(fail(
                c,
                RobotError::OutOfRange { what: "value".into(), value: v as f64, range: "0..1".into() },
            ));
        }
        if !(0..=11).contains(&led) {
            return Err(fail(
                c,
                RobotError::OutOfRange { what: "led".into(), value: led as f64, range: "0..11".into() },
            ));
        }
        let d = display(c, r)?;
        let bits = d.state().map_err(|e| fail(c, e))?.sonar_leds;
        let bits = if v == 1 { bits | (1 << led) } else { bits & !(1 << led) };
        d.set_sonar_leds(bits).map_err(|e| fail(c, e))?;
        c.drop_args(2);
        Ok(())
    }),
    w("silenceSonar", "( -- )", BAXTER, "sonar off", |c, r| {
        display(c, r)?.set_sonar_enabled(false).map_err(|e| fail(c, e))
    }),
    w("unSilenceSonar", "( -- )", BAXTER, "sonar on", |c, r| {
        display(c, r)?.set_sonar_enabled(true).map_err(|e| fail(c, e))
    }),
    w("happyFace", "( -- )", BAXTER, "show the shipped happy face", |c, r| face(c, r, "happy", None)),
    w("sadFace", "( -- )", BAXTER, "show the shipped sad face", |c, r| face(c, r, "sad", None)),
    w("neutralFace", "( -- )", BAXTER, "show the shipped neutral face", |c, r| face(c, r, "neutral", None)),
    w("blankFace", "( -- )", BAXTER, "show a blank face", |c, r| face(c, r, "blank", None)),
    w(
        "publishImageFileToFace",
        "( \"file\" -- )",
        BAXTER,
        "show a PNG file on the face screen (scaled to 1024×600)",
        |c, r| {
            let file = c.check(1, "a file name", |a| a[0].as_str().map(str::to_string))?;
            let img = image::ImageReader::open(&file)
                .map_err(|e| c.error(format!("cannot open `{file}`: {e}")))?
                .with_guessed_format()
                .map_err(|e| c.error(format!("cannot read `{file}`: {e}")))?
                .decode()
                .map_err(|e| c.error(format!("`{file}` is not an image this build reads (PNG): {e}")))?;
            let shown = format!("file {file} ({}x{} scaled to 1024x600)", img.width(), img.height());
            let (w, h) = FACE_SIZE;
            let rgb = img.resize_exact(w, h, image::imageops::FilterType::Triangle).to_rgb8();
            let bgr = rgb.pixels().flat_map(|p| [p[2], p[1], p[0]]).collect();
            face(c, r, &shown, Some(&FaceImage { width: w, height: h, bgr }))?;
            c.drop_args(1);
            Ok(())
        },
    ),
    w("publishWristViewToFace", "( -- )", BAXTER, "show the latest wrist camera frame", |c, r| {
        let cam = r.borrow().handles.camera.clone();
        let Some(cam) = cam else {
            return Err(fail(c, RobotError::NoCapability { config: r.borrow().name(), capability: "camera".into() }));
        };
        cam.set_subscribed(true).map_err(|e| fail(c, e))?;
        let latest = cam.latest().map_err(|e| fail(c, e))?;
        let shown = match &latest {
            Some(f) => format!("wrist frame at {:.2} s", f.stamp),
            None => "wrist view (no frame yet)".to_string(),
        };
        let image =
            latest.map(|f| FaceImage { width: f.value.width, height: f.value.height, bgr: f.value.bgr.clone() });
        face(c, r, &shown, image.as_ref())
    }),
    w("torsoFanOn", "( -- )", BAXTER, "torso fan on", |c, r| fan(c, r, "on")),
    w("torsoFanOff", "( -- )", BAXTER, "torso fan off", |c, r| fan(c, r, "off")),
    w("torsoFanAuto", "( -- )", BAXTER, "torso fan automatic", |c, r| fan(c, r, "auto")),
    w("setTorsoFanLevel", "( percent -- )", BAXTER, "torso fan level, 0..100", |c, r| {
        let v = level(c, "fan level")?;
        display(c, r)?.set_fan("on", Some(v)).map_err(|e| fail(c, e))?;
        c.drop_args(1);
        Ok(())
    }),
];

/// `BaxterPack`.
pub struct BaxterPack;

impl WordPack for BaxterPack {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        register_table(registry, WORDS)
    }
}
