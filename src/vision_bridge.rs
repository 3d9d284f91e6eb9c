//! Where the robot packs meet the vision pack (neither crate knows the other): a robot's camera
//! as a vision `CameraFeed`, and the vision tabletop renderer as the simulator's
//! `FrameRenderer`, so a simulated arm's wrist camera sees the textured table and its objects
//! and a Back program can record them into a light-field stream.

use back_robots::capability::{Camera, FrameRenderer, RenderScene};
use back_robots::words::RobotSession;
use back_vision::camera::CameraModel;
use back_vision::scene::{named_kinds, object_kind, Placed, Quality, SceneSpec, Table, Water};
use back_vision::{CameraFeed, FeedBatch, FeedImage, VisionPack};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// A robot camera's model in vision's terms: principal point = centre − crop, the axis
/// permutation = r, and the current hand offset.
fn vision_model(id: &str, m: &back_robots::capability::CameraModel, hand_offset: back_vision::Iso3) -> CameraModel {
    CameraModel {
        id: id.to_string(),
        width: m.width,
        height: m.height,
        mu: m.mu,
        kappa: m.kappa,
        principal: [m.center[0] - m.crop[0], m.center[1] - m.crop[1]],
        perm: m.r.map(|row| row.map(|v| v.round().clamp(-1.0, 1.0) as i8)),
        hand_offset,
    }
}

/// BGR pixels as RGB, or RGB as BGR (the same swap).
fn swap_red_blue(pixels: &[u8]) -> Vec<u8> {
    pixels.chunks_exact(3).flat_map(|p| [p[2], p[1], p[0]]).collect()
}

/// A robot's camera capability as a feed: its frames carry their EE pose, and their BGR
/// becomes RGB.
pub struct RobotCameraFeed {
    pub id: String,
    pub camera: Arc<dyn Camera>,
}

impl CameraFeed for RobotCameraFeed {
    fn model(&self) -> CameraModel {
        let offset = self.camera.hand_offset().unwrap_or_else(|_| back_vision::Iso3::identity());
        vision_model(&self.id, &self.camera.model(), offset)
    }

    fn drain(&self) -> FeedBatch {
        let frames = self.camera.take_frames().unwrap_or_default();
        let images = frames
            .iter()
            .map(|f| FeedImage {
                t: f.stamp,
                width: f.width,
                height: f.height,
                rgb: swap_red_blue(&f.bgr),
                ee_pose: Some(f.ee_pose),
            })
            .collect();
        FeedBatch { images, poses: vec![] }
    }

    fn set_active(&self, on: bool) {
        let _ = self.camera.set_subscribed(on);
    }
}

/// The vision renderer drawing the simulator's scene: the table plane becomes vision's Z = 0
/// (magic paper when the scene's table is textured, else its colour), and every object a box or
/// cylinder standing on it, textured with vision's waves over its colour (or its `look`); the
/// scene's light and water are vision's panel and water. Objects are drawn
/// where their base is in x and y; one lifted off the table (held in a gripper) is drawn
/// standing on it.
pub struct VisionRenderer {
    frames: AtomicU64,
    quality: Quality,
}

impl VisionRenderer {
    pub fn new(quality: Quality) -> VisionRenderer {
        VisionRenderer { frames: AtomicU64::new(0), quality }
    }
}

impl FrameRenderer for VisionRenderer {
    fn render(
        &self,
        scene: &RenderScene,
        model: &back_robots::capability::CameraModel,
        camera_pose: &back_vision::Iso3,
    ) -> Vec<u8> {
        let spec = SceneSpec {
            table: if scene.textured { Table::MagicPaper } else { Table::Uniform(scene.surface_color.map(f64::from)) },
            objects: scene
                .objects
                .iter()
                .map(|o| Placed {
                    kind: o.look.as_deref().and_then(object_kind).unwrap_or_else(|| {
                        SceneSpec::custom_object(&o.name, o.size, o.cylinder, o.color.map(f64::from), true)
                    }),
                    x: o.at[0],
                    y: o.at[1],
                    theta: o.yaw,
                })
                .collect(),
            seed: scene.seed,
            light: scene.light.unwrap_or([0.0, 0.0]),
            water: scene.water.map(|w| Water { extent: w.extent, depth: w.depth, ripple: w.ripple }),
        };
        let mut t_mc = *camera_pose;
        t_mc.translation.vector.z -= scene.surface_z;
        let cam = vision_model("render", model, back_vision::Iso3::identity());
        let frame = self.frames.fetch_add(1, Ordering::Relaxed);
        let image = spec.render_frame(&cam, &t_mc, frame, self.quality);
        swap_red_blue(&image.rgb)
    }
}

/// Every object's `look` must name an object the vision renderer draws.
pub fn check_looks(objects: &[back_robots::sim::SimObject]) -> Result<(), String> {
    for o in objects {
        if let Some(look) = o.look.as_deref().filter(|l| object_kind(l).is_none()) {
            let known: Vec<String> = named_kinds().into_iter().map(|k| k.name).collect();
            return Err(format!(
                "object `{}` has look = \"{look}\", which the renderer does not know (it knows {})",
                o.name,
                known.join(", ")
            ));
        }
    }
    Ok(())
}

/// Wires a robot session to the vision pack: the sim's cameras draw with the vision renderer,
/// every robot camera becomes the feed `<config>_camera`, and the recorder is pumped once per
/// world step. A scene object whose `look` the renderer does not know is the `Err`.
pub fn connect(session: &mut RobotSession, vision: &VisionPack) -> Result<(), String> {
    if let Some(world) = &session.world {
        if let Ok(mut w) = world.lock() {
            check_looks(&w.objects)?;
            w.set_renderer(Arc::new(VisionRenderer::new(Quality::Fast)));
        }
    }
    for robot in &session.robots {
        let r = robot.borrow();
        if let Some(camera) = r.handles.camera.clone() {
            let id = format!("{}_camera", r.handles.config.name());
            vision.attach_feed(&id, Arc::new(RobotCameraFeed { id: id.clone(), camera }));
        }
    }
    let vision = vision.clone();
    session.on_step(Box::new(move || vision.pump()));
    Ok(())
}
