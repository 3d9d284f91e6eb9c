//! `SimWorld`: the scene, one model per simulated config ("part"), the clock and the log of
//! events; `step` advances everything by one tick in a fixed order (§7.1), with no wall clock,
//! threads or hash-order iteration, so the same inputs give bit-identical traces.

use super::clock::{SimClock, DT, DT_NS};
use super::objects::{cast_ray, place_objects, rest_height, SimObject};
use super::parts::{ArmSim, BaseSim, EeSim, HeadSim, TorsoSim};
use super::scene::Scene;
use crate::capability::{Frame, FrameRenderer, Pose, RenderObject, RenderScene, WaterSurface};
use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use std::sync::Arc;

/// A part's model.
#[derive(Clone, Debug)]
pub enum PartModel {
    Arm(Box<ArmSim>),
    Base(Box<BaseSim>),
    /// A head shared by the configs of one robot (both Baxter arms have `head` capability).
    Head(HeadSim),
    Torso(TorsoSim),
    Drone(Box<super::drone::DroneSim>),
    Aibo(Box<super::aibo::AiboSim>),
}

/// Which physical robot a part belongs to: parts of one robot share frames (the PR2's arms sit
/// on its base and torso) and state (Baxter's head and display).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotId {
    Baxter,
    Pr2,
    /// Robots that stand alone (Aibo, drones), by part index.
    Own(usize),
}

#[derive(Clone, Debug)]
pub struct Part {
    /// The config name.
    pub name: String,
    pub robot: RobotId,
    pub model: PartModel,
}

/// Something tests look for afterwards (§7.4: pick and release events).
#[derive(Clone, Debug, PartialEq)]
pub enum SimEvent {
    Picked { time: f64, part: String, object: String, pose: Isometry3<f64> },
    Released { time: f64, part: String, object: String, pose: Isometry3<f64> },
}

/// One sample of a part's true pose (the trace tests compare).
#[derive(Clone, Debug, PartialEq)]
pub struct TraceSample {
    pub time: f64,
    pub pose: Pose,
}

/// Baxter's head lights, sonar LEDs, face and fan (§6.8): state tests can read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DisplayState {
    pub red_halo: f64,
    pub green_halo: f64,
    pub sonar_leds: u16,
    pub sonar_enabled: bool,
    pub face: String,
    pub fan: String,
    pub fan_level: f64,
}

/// The flat-colour renderer of back-robots' own tests: the same rays as the camera model,
/// albedo only (table colour, object colours, black where nothing is hit).
pub struct FlatRenderer;

impl FrameRenderer for FlatRenderer {
    fn render(&self, scene: &RenderScene, model: &crate::capability::CameraModel, camera_pose: &Pose) -> Vec<u8> {
        let (w, h) = (model.width as usize, model.height as usize);
        let mut out = vec![0u8; w * h * 3];
        let origin = Point3::from(camera_pose.translation.vector);
        let objects: Vec<SimObject> = scene
            .objects
            .iter()
            .map(|o| SimObject {
                name: o.name.clone(),
                cylinder: o.cylinder,
                size: o.size,
                position: o.at,
                yaw: o.yaw,
                color: o.color,
                look: None,
                graspable: false,
                carried_by: None,
            })
            .collect();
        for v in 0..h {
            for u in 0..w {
                let r = model.ray(u as f64, v as f64);
                let d = camera_pose.rotation * Vector3::new(r[0], r[1], r[2]).normalize();
                let mut best = (f64::INFINITY, [0u8; 3]);
                if d.z.abs() > 1e-12 {
                    let t = (scene.surface_z - origin.z) / d.z;
                    let p = origin + d * t;
                    let inside = scene
                        .extent
                        .is_none_or(|[[x0, x1], [y0, y1]]| (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y));
                    if t > 0.0 && inside {
                        best = (t, scene.surface_color);
                    }
                }
                for o in &objects {
                    if let Some(t) = o.intersect(&origin, &d) {
                        if t < best.0 {
                            best = (t, o.color);
                        }
                    }
                }
                let k = (v * w + u) * 3;
                // BGR.
                out[k] = best.1[2];
                out[k + 1] = best.1[1];
                out[k + 2] = best.1[0];
            }
        }
        out
    }
}

pub struct SimWorld {
    clock: SimClock,
    pub scene: Scene,
    pub objects: Vec<SimObject>,
    pub parts: Vec<Part>,
    pub events: Vec<SimEvent>,
    /// Every true-pose sample of the parts with an end effector, per part (tests).
    pub traces: Vec<Vec<TraceSample>>,
    /// Every range reading taken by `eeRange` (time, part, value), for tests.
    pub range_log: Vec<(f64, String, f64)>,
    pub display: DisplayState,
    /// Keep `traces` and `range_log` (tests turn it on; off by default so a long session does
    /// not grow without bound).
    pub tracing: bool,
    renderer: Arc<dyn FrameRenderer>,
    rng: u64,
}

impl SimWorld {
    pub fn new(scene: Scene, clock: SimClock) -> SimWorld {
        let objects = place_objects(&scene);
        let rng = scene.seed ^ 0x9E37_79B9_7F4A_7C15;
        SimWorld {
            clock,
            scene,
            objects,
            parts: vec![],
            events: vec![],
            traces: vec![],
            range_log: vec![],
            display: DisplayState {
                sonar_enabled: true,
                face: "neutral".into(),
                fan: "auto".into(),
                ..Default::default()
            },
            tracing: false,
            renderer: Arc::new(FlatRenderer),
            rng,
        }
    }

    pub fn clock(&self) -> &SimClock {
        &self.clock
    }

    /// Sim time in seconds.
    pub fn time(&self) -> f64 {
        self.clock.seconds()
    }

    /// The `back` binary plugs the vision renderer in here.
    pub fn set_renderer(&mut self, renderer: Arc<dyn FrameRenderer>) {
        self.renderer = renderer;
    }

    /// Adds a part; returns its index.
    pub fn add_part(&mut self, name: &str, robot: RobotId, model: PartModel) -> usize {
        self.parts.push(Part { name: name.to_string(), robot, model });
        self.traces.push(vec![]);
        self.parts.len() - 1
    }

    pub fn part_index(&self, name: &str) -> Option<usize> {
        self.parts.iter().position(|p| p.name == name)
    }

    /// A Gaussian sample (Box–Muller over SplitMix64), for sensor noise.
    pub fn gaussian(&mut self) -> f64 {
        let mut next = || {
            self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.rng;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (a, b) = (next().max(1e-300), next());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }

    /// The pose of a part's config frame in the world: the PR2's `base_link` rides on its base;
    /// every other frame is the world (Baxter's `base` coincides with the scene's frame).
    pub fn frame_to_world(&self, part: usize) -> Isometry3<f64> {
        let Some(p) = self.parts.get(part) else { return Isometry3::identity() };
        // A drone flies in its own `odom`, which `piDroneResetTransform` moves.
        if let PartModel::Drone(d) = &p.model {
            return d.odom;
        }
        if p.robot == RobotId::Pr2 && !matches!(p.model, PartModel::Base(_)) {
            for q in &self.parts {
                if let (RobotId::Pr2, PartModel::Base(b)) = (q.robot, &q.model) {
                    return b.ee.truth;
                }
            }
        }
        Isometry3::identity()
    }

    /// The PR2 torso lift (the default start height when no torso config is loaded).
    pub fn pr2_lift(&self) -> f64 {
        self.parts
            .iter()
            .find_map(|p| match (&p.robot, &p.model) {
                (RobotId::Pr2, PartModel::Torso(t)) => Some(t.position),
                _ => None,
            })
            .unwrap_or(crate::pr2::START_LIFT)
    }

    /// Takes the first sensor samples at the current time, so a fresh world has readings.
    pub fn prime(&mut self) {
        let now = self.time();
        for i in 0..self.parts.len() {
            self.sample_range(i, now);
            if let PartModel::Aibo(_) = self.parts[i].model {
                self.sample_aibo(i);
            }
        }
    }

    /// Advances the world by one tick (§7.1).
    pub fn step(&mut self) {
        let now = self.time() + DT;
        // (2) integrate every part, in config-load order.
        let lift = self.pr2_lift();
        for i in 0..self.parts.len() {
            match &mut self.parts[i].model {
                PartModel::Arm(a) => {
                    if a.kind == super::parts::ArmKind::Pr2 && (a.lift - lift).abs() > 1e-12 {
                        a.lift = lift;
                        a.chain = crate::pr2::arm_chain(a.side, lift);
                        // Targets stay in base_link: the joints must be solved again.
                        if let Ok(p) = a.chain.forward(&a.joints) {
                            a.ee.truth = p;
                        }
                    }
                    a.step(DT);
                }
                PartModel::Base(b) => b.step(DT, now),
                PartModel::Head(h) => h.step(DT, now),
                PartModel::Torso(t) => t.step(DT),
                PartModel::Drone(d) => d.step(DT, now, &self.scene),
                PartModel::Aibo(a) => a.step(DT, now),
            }
        }
        // (1 and 3) grippers act; carried objects follow their grippers.
        for i in 0..self.parts.len() {
            self.step_gripper(i, now);
        }
        self.carry_objects();
        // (4) sensors.
        for i in 0..self.parts.len() {
            self.sample_range(i, now);
            self.render_due(i, now);
            if let PartModel::Aibo(_) = self.parts[i].model {
                self.sample_aibo(i);
            }
        }
        // (5) movement trackers and traces.
        for i in 0..self.parts.len() {
            let ee = match &mut self.parts[i].model {
                PartModel::Arm(a) => &mut a.ee,
                PartModel::Base(b) => &mut b.ee,
                PartModel::Drone(d) => &mut d.ee,
                _ => continue,
            };
            ee.sample(now);
            if self.tracing {
                self.traces[i].push(TraceSample { time: now, pose: ee.truth });
            }
        }
        // (6) time.
        self.clock.advance(DT_NS);
    }

    fn step_gripper(&mut self, i: usize, now: f64) {
        let frame = self.frame_to_world(i);
        let PartModel::Arm(arm) = &mut self.parts[i].model else { return };
        let (g_local, axis_local) = match &arm.gripper {
            Some(g) => (arm.grasp_point(g.finger_length_m), arm.closing_axis()),
            None => return,
        };
        let Some(g) = arm.gripper.as_mut() else { return };
        g.stamp = now;
        let rate = 100.0 / g.stroke_time_s.max(1e-6) * DT;
        let before = g.position;
        let d = g.command - g.position;
        if d.abs() > 1e-12 {
            g.position = if d.abs() <= rate { g.command } else { g.position + rate * d.signum() };
        }
        let closing = g.command < before;
        if d > 0.0 && g.holding.is_some() {
            // Opening releases what it holds.
            g.gripping = false;
            let held = g.holding.take();
            let part = self.parts[i].name.clone();
            if let Some(k) = held {
                self.release(k, &part, now);
            }
        } else if closing && g.holding.is_none() {
            let gw = frame * Point3::from(g_local);
            let axis = frame.rotation * axis_local;
            let opening = g.position / 100.0 * g.max_opening_m;
            let candidate = self.objects.iter().position(|o| {
                o.carried_by.is_none()
                    && o.footprint_contains(gw.x, gw.y, 0.005)
                    && gw.z >= o.position[2] - 0.005
                    && gw.z <= o.top() - 0.005
                    && o.width_along(&axis) <= before / 100.0 * g.max_opening_m + 1e-9
                    && o.width_along(&axis) >= opening - 1e-9
            });
            if let Some(k) = candidate {
                let width = self.objects[k].width_along(&axis);
                let ee_world = frame * arm.ee.truth;
                g.position = 100.0 * width / g.max_opening_m;
                g.command = g.position;
                g.gripping = true;
                g.holding = Some(k);
                let rel = ee_world.inverse() * self.objects[k].pose();
                self.objects[k].carried_by = Some((i, rel));
                self.events.push(SimEvent::Picked {
                    time: now,
                    part: self.parts[i].name.clone(),
                    object: self.objects[k].name.clone(),
                    pose: self.objects[k].pose(),
                });
            }
        }
        let PartModel::Arm(arm) = &mut self.parts[i].model else { return };
        if let Some(g) = arm.gripper.as_mut() {
            g.moving = (g.position - before).abs() > 1e-12;
            if g.command > before {
                g.gripping = false;
            }
        }
    }

    /// Sets a released object down on the highest surface under its centre, keeping its yaw.
    fn release(&mut self, k: usize, part: &str, now: f64) {
        self.objects[k].carried_by = None;
        let o = self.objects[k].clone();
        let z = rest_height(&self.scene, &self.objects, &o, o.position[2] + 1e-6);
        let z = if z > o.position[2] + 1e-6 { rest_height(&self.scene, &self.objects, &o, f64::INFINITY) } else { z };
        self.objects[k].position[2] = z;
        self.events.push(SimEvent::Released {
            time: now,
            part: part.to_string(),
            object: o.name.clone(),
            pose: self.objects[k].pose(),
        });
    }

    fn carry_objects(&mut self) {
        for k in 0..self.objects.len() {
            let Some((i, rel)) = self.objects[k].carried_by else { continue };
            let ee = match self.parts.get(i).map(|p| &p.model) {
                Some(PartModel::Arm(a)) => a.ee.truth,
                _ => continue,
            };
            let world = self.frame_to_world(i) * ee * rel;
            let t = world.translation.vector;
            let yaw = world.rotation.euler_angles().2;
            self.objects[k].position = [t.x, t.y, t.z];
            self.objects[k].yaw = yaw;
        }
    }

    /// The ray of an arm's or drone's range sensor in the world: origin and unit direction.
    pub fn range_ray(&self, i: usize) -> Option<(Point3<f64>, Vector3<f64>)> {
        let frame = self.frame_to_world(i);
        match &self.parts.get(i)?.model {
            PartModel::Arm(a) => {
                let r = a.range.as_ref()?;
                let ee = frame * a.ee.truth;
                let origin = ee * Point3::new(r.offset[0], r.offset[1], r.offset[2]);
                Some((origin, (ee.rotation * a.approach()).normalize()))
            }
            PartModel::Drone(d) => {
                let p = (frame * d.ee.truth).translation.vector;
                Some((Point3::new(p.x, p.y, p.z - 1e-6), -Vector3::z()))
            }
            _ => None,
        }
    }

    fn sample_range(&mut self, i: usize, now: f64) {
        let Some((o, d)) = self.range_ray(i) else { return };
        let hit = cast_ray(&self.scene, &self.objects, &o, &d);
        let noise = match &self.parts[i].model {
            PartModel::Arm(a) => a.range.as_ref().map_or(0.0, |r| r.noise_sigma),
            PartModel::Drone(d) => d.range.noise_sigma,
            _ => 0.0,
        };
        let n = if noise > 0.0 { noise * self.gaussian() } else { 0.0 };
        let r = match &mut self.parts[i].model {
            PartModel::Arm(a) => a.range.as_mut(),
            PartModel::Drone(d) => Some(&mut d.range),
            _ => None,
        };
        if let Some(r) = r {
            r.stamp = now;
            r.reading = hit.map(|t| t + n).filter(|t| *t >= r.min_range && *t <= r.max_range);
        }
    }

    /// What the renderer draws: the table (else the floor) and every object as it is now.
    pub fn render_scene(&self) -> RenderScene {
        let (surface_z, extent, color, textured) = match (&self.scene.table, &self.scene.floor) {
            (Some(t), _) => (t.surface_z, Some(t.extent), t.color.unwrap_or([200, 190, 170]), t.texture.is_some()),
            (None, Some(f)) => (f.z, None, f.color.unwrap_or([120, 120, 120]), f.texture.is_some()),
            (None, None) => (0.0, None, [0, 0, 0], false),
        };
        RenderScene {
            surface_z,
            extent,
            surface_color: color,
            textured,
            objects: self
                .objects
                .iter()
                .map(|o| RenderObject {
                    name: o.name.clone(),
                    at: o.position,
                    yaw: o.yaw,
                    size: o.size,
                    cylinder: o.cylinder,
                    color: o.color,
                    look: o.look.clone(),
                })
                .collect(),
            seed: self.scene.seed,
            light: self.scene.light.as_ref().map(|l| l.over),
            water: self.scene.water.as_ref().map(|w| WaterSurface {
                extent: w.extent,
                depth: w.depth,
                ripple: w.ripple,
            }),
        }
    }

    /// Renders a frame for a subscribed camera when one is due (lazy: nobody subscribed, no cost).
    fn render_due(&mut self, i: usize, now: f64) {
        let frame_world = self.frame_to_world(i);
        let (ee, cam) = match &self.parts[i].model {
            PartModel::Arm(a) => (a.ee.truth, a.camera.as_ref()),
            PartModel::Drone(d) => (d.ee.truth, d.camera.as_ref()),
            _ => return,
        };
        let Some(cam) = cam else { return };
        if !cam.subscribed || now + 1e-9 < cam.next_due {
            return;
        }
        let camera_pose = ee * cam.hand_offset;
        let world_pose = frame_world * camera_pose;
        let scene = self.render_scene();
        let bgr = self.renderer.render(&scene, &cam.model, &world_pose);
        let frame = Arc::new(Frame {
            stamp: now,
            camera: cam.name.clone(),
            width: cam.model.width,
            height: cam.model.height,
            bgr,
            camera_pose,
            ee_pose: ee,
            model: cam.model.clone(),
        });
        let cam = match &mut self.parts[i].model {
            PartModel::Arm(a) => a.camera.as_mut(),
            PartModel::Drone(d) => d.camera.as_mut(),
            _ => None,
        };
        if let Some(cam) = cam {
            // On the rate's own schedule (30 Hz on 100 Hz ticks is 30 frames a second, not 25);
            // after a gap (a new subscriber) the schedule starts again from now.
            let period = 1.0 / cam.rate_hz.max(1e-3);
            let next = cam.next_due + period;
            cam.next_due = if next > now { next } else { now + period };
            cam.pending.push(frame.clone());
            // Keep a bounded backlog: a subscriber that stops reading must not fill memory.
            if cam.pending.len() > 300 {
                cam.pending.remove(0);
            }
            cam.latest = Some(frame);
        }
    }

    fn sample_aibo(&mut self, i: usize) {
        let scene = &self.scene;
        let objects = &self.objects;
        if let PartModel::Aibo(a) = &mut self.parts[i].model {
            a.sample_sensors(scene, objects);
        }
    }

    /// The true pose of an end-effector part in the world frame.
    pub fn world_pose(&self, i: usize) -> Option<Isometry3<f64>> {
        let frame = self.frame_to_world(i);
        match &self.parts.get(i)?.model {
            PartModel::Arm(a) => Some(frame * a.ee.truth),
            PartModel::Base(b) => Some(b.ee.truth),
            PartModel::Drone(d) => Some(frame * d.ee.truth),
            _ => None,
        }
    }

    pub fn ee(&self, i: usize) -> Option<&EeSim> {
        match &self.parts.get(i)?.model {
            PartModel::Arm(a) => Some(&a.ee),
            PartModel::Base(b) => Some(&b.ee),
            PartModel::Drone(d) => Some(&d.ee),
            _ => None,
        }
    }

    pub fn ee_mut(&mut self, i: usize) -> Option<&mut EeSim> {
        match &mut self.parts.get_mut(i)?.model {
            PartModel::Arm(a) => Some(&mut a.ee),
            PartModel::Base(b) => Some(&mut b.ee),
            PartModel::Drone(d) => Some(&mut d.ee),
            _ => None,
        }
    }

    /// Test hook and `simDisplace`: push a part's true pose by `d` (config frame), like a hand.
    pub fn displace(&mut self, i: usize, d: [f64; 3]) {
        let Some(part) = self.parts.get_mut(i) else { return };
        match &mut part.model {
            PartModel::Arm(a) => {
                let moved = Translation3::new(d[0], d[1], d[2]) * a.ee.truth;
                if let Some(q) = a.solve_ik(&moved) {
                    a.joints = q;
                }
                a.ee.truth = moved;
            }
            PartModel::Base(b) => b.ee.truth = Translation3::new(d[0], d[1], 0.0) * b.ee.truth,
            PartModel::Drone(dr) => dr.ee.truth = Translation3::new(d[0], d[1], d[2]) * dr.ee.truth,
            _ => {}
        }
    }

    /// Test hook and `simBlock`: freeze or release a part's motion.
    pub fn block(&mut self, i: usize, on: bool) {
        if let Some(ee) = self.ee_mut(i) {
            ee.blocked = on;
        }
    }

    /// `simSpawnBox`: a box resting on the highest surface under (x, y).
    pub fn spawn_box(&mut self, name: &str, size: [f64; 3], x: f64, y: f64, yaw: f64) -> Result<(), String> {
        if self.objects.iter().any(|o| o.name == name) {
            return Err(format!("an object named `{name}` already exists"));
        }
        let mut o = SimObject {
            name: name.to_string(),
            cylinder: false,
            size,
            position: [x, y, 0.0],
            yaw,
            color: [200, 40, 40],
            look: None,
            graspable: true,
            carried_by: None,
        };
        o.position[2] = rest_height(&self.scene, &self.objects, &o, f64::INFINITY);
        self.objects.push(o);
        Ok(())
    }

    /// `simPlaceObject`: an object not in a gripper moved to rest at (x, y) with `yaw`, on the
    /// highest surface under it (like a hand putting it there between trials).
    pub fn place_object(&mut self, name: &str, x: f64, y: f64, yaw: f64) -> Result<(), String> {
        let Some(k) = self.objects.iter().position(|o| o.name == name) else {
            return Err(format!("no object named `{name}` in the scene"));
        };
        if self.objects[k].carried_by.is_some() {
            return Err(format!("`{name}` is in a gripper"));
        }
        let mut o = self.objects.remove(k);
        o.position = [x, y, 0.0];
        o.yaw = yaw;
        o.position[2] = rest_height(&self.scene, &self.objects, &o, f64::INFINITY);
        self.objects.insert(k, o);
        Ok(())
    }

    /// `simRemoveObject`; a held object is let go first.
    pub fn remove_object(&mut self, name: &str) -> Result<(), String> {
        let Some(k) = self.objects.iter().position(|o| o.name == name) else {
            return Err(format!("no object named `{name}` in the scene"));
        };
        self.objects.remove(k);
        for p in &mut self.parts {
            if let PartModel::Arm(a) = &mut p.model {
                if let Some(g) = a.gripper.as_mut() {
                    match g.holding {
                        Some(h) if h == k => {
                            g.holding = None;
                            g.gripping = false;
                        }
                        Some(h) if h > k => g.holding = Some(h - 1),
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    pub fn object(&self, name: &str) -> Option<&SimObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Steps `n` ticks (tests).
    pub fn step_n(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }
}
