//! `VisionPack` (vision.md §18): the Back words of the light-field pipeline, bound to one host
//! state behind a mutex (stream, focused camera, grid, settings, the observed map and the last
//! sweep). This is the only module that knows the VM. Words check every argument before they
//! change anything; a `VisionError` becomes "`word`: message".

use crate::calib::{calibrate, chroma_sharpness, set_param, Param};
use crate::camera::{CameraModel, FocalSurface};
use crate::compat::EinCompat;
use crate::discrepancy::{discrepancy, resample, Discrepancy, DiscrepancyMode, DiscrepancySettings};
use crate::error::VisionError;
use crate::grid::{CellStats, GridSpec, MapFile, ModelExtras, StatsMap, SumsMap, DEFAULT_MEMORY_LIMIT};
use crate::image_out::{
    counts_image, density_image, depth_image, depth_raw_image, glare_mask_image, height_rows_image, mean_image,
    save_png, unobserved_image, variance_image,
};
use crate::labelling::{label_rays, LabelSettings};
use crate::model::{
    capture, classify, compose, localize, score as model_score, without_placed, wrap, Located, ModelSettings,
    ObjectModel, PlacedModel,
};
use crate::poses::{refine_poses, reset_poses, RefineSettings};
use crate::reflection::{suppress_reflections, SuppressionMode};
use crate::render::{render, NoProgress, Progress, RenderReport, RenderSettings};
use crate::scene::{Quality, ScanOptions, ScanSpec, SceneSpec};
use crate::stream::{CameraFeed, LoadOptions, RecordStats, Recorder, Stream};
use crate::sweep::{planes, sweep, DepthRule, DepthSettings, MarginalWeight, SweepResult};
use back_lang::{Ctx, Registry, RegistryError, RuntimeError, Value, WordPack};
use jobs::{inputs_of, run_long, run_now, Out, Prepare, Reply, SharedJobs, Work};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

mod jobs;

/// Where relative paths resolve, the memory limit and the worker count.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionConfig {
    pub data_dir: PathBuf,
    pub memory_limit: u64,
}

impl Default for VisionConfig {
    fn default() -> Self {
        VisionConfig { data_dir: PathBuf::from("."), memory_limit: DEFAULT_MEMORY_LIMIT }
    }
}

/// The observed map: exact sums after a render or an ML depth, statistics after a marginal.
#[derive(Clone, Debug)]
enum Observed {
    Sums(SumsMap),
    Stats(StatsMap),
}

/// Everything the words share.
pub struct VisionState {
    config: VisionConfig,
    stream: Stream,
    camera: Option<CameraModel>,
    table_z: f64,
    grid: GridSpec,
    render: RenderSettings,
    depth: DepthSettings,
    observed: Observed,
    report: Option<RenderReport>,
    sweep: Option<SweepResult>,
    background: Option<StatsMap>,
    predicted: Option<StatsMap>,
    discrepancy: Option<Discrepancy>,
    change: DiscrepancySettings,
    feeds: std::collections::BTreeMap<String, Arc<dyn CameraFeed>>,
    /// The feed the focused camera comes from, if it does.
    focused_feed: Option<String>,
    recorder: Option<Recorder>,
    record_stats: Option<RecordStats>,
    /// The frame cursor of the Ein stream words.
    cursor: usize,
    /// Ein's depth stack (copies of the observed map) and its register.
    depth_stack: Vec<SumsMap>,
    register: Option<Observed>,
    models: Vec<ObjectModel>,
    focused_class: Option<String>,
    model_settings: ModelSettings,
    /// The predicted objects, in the order they were added (map-frame poses).
    placed: Vec<PlacedModel>,
    /// Sweeps leave their planes on the depth stack.
    keep_stack: bool,
    /// Ein's crop corner of the focused camera: principal point = centre − corner.
    crop: [f64; 2],
    /// Where long renders and sweeps report (the CLI's progress bar).
    progress: Arc<dyn Progress + Send>,
    /// Which rays reflection suppression keeps, and its last winner mask (§12).
    glare_mode: SuppressionMode,
    glare: Option<Vec<u8>>,
    /// The last labelling's unobserved cells (§14).
    unobserved: Option<Vec<bool>>,
    /// The plane range of the last sweep, suppression or labelling (for the depth colormap).
    depth_range: Option<(f64, f64)>,
    /// Which of Ein's behaviours to reproduce (`lf.setEinCompat`).
    compat: EinCompat,
}

impl VisionState {
    pub fn new(config: VisionConfig) -> VisionState {
        let grid = GridSpec::default_at(0.0);
        VisionState {
            config,
            stream: Stream::new(),
            camera: None,
            table_z: 0.0,
            observed: Observed::Sums(SumsMap::new(grid.clone())),
            grid,
            render: RenderSettings::default(),
            depth: DepthSettings::default(),
            report: None,
            sweep: None,
            background: None,
            predicted: None,
            discrepancy: None,
            change: DiscrepancySettings::default(),
            feeds: Default::default(),
            focused_feed: None,
            recorder: None,
            record_stats: None,
            cursor: 0,
            depth_stack: vec![],
            register: None,
            models: vec![],
            focused_class: None,
            model_settings: ModelSettings::default(),
            placed: vec![],
            keep_stack: false,
            crop: [0.0, 0.0],
            progress: Arc::new(NoProgress),
            glare_mode: SuppressionMode::default(),
            glare: None,
            unobserved: None,
            depth_range: None,
            compat: EinCompat::default(),
        }
    }

    /// Changes the focused camera (and the stream's camera of that id), validated first.
    fn update_camera(&mut self, f: impl FnOnce(&mut CameraModel)) -> Result<(), VisionError> {
        let Some(mut cam) = self.camera.clone() else { return Err(VisionError::NoCamera) };
        f(&mut cam);
        cam.validate()?;
        if let Some(c) = self.stream.cameras.get_mut(&cam.id) {
            *c = cam.clone();
        }
        self.camera = Some(cam);
        Ok(())
    }

    /// predicted := the background resampled, with the placed objects painted over it.
    fn compose(&mut self) -> Option<()> {
        let bg = resample(self.background.as_ref()?, &self.grid);
        self.predicted = Some(compose(&bg, &self.models, &self.placed, &self.model_settings()));
        Some(())
    }

    /// The discrepancy of observed against the current prediction.
    fn update_discrepancy(&mut self) -> Result<(), VisionError> {
        let Some(predicted) = self.predicted.as_ref() else {
            return Err(VisionError::InvalidArgument(
                "there is no predicted map (use sceneComposePredictedMap)".into(),
            ));
        };
        let settings = DiscrepancySettings { min_count: self.depth.min_count, ..self.change };
        self.discrepancy = Some(discrepancy(&self.observed_stats(), predicted, &settings)?);
        Ok(())
    }

    /// The model settings with the shared thresholds.
    fn model_settings(&self) -> ModelSettings {
        ModelSettings { min_count: self.depth.min_count, sigma2_min: self.depth.sigma2_min, ..self.model_settings }
    }

    /// The anchor's yaw: map-frame angles plus it are base-frame angles.
    fn map_yaw(&self) -> f64 {
        self.grid.anchor.rotation.euler_angles().2
    }

    /// A map-frame pose (x, y, θ) in the base frame.
    fn to_base(&self, l: &Located) -> (f64, f64, f64) {
        let p = self.grid.anchor * nalgebra::Point3::new(l.x, l.y, 0.0);
        (p.x, p.y, wrap(l.theta + self.map_yaw()))
    }

    /// A base-frame point on the table in map-frame (x, y).
    fn to_map(&self, x: f64, y: f64) -> (f64, f64) {
        let p = self.grid.anchor.inverse() * nalgebra::Point3::new(x, y, self.table_z);
        (p.x, p.y)
    }

    /// The grid cell under a base-frame point, if any.
    fn cell_at(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let (mx, my) = self.to_map(x, y);
        self.grid.cell_of(mx, my)
    }

    /// Moves whatever the recording feed has produced into the stream.
    fn pump(&mut self) {
        if let Some(r) = self.recorder.as_mut() {
            r.pump(&mut self.stream);
        }
    }

    /// A new grid or table height: the maps of the old one go (the background stays, and is
    /// resampled when the predicted map is composed).
    fn clear_scene(&mut self) {
        self.observed = Observed::Sums(SumsMap::new(self.grid.clone()));
        self.sweep = None;
        self.report = None;
        self.glare = None;
        self.unobserved = None;
        self.depth_range = None;
        self.predicted = None;
        self.discrepancy = None;
    }

    fn observed_stats(&self) -> StatsMap {
        StatsMap { grid: self.grid.clone(), cells: self.stats(), height: self.height().map(<[f32]>::to_vec) }
    }

    fn stats(&self) -> Vec<CellStats> {
        match &self.observed {
            Observed::Sums(m) => m.sums.iter().map(|s| CellStats::from_sums(s, self.depth.sigma2_min)).collect(),
            Observed::Stats(m) => m.cells.clone(),
        }
    }

    fn height(&self) -> Option<&[f32]> {
        match &self.observed {
            Observed::Sums(m) => m.height.as_deref(),
            Observed::Stats(m) => m.height.as_deref(),
        }
    }

    fn path(&self, p: &str) -> PathBuf {
        let p = PathBuf::from(p);
        if p.is_absolute() {
            p
        } else {
            self.config.data_dir.join(p)
        }
    }

    fn workers(&self) -> u64 {
        rayon::current_num_threads() as u64
    }
}

type Shared = Arc<Mutex<VisionState>>;

/// One row of the word table.
struct VisionWord {
    name: &'static str,
    effect: &'static str,
    doc: &'static str,
    run: Run,
}

/// How a word runs: at once on the machine, or as a job on the vision pool (`jobs`).
#[derive(Clone, Copy)]
enum Run {
    Now(fn(&mut Ctx, &mut VisionState) -> Result<(), RuntimeError>),
    Job(Prepare),
}

const fn w(
    name: &'static str,
    effect: &'static str,
    doc: &'static str,
    f: fn(&mut Ctx, &mut VisionState) -> Result<(), RuntimeError>,
) -> VisionWord {
    VisionWord { name, effect, doc, run: Run::Now(f) }
}

/// A long word: `prepare` checks the arguments, its work runs on the pool.
const fn job(name: &'static str, effect: &'static str, doc: &'static str, prepare: Prepare) -> VisionWord {
    VisionWord { name, effect, doc, run: Run::Job(prepare) }
}

/// A `VisionError` as a job's message.
fn msg(e: VisionError) -> String {
    e.to_string()
}

/// The light-field words, installed with their shared state. Clones share that state, so the
/// host keeps one to attach camera feeds and to pump the recorder once per tick.
#[derive(Clone)]
pub struct VisionPack {
    state: Shared,
    jobs: SharedJobs,
}

impl VisionPack {
    pub fn new(config: VisionConfig) -> VisionPack {
        VisionPack { state: Arc::new(Mutex::new(VisionState::new(config))), jobs: SharedJobs::default() }
    }

    /// Makes a camera feed available to `lf.setCamera` under `id`.
    pub fn attach_feed(&self, id: &str, feed: Arc<dyn CameraFeed>) {
        if let Ok(mut s) = self.state.lock() {
            s.feeds.insert(id.to_string(), feed);
        }
    }

    /// Long renders and sweeps report to `progress` (the CLI passes its progress bar).
    pub fn set_progress(&self, progress: Arc<dyn Progress + Send>) {
        if let Ok(mut s) = self.state.lock() {
            s.progress = progress;
        }
    }

    /// Whether a long word's job holds the vision state now (a lockstep host may hold its clock
    /// still meanwhile instead of stepping the world through the wait).
    pub fn busy(&self) -> bool {
        matches!(self.state.try_lock(), Err(std::sync::TryLockError::WouldBlock))
    }

    /// Drains the recording feed into the stream (the host calls this once per tick; while a job
    /// holds the state, the feed waits for the next tick).
    pub fn pump(&self) {
        if let Ok(mut s) = self.state.try_lock() {
            s.pump();
        }
    }
}

impl WordPack for VisionPack {
    fn install(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        for word in WORDS {
            let (state, jobs) = (self.state.clone(), self.jobs.clone());
            let inputs = inputs_of(word.effect);
            registry.word(word.name, word.effect).doc(word.doc).native(move |ctx| match word.run {
                Run::Now(f) => run_now(ctx, &state, inputs, f),
                Run::Job(prepare) => run_long(ctx, &state, &jobs, word.name, inputs, prepare),
            })?;
        }
        registry.source("vision.back", RECIPES);
        Ok(())
    }
}

fn fail(ctx: &Ctx, e: VisionError) -> RuntimeError {
    ctx.error(e)
}

/// The top value as a String, without popping it (the type error otherwise).
fn str_arg(ctx: &Ctx) -> Result<String, RuntimeError> {
    ctx.check(1, "a string", |a| match &a[0] {
        Value::Str(x) => Some(x.to_string()),
        _ => None,
    })
}

/// A finite number argument; `InvalidArgument` otherwise.
fn finite(ctx: &Ctx, what: &str, v: f64) -> Result<f64, RuntimeError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(fail(ctx, VisionError::InvalidArgument(format!("{what} must be a finite number, not {v}"))))
    }
}

/// A count argument: an Int in `lo..=hi`.
fn count(ctx: &mut Ctx, what: &str, lo: i64, hi: i64) -> Result<i64, RuntimeError> {
    let n = count_arg(ctx, what, lo, hi)?;
    ctx.drop_args(1);
    Ok(n)
}

/// The same without popping it.
fn count_arg(ctx: &Ctx, what: &str, lo: i64, hi: i64) -> Result<i64, RuntimeError> {
    let n = ctx.check(1, "an integer", |a| a[0].as_int())?;
    if n < lo || n > hi {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("{what} {n} is outside {lo}..={hi}"))));
    }
    Ok(n)
}

/// Prints at most 10 warning lines, then "… and N more".
fn warn(ctx: &mut Ctx, warnings: &[String]) {
    for w in warnings.iter().take(10) {
        ctx.print_line(&format!("warning: {w}"));
    }
    if warnings.len() > 10 {
        ctx.print_line(&format!("… and {} more", warnings.len() - 10));
    }
}

fn set_camera(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let id = str_arg(ctx)?;
    let feed = s.feeds.get(&id).map(|f| f.model());
    let cam = feed.clone().or_else(|| s.stream.cameras.get(&id).cloned()).or_else(|| CameraModel::preset(&id));
    let Some(cam) = cam else {
        let feeds: Vec<&str> = s.feeds.keys().map(String::as_str).collect();
        return Err(fail(
            ctx,
            VisionError::InvalidArgument(format!(
                "no camera `{id}` (feeds: {}; presets: baxter_wrist, ci_wrist)",
                if feeds.is_empty() { "none".to_string() } else { feeds.join(", ") }
            )),
        ));
    };
    ctx.drop_args(1);
    s.focused_feed = feed.map(|_| id);
    s.camera = Some(cam);
    s.crop = [0.0, 0.0];
    Ok(())
}

fn synth_stream(ctx: &Ctx, s: &VisionState) -> Result<Work, RuntimeError> {
    let (scene, scan, seed) = ctx.check(3, "two strings and an integer", |a| match (&a[0], &a[1], &a[2]) {
        (Value::Str(x), Value::Str(y), Value::Int(z)) => Some((x.to_string(), y.to_string(), *z)),
        _ => None,
    })?;
    // A preset name, or the path of a JSON file (relative to the data folder).
    let read = |p: &str| std::fs::read_to_string(s.path(p));
    let spec = if scene.ends_with(".json") {
        let text = read(&scene).map_err(|e| ctx.error(format!("{scene}: {e}")))?;
        SceneSpec::from_json(&text, seed as u64)
    } else {
        SceneSpec::preset(&scene, seed as u64)
    }
    .map_err(|e| fail(ctx, e))?;
    let scan = if scan.ends_with(".json") {
        let text = read(&scan).map_err(|e| ctx.error(format!("{scan}: {e}")))?;
        ScanSpec::from_json(&text)
    } else {
        ScanSpec::parse(&scan)
    }
    .map_err(|e| fail(ctx, e))?;
    Ok(Box::new(move |s: &mut VisionState| {
        let cam = s.camera.clone().unwrap_or_else(CameraModel::baxter_wrist);
        if s.stream.cameras.get(&cam.id).is_some_and(|c| *c != cam) {
            return Err(format!("the stream's camera `{}` differs from the focused one", cam.id));
        }
        let (synth, _) = spec.scan_frames(&cam, &scan, Quality::Standard, &ScanOptions::default()).map_err(msg)?;
        let n = synth.len();
        // Checked before the stream changes, so that a failure adds nothing.
        let mut stream = s.stream.clone();
        if !stream.cameras.contains_key(&cam.id) {
            stream.add_camera(cam.clone()).map_err(msg)?;
        }
        for (id, m) in synth.masks {
            stream.masks.entry(id).or_insert(m);
        }
        for f in synth.frames {
            stream.push(f).map_err(msg)?;
        }
        s.stream = stream;
        Ok(Reply::default().push(Out::Int(n as i64)))
    }))
}

fn set_grid(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let [cell, ex, ey, cx, cy] = ctx.check(5, "five numbers", |a| {
        let v: Vec<f64> = a.iter().map(Value::as_f64).collect::<Option<_>>()?;
        Some([v[0], v[1], v[2], v[3], v[4]])
    })?;
    let grid = GridSpec::from_extent(cell, [ex, ey], [cx, cy, s.table_z], s.workers(), s.config.memory_limit)
        .map_err(|e| fail(ctx, e))?;
    ctx.drop_args(5);
    s.grid = grid;
    s.clear_scene();
    Ok(())
}

fn set_table_z(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let z = ctx.check(1, "a number", |a| a[0].as_f64())?;
    finite(ctx, "the table height", z)?;
    ctx.drop_args(1);
    s.table_z = z;
    s.grid.anchor.translation.vector.z = z;
    s.clear_scene();
    Ok(())
}

fn render_plane(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let h = ctx.check(1, "a number", |a| a[0].as_f64())?;
    finite(ctx, "the plane height", h)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let (map, report) =
            render(&s.stream, &s.grid, FocalSurface::Height(h), &s.render, &*s.progress).map_err(msg)?;
        let reply = Reply::warnings(report.warnings.clone());
        s.observed = Observed::Sums(map);
        s.report = Some(report);
        Ok(reply)
    }))
}

fn render_report(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let r = s.report.clone().ok_or_else(|| ctx.error("nothing has been rendered yet"))?;
    ctx.push_int(r.frames_used as i64);
    ctx.push_int((r.skipped_tilt + r.skipped_not_in_front) as i64);
    ctx.push_int(r.rays_in_map as i64);
    Ok(())
}

fn focus_sweep(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let hs = plane_args(ctx)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let mut r = sweep(&s.stream, &s.grid, &hs, &s.render, s.depth, s.keep_stack, &*s.progress).map_err(msg)?;
        if let Some(stack) = r.stack.take() {
            s.depth_stack = stack;
        }
        let mut warnings: Vec<String> = r.reports.iter().flat_map(|r| r.warnings.clone()).collect();
        warnings.dedup();
        s.depth_range = range_of(&hs);
        s.sweep = Some(r);
        Ok(Reply::warnings(warnings).push(Out::Int(hs.len() as i64)))
    }))
}

/// The first and last plane.
fn range_of(hs: &[f64]) -> Option<(f64, f64)> {
    Some((*hs.first()?, *hs.last()?))
}

/// The three numbers of a plane list ( hLow hHigh dh ), checked, not yet popped.
fn plane_args(ctx: &Ctx) -> Result<Vec<f64>, RuntimeError> {
    let [lo, hi, dh] = ctx.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
    planes(lo, hi, dh).map_err(|e| fail(ctx, e))
}

fn suppress_word(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let hs = plane_args(ctx)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let r = suppress_reflections(&s.stream, &s.grid, &hs, &s.render, s.depth, s.glare_mode, &*s.progress)
            .map_err(msg)?;
        let reply = Reply::default().push(Out::Int(r.second_pass_cells as i64));
        s.observed = Observed::Sums(r.map);
        s.glare = Some(r.winner);
        s.depth_range = range_of(&hs);
        s.sweep = Some(r.first);
        Ok(reply)
    }))
}

/// The top value, a String naming one of `options`, as its value (not yet popped); otherwise
/// `InvalidArgument` listing the names.
fn choice<T: Copy>(ctx: &Ctx, what: &str, options: &[(&str, T)]) -> Result<T, RuntimeError> {
    let name = str_arg(ctx)?;
    options.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        fail(ctx, VisionError::InvalidArgument(format!("unknown {what} `{name}` ({})", names.join(" or "))))
    })
}

fn set_glare_keep(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let mode = choice(
        ctx,
        "glare mode",
        &[("dissimilar", SuppressionMode::Dissimilar), ("similar", SuppressionMode::Similar)],
    )?;
    ctx.drop_args(1);
    s.glare_mode = mode;
    Ok(())
}

fn save_glare_mask(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let mask =
        s.glare.as_ref().ok_or_else(|| ctx.error("no reflection suppression has run (use lf.suppressReflections)"))?;
    save_png(&glare_mask_image(&s.grid, mask), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn save_unobserved(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let mask = s.unobserved.as_ref().ok_or_else(|| ctx.error("no ray labelling has run (use lf.labelRays)"))?;
    save_png(&unobserved_image(&s.grid, mask), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn label_word(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let hs = plane_args(ctx)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let settings = LabelSettings { memory_limit: s.config.memory_limit, ..LabelSettings::default() };
        let r = label_rays(&s.stream, &s.grid, &hs, &s.render, s.depth, settings, &*s.progress).map_err(msg)?;
        let first = r.restarts.into_iter().next().ok_or("labelling ran no restart")?;
        let reply = Reply::default().push(Out::Double(first.changed.last().copied().unwrap_or(0.0)));
        s.observed = Observed::Sums(first.map);
        s.unobserved = Some(first.unobserved);
        s.depth_range = range_of(&hs);
        Ok(reply)
    }))
}

fn refine_word(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let (h, sweeps) = ctx.check(2, "a number and an integer", |a| Some((a[0].as_f64()?, a[1].as_int()?)))?;
    finite(ctx, "the plane height", h)?;
    if !(0..=100).contains(&sweeps) {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("the sweep count {sweeps} is outside 0..=100"))));
    }
    Ok(Box::new(move |s: &mut VisionState| {
        let settings = RefineSettings { sweeps: sweeps as usize, ..RefineSettings::default() };
        let VisionState { stream, grid, render, depth, progress, .. } = s;
        let r = refine_poses(stream, grid, h, render, *depth, settings, &**progress).map_err(msg)?;
        Ok(Reply::default().push(Out::Double(r.rms_xy)))
    }))
}

fn last_sweep<'a>(ctx: &Ctx, s: &'a VisionState) -> Result<&'a SweepResult, RuntimeError> {
    s.sweep.as_ref().ok_or_else(|| ctx.error("no focus sweep has run (use lf.sweep first)"))
}

fn depth_ml(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let ml = last_sweep(ctx, s)?.ml.clone();
    s.observed = Observed::Sums(ml);
    Ok(())
}

fn depth_marginal(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let m = last_sweep(ctx, s)?.marginal.clone();
    s.observed = Observed::Stats(m);
    Ok(())
}

fn set_depth_rule(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let rule =
        choice(ctx, "depth rule", &[("variance", DepthRule::VarianceSum), ("logvariance", DepthRule::LogVariance)])?;
    ctx.drop_args(1);
    s.depth.rule = rule;
    Ok(())
}

fn set_sharpness(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let g = ctx.check(1, "a number", |a| a[0].as_f64())?;
    finite(ctx, "the marginal sharpness", g)?;
    if g <= 0.0 {
        return Err(fail(
            ctx,
            VisionError::InvalidArgument(format!("the marginal sharpness must be positive, not {g}")),
        ));
    }
    ctx.drop_args(1);
    s.depth.weight = MarginalWeight::Probability { gamma: g };
    Ok(())
}

fn height_at(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let [x, y] = ctx.check(2, "two numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?]))?;
    finite(ctx, "x", x)?;
    finite(ctx, "y", y)?;
    ctx.drop_args(2);
    let h = match (s.cell_at(x, y), s.height()) {
        // The layer is f32: report the decimal it stands for (0.02, not 0.019999999552965164).
        (Some((i, j)), Some(layer)) => layer[s.grid.index(i, j)].to_string().parse().unwrap_or(f64::NAN),
        _ => f64::NAN,
    };
    ctx.push_double(h);
    Ok(())
}

/// The file argument of the image words, as a path under `data_dir`.
fn file_arg(ctx: &mut Ctx, s: &VisionState) -> Result<PathBuf, RuntimeError> {
    let p = str_arg(ctx)?;
    Ok(s.path(&p))
}

fn save_mean(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    save_png(&mean_image(&s.grid, &s.stats()), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn save_variance(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    save_png(&variance_image(&s.grid, &s.stats(), s.depth.sigma2_min), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

/// The observed height layer, or the error saying there is none.
fn heights(ctx: &Ctx, s: &VisionState) -> Result<Vec<f32>, RuntimeError> {
    s.height().map(<[f32]>::to_vec).ok_or_else(|| ctx.error("the observed map has no heights (render or sweep first)"))
}

fn save_depth(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let h = heights(ctx, s)?;
    let (lo, hi) = match s.depth_range {
        Some(range) => range,
        None => {
            let v = h.iter().find(|v| !v.is_nan()).map_or(0.0, |v| f64::from(*v));
            (v, v)
        }
    };
    save_png(&depth_image(&s.grid, &h, lo, hi), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

/// `lf.saveHeightRows`: a list of rows of heights (a raster of range readings) through the
/// depth colormap.
fn save_height_rows(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    const SIDE: usize = 4096;
    let what = "a list of rows of numbers, two numbers and a file name";
    let (rows, lo, hi, p) = ctx.check(4, what, |a| {
        let rows = a[0]
            .as_list()?
            .elems
            .iter()
            .map(|r| r.as_list()?.elems.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
            .collect::<Option<Vec<Vec<f64>>>>()?;
        Some((rows, a[1].as_f64()?, a[2].as_f64()?, a[3].as_str()?.to_string()))
    })?;
    let invalid = |m: String| fail(ctx, VisionError::InvalidArgument(m));
    let width = rows.iter().map(Vec::len).max().unwrap_or(0);
    if rows.is_empty() || width == 0 {
        return Err(invalid("the height map has no readings".into()));
    }
    if rows.len() > SIDE || width > SIDE {
        return Err(invalid(format!("the height map is {width} × {} readings; at most {SIDE} × {SIDE}", rows.len())));
    }
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(invalid(format!("the colour range {lo} … {hi} must be finite and rising")));
    }
    let scale = (256 / width.max(rows.len())).max(1) as u32;
    let path = s.path(&p);
    save_png(&height_rows_image(&rows, lo, hi, scale), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(4);
    Ok(())
}

fn save_depth_raw(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let h = heights(ctx, s)?;
    save_png(&depth_raw_image(&s.grid, &h), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn save_counts(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let counts: Vec<u64> = s.stats().iter().map(|c| c.n).collect();
    save_png(&counts_image(&s.grid, &counts), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn set_background(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let _ = ctx;
    s.background = Some(s.observed_stats());
    Ok(())
}

fn compose_predicted(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    s.compose().ok_or_else(|| ctx.error("there is no background (use sceneSetBackgroundFromObserved)"))
}

fn update_discrepancy(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    s.update_discrepancy().map_err(|e| fail(ctx, e))
}

/// The best placement of `models` (indices) in the scene as it stands.
fn best_of(s: &VisionState, models: &[usize]) -> Result<Option<(usize, Located)>, String> {
    let (observed, predicted, density) = search_maps_of(s)?;
    let chosen: Vec<&ObjectModel> = models.iter().filter_map(|&k| s.models.get(k)).collect();
    let best = classify(&chosen, &observed, &predicted, &density, &s.model_settings(), &s.change).map_err(msg)?;
    Ok(best.map(|(i, l)| (models[i], l)))
}

/// Adds the best of `models` if its score is positive; recomposes and updates the discrepancy.
fn predict_best(s: &mut VisionState, models: &[usize]) -> Result<bool, String> {
    match best_of(s, models)? {
        Some((k, l)) if l.score > 0.0 => {
            s.placed.push(PlacedModel { model: k, pose: l });
            s.compose().ok_or("there is no background (use sceneSetBackgroundFromObserved)")?;
            s.update_discrepancy().map_err(msg)?;
            Ok(true)
        }
        _ => Ok(false),
    }
}

/// Greedy scene inference (§11.4) as a job: at most `max` objects; with `distinct`, an object
/// (a label and all its configurations, `label#k`) is placed at most once.
fn infer_scene(ctx: &Ctx, _: &VisionState, distinct: bool) -> Result<Work, RuntimeError> {
    let max = count_arg(ctx, "the object limit", 0, 1000)? as usize;
    Ok(Box::new(move |s: &mut VisionState| {
        let mut open: Vec<usize> = (0..s.models.len()).collect();
        let mut added = 0;
        while added < max && !open.is_empty() && predict_best(s, &open)? {
            added += 1;
            if let Some(placed) = s.placed.last().filter(|_| distinct).and_then(|p| s.models.get(p.model)) {
                open.retain(|&k| s.models[k].label() != placed.label());
            }
        }
        Ok(Reply::default().push(Out::Int(added as i64)))
    }))
}

fn focused_model(ctx: &Ctx, s: &VisionState) -> Result<usize, RuntimeError> {
    let class = s.focused_class.clone().ok_or_else(|| fail(ctx, VisionError::NoFocusedClass))?;
    s.models.iter().position(|m| m.name == class).ok_or_else(|| fail(ctx, VisionError::UnknownModel { name: class }))
}

/// Index i of the placed objects, without popping it.
fn placed_index(ctx: &mut Ctx, s: &VisionState) -> Result<usize, RuntimeError> {
    index_arg(ctx, s.placed.len(), |i, n| format!("object {i} is not among the {n} placed"))
}

/// An Int index into `len` items, without popping it; `message(i, len)` when out of range.
fn index_arg(ctx: &mut Ctx, len: usize, message: impl Fn(i64, usize) -> String) -> Result<usize, RuntimeError> {
    let i = ctx.check(1, "an integer", |a| a[0].as_int())?;
    match usize::try_from(i) {
        Ok(k) if k < len => Ok(k),
        _ => Err(fail(ctx, VisionError::InvalidArgument(message(i, len)))),
    }
}

fn last_discrepancy<'a>(ctx: &Ctx, s: &'a VisionState) -> Result<&'a Discrepancy, RuntimeError> {
    s.discrepancy.as_ref().ok_or_else(|| ctx.error("no discrepancy has been computed (use sceneUpdateDiscrepancy)"))
}

fn count_discrepant(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let t = ctx.check(1, "a number", |a| a[0].as_f64())?;
    finite(ctx, "the threshold", t)?;
    let n = last_discrepancy(ctx, s)?.count_above(t);
    ctx.drop_args(1);
    ctx.push_int(n as i64);
    Ok(())
}

fn discrepancy_at(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let [x, y] = ctx.check(2, "two numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?]))?;
    finite(ctx, "x", x)?;
    finite(ctx, "y", y)?;
    let d = last_discrepancy(ctx, s)?;
    let v = s.cell_at(x, y).map_or(0.0, |(i, j)| d.magnitude[s.grid.index(i, j)]);
    ctx.drop_args(2);
    ctx.push_double(v);
    Ok(())
}

fn save_density(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = file_arg(ctx, s)?;
    let d = last_discrepancy(ctx, s)?;
    save_png(&density_image(&s.grid, &d.density), &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn set_std_dev(ctx: &mut Ctx, s: &mut VisionState, channel: usize) -> Result<(), RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    if !(v.is_finite() && v > 0.0) {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("a standard deviation must be positive, not {v}"))));
    }
    ctx.drop_args(1);
    s.change.std_dev[channel] = v;
    Ok(())
}

/// A pose as the language's pose value (px py pz qx qy qz qw).
fn pose_value(t: &crate::camera::Iso3) -> Value {
    let v = t.translation.vector;
    let q = t.rotation.quaternion();
    Value::EePose(std::rc::Rc::new([v.x, v.y, v.z, q.i, q.j, q.k, q.w]))
}

/// The frame at index `i` (an Int in range), without popping it.
fn frame_index(ctx: &mut Ctx, s: &VisionState) -> Result<usize, RuntimeError> {
    index_arg(ctx, s.stream.len(), |i, n| format!("frame {i} is not in the stream of {n} frames"))
}

/// A grid of `cell` and nx × ny cells (forced odd) at `anchor`.
fn init_grid(
    ctx: &mut Ctx,
    s: &mut VisionState,
    cell: f64,
    nx: i64,
    ny: i64,
    anchor: crate::camera::Iso3,
) -> Result<(), RuntimeError> {
    if nx < 1 || ny < 1 {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("a grid of {nx} × {ny} cells"))));
    }
    let odd = |n: i64| if n % 2 == 0 { n as u64 + 1 } else { n as u64 };
    let grid =
        GridSpec::new(cell, odd(nx), odd(ny), anchor, s.workers(), s.config.memory_limit).map_err(|e| fail(ctx, e))?;
    s.grid = grid;
    s.clear_scene();
    Ok(())
}

fn anchor_at(x: f64, y: f64, z: f64, yaw: f64) -> crate::camera::Iso3 {
    crate::camera::Iso3::from_parts(
        nalgebra::Translation3::new(x, y, z),
        nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw),
    )
}

fn scene_init_dimensions(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let (cell, nx, ny) =
        ctx.check(3, "a number and two integers", |a| Some((a[0].as_f64()?, a[1].as_int()?, a[2].as_int()?)))?;
    init_grid(ctx, s, cell, nx, ny, anchor_at(0.0, 0.0, s.table_z, 0.0))?;
    ctx.drop_args(3);
    Ok(())
}

fn scene_init_from_ee_pose(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let (cell, nx, ny, p) = ctx.check(4, "a number, two integers and a pose", |a| match &a[3] {
        Value::EePose(p) => Some((a[0].as_f64()?, a[1].as_int()?, a[2].as_int()?, **p)),
        _ => None,
    })?;
    if !p.iter().all(|v| v.is_finite()) {
        return Err(fail(ctx, VisionError::InvalidArgument("the pose is not finite".into())));
    }
    // Only the yaw relative to the crane orientation (0, 1, 0, 0) is kept.
    let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(p[6], p[3], p[4], p[5]));
    let crane = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(0.0, 0.0, 1.0, 0.0));
    let rel = q * crane.inverse();
    let x_axis = rel * nalgebra::Vector3::x();
    let yaw = x_axis.y.atan2(x_axis.x);
    init_grid(ctx, s, cell, nx, ny, anchor_at(p[0], p[1], s.table_z, yaw))?;
    ctx.drop_args(4);
    Ok(())
}

fn camera_depth_render(ctx: &Ctx, _: &VisionState) -> Result<Work, RuntimeError> {
    let (stride, z) = ctx.check(2, "an integer and a number", |a| Some((a[0].as_int()?, a[1].as_f64()?)))?;
    if stride < 1 {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("the stride must be at least 1, not {stride}"))));
    }
    Ok(Box::new(move |s: &mut VisionState| {
        let settings = RenderSettings { stride: stride as usize, ..s.render.clone() };
        let mut map = match &s.observed {
            Observed::Sums(m) => m.clone(),
            Observed::Stats(_) => SumsMap::new(s.grid.clone()),
        };
        let surface = FocalSurface::CameraDepth(z);
        let report = crate::render::render_into(&mut map, &s.stream, surface, &settings, &NoProgress).map_err(msg)?;
        let reply = Reply::warnings(report.warnings.clone());
        s.observed = Observed::Sums(map);
        s.report = Some(report);
        Ok(reply)
    }))
}

fn push_onto_depth_stack(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    match &s.observed {
        Observed::Sums(m) if m.height.is_some() => {
            s.depth_stack.push(m.clone());
            Ok(())
        }
        _ => Err(ctx.error("the observed map is not a render of one plane (lf.render first)")),
    }
}

/// The stack's planes by ascending height.
fn stack_registers(ctx: &Ctx, s: &VisionState) -> Result<crate::sweep::DepthRegisters, RuntimeError> {
    if s.depth_stack.is_empty() {
        return Err(ctx.error("the depth stack is empty (scenePushOntoDepthStack first)"));
    }
    let mut planes: Vec<(f64, &SumsMap)> =
        s.depth_stack.iter().map(|m| (m.height.as_ref().map_or(0.0, |h| f64::from(h[0])), m)).collect();
    planes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut r = crate::sweep::DepthRegisters::new(&s.grid, s.depth).map_err(|e| fail(ctx, e))?;
    for (h, m) in planes {
        r.fold(h, m).map_err(|e| fail(ctx, e))?;
    }
    Ok(r)
}

/// The observed, predicted and density maps a capture or a search needs.
fn scene_maps(ctx: &Ctx, s: &VisionState) -> Result<(StatsMap, StatsMap, Vec<f64>), RuntimeError> {
    scene_maps_of(s).map_err(|m| ctx.error(m))
}

fn scene_maps_of(s: &VisionState) -> Result<(StatsMap, StatsMap, Vec<f64>), String> {
    let d = s.discrepancy.as_ref().ok_or("no discrepancy has been computed (use sceneUpdateDiscrepancy)")?;
    let predicted = s.predicted.clone().ok_or("there is no predicted map (use sceneComposePredictedMap)")?;
    Ok((s.observed_stats(), predicted, d.density.clone()))
}

/// The maps a search (localize, classify, greedy inference) scores on: the scene's, less the
/// cells the predicted objects already cover (`without_placed`).
fn search_maps_of(s: &VisionState) -> Result<(StatsMap, StatsMap, Vec<f64>), String> {
    let (mut observed, predicted, mut density) = scene_maps_of(s)?;
    without_placed(&mut observed, &mut density, &s.models, &s.placed, &s.model_settings());
    Ok((observed, predicted, density))
}

fn capture_named(ctx: &mut Ctx, s: &mut VisionState, name: String, tau: f64) -> Result<(), RuntimeError> {
    let (observed, predicted, density) = scene_maps(ctx, s)?;
    let settings = ModelSettings { support_threshold: tau, ..s.model_settings() };
    let model = capture(&name, &observed, &predicted, &density, &settings).map_err(|e| fail(ctx, e))?;
    s.models.retain(|m| m.name != name);
    s.models.push(model);
    Ok(())
}

/// `label`, or `label#k` for the next configuration of a label already captured.
fn next_configuration(s: &VisionState, label: &str) -> String {
    let taken = |n: &str| s.models.iter().any(|m| m.name == n);
    if !taken(label) {
        return label.to_string();
    }
    (2..).map(|k| format!("{label}#{k}")).find(|n| !taken(n)).unwrap_or_else(|| label.to_string())
}

fn model_named<'a>(ctx: &Ctx, s: &'a VisionState, name: &str) -> Result<&'a ObjectModel, RuntimeError> {
    s.models
        .iter()
        .find(|m| m.name == name)
        .ok_or_else(|| fail(ctx, VisionError::UnknownModel { name: name.to_string() }))
}

/// A found pose in the base frame and its score ((0, 0, 0, −∞) when nothing was found).
fn located(reply: Reply, s: &VisionState, l: &Located) -> Reply {
    let (x, y, t) = if l.score == f64::NEG_INFINITY { (0.0, 0.0, 0.0) } else { s.to_base(l) };
    [x, y, t, l.score].into_iter().fold(reply, |r, v| r.push(Out::Double(v)))
}

fn localize_word(ctx: &Ctx, s: &VisionState) -> Result<Work, RuntimeError> {
    let name = str_arg(ctx)?;
    model_named(ctx, s, &name)?;
    scene_maps(ctx, s)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let m = s.models.iter().find(|m| m.name == name).ok_or_else(|| msg(VisionError::UnknownModel { name }))?;
        let (observed, predicted, density) = search_maps_of(s)?;
        let l = localize(m, &observed, &predicted, &density, &s.model_settings(), &s.change).map_err(msg)?;
        Ok(located(Reply::default(), s, &l))
    }))
}

fn classify_word(ctx: &Ctx, s: &VisionState) -> Result<Work, RuntimeError> {
    if s.models.is_empty() {
        return Err(fail(ctx, VisionError::UnknownModel { name: "(no model is loaded)".into() }));
    }
    scene_maps(ctx, s)?;
    Ok(Box::new(move |s: &mut VisionState| {
        let all: Vec<usize> = (0..s.models.len()).collect();
        let Some((k, l)) = best_of(s, &all)? else { return Ok(Reply::default()) };
        Ok(located(Reply::default().push(Out::Str(s.models[k].name.clone())), s, &l))
    }))
}

fn score_at_pose(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let [x, y, theta] = ctx.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
    for (what, v) in [("x", x), ("y", y), ("theta", theta)] {
        finite(ctx, what, v)?;
    }
    let m = &s.models[focused_model(ctx, s)?];
    let (observed, predicted, _) = scene_maps(ctx, s)?;
    let (mx, my) = s.to_map(x, y);
    let v = model_score(m, &observed, &predicted, [mx, my, theta - s.map_yaw()], &s.model_settings(), &s.change);
    ctx.drop_args(3);
    ctx.push_double(v);
    Ok(())
}

/// A plain name argument (no path separators), without popping it.
fn plain_name(ctx: &mut Ctx, what: &str) -> Result<String, RuntimeError> {
    let name = str_arg(ctx)?;
    if name.is_empty() || name.contains(['/', '\\']) || name == ".." || name == "." {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("{what} is a plain name, not {name:?}"))));
    }
    Ok(name)
}

fn save_model(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let name = plain_name(ctx, "a model name")?;
    let m = model_named(ctx, s, &name)?;
    let extras = ModelExtras {
        label: m.name.clone(),
        support_threshold: s.model_settings.support_threshold,
        capture_pose: m.capture_pose,
        density: m.density.clone(),
    };
    let path = s.path(&format!("objects/{name}/model.lfmodel"));
    MapFile::save_model(&m.map, &extras, &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn load_model(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let name = plain_name(ctx, "a model name")?;
    let path = s.path(&format!("objects/{name}/model.lfmodel"));
    let (map, x) = MapFile::load_model(&path, s.depth.sigma2_min).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    s.models.retain(|m| m.name != x.label);
    s.models.push(ObjectModel { name: x.label, map, density: x.density, capture_pose: x.capture_pose });
    Ok(())
}

/// `objects/<focused class>/stream` under the data folder.
fn class_stream_dir(ctx: &Ctx, s: &VisionState) -> Result<PathBuf, RuntimeError> {
    let class = s.focused_class.clone().ok_or_else(|| fail(ctx, VisionError::NoFocusedClass))?;
    Ok(s.path(&format!("objects/{class}/stream")))
}

/// The §13 objective of a map: mean var_Cb + var_Cr over cells with at least 40 rays.
fn calibrate_word(ctx: &Ctx, s: &VisionState) -> Result<Work, RuntimeError> {
    let (name, centre, step, steps) = ctx.check(4, "a string, two numbers and an integer", |a| match &a[0] {
        Value::Str(n) => Some((n.to_string(), a[1].as_f64()?, a[2].as_f64()?, a[3].as_int()?)),
        _ => None,
    })?;
    let param = Param::parse(&name).ok_or_else(|| {
        fail(
            ctx,
            VisionError::InvalidArgument(format!(
                "unknown parameter `{name}` (muX, muY, kappaX, kappaY, centerX, centerY)"
            )),
        )
    })?;
    let cam = s.camera.clone().ok_or_else(|| fail(ctx, VisionError::NoCamera))?;
    if !s.stream.cameras.contains_key(&cam.id) {
        return Err(ctx.error(format!("the stream has no frames of camera `{}`", cam.id)));
    }
    if steps < 1 {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("a search needs at least 1 step, not {steps}"))));
    }
    Ok(Box::new(move |s: &mut VisionState| {
        let grid_search = [centre, step];
        let (best, m) = calibrate(
            &s.stream,
            &cam,
            param,
            s.crop,
            grid_search,
            steps as usize,
            &s.grid,
            &s.render,
            s.depth.sigma2_min,
        )
        .map_err(msg)?;
        let crop = s.crop;
        s.update_camera(|c| set_param(c, param, best, crop)).map_err(msg)?;
        Ok(Reply::default().push(Out::Double(best)).push(Out::Double(m)))
    }))
}

/// A camera setter: the value is checked by the camera's validation before anything changes.
fn camera_setter(
    ctx: &mut Ctx,
    s: &mut VisionState,
    f: fn(&mut CameraModel, f64, &mut [f64; 2]),
) -> Result<(), RuntimeError> {
    let v = ctx.check(1, "a number", |a| a[0].as_f64())?;
    finite(ctx, "the value", v)?;
    let mut crop = s.crop;
    s.update_camera(|c| f(c, v, &mut crop)).map_err(|e| fail(ctx, e))?;
    s.crop = crop;
    ctx.drop_args(1);
    Ok(())
}

fn camera_getter(ctx: &mut Ctx, s: &mut VisionState, f: fn(&CameraModel, [f64; 2]) -> f64) -> Result<(), RuntimeError> {
    let cam = s.camera.as_ref().ok_or_else(|| fail(ctx, VisionError::NoCamera))?;
    let v = f(cam, s.crop);
    ctx.push_double(v);
    Ok(())
}

/// The last argument as a file under the data folder, for the EPI words (which take it on top).
fn epi_file(ctx: &mut Ctx, s: &VisionState, n: usize) -> Result<PathBuf, RuntimeError> {
    let p = ctx.check(n, "numbers and a file name", |a| match a.last() {
        Some(Value::Str(x)) => Some(x.to_string()),
        _ => None,
    })?;
    Ok(s.path(&p))
}

fn image_epi_word(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = epi_file(ctx, s, 2)?;
    let row = ctx.check(2, "an integer and a file name", |a| a[0].as_int())?;
    let row = u32::try_from(row).map_err(|_| fail(ctx, VisionError::InvalidArgument(format!("row {row}"))))?;
    let img = crate::epi::image_epi(&s.stream, row, &s.render).map_err(|e| fail(ctx, e))?;
    save_png(&img, &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(2);
    Ok(())
}

fn focal_epi_word(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = epi_file(ctx, s, 4)?;
    let (row, h, bins) = ctx.check(4, "an integer, a number, an integer and a file name", |a| {
        Some((a[0].as_int()?, a[1].as_f64()?, a[2].as_int()?))
    })?;
    finite(ctx, "the plane height", h)?;
    let (Ok(row), Ok(bins)) = (u32::try_from(row), usize::try_from(bins)) else {
        return Err(fail(ctx, VisionError::InvalidArgument(format!("row {row} with {bins} bins"))));
    };
    let img = crate::epi::focal_plane_epi(&s.stream, &s.grid, row, h, bins, &s.render).map_err(|e| fail(ctx, e))?;
    save_png(&img, &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(4);
    Ok(())
}

fn slab_word(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let path = epi_file(ctx, s, 7)?;
    let (x0, y0, x1, y1, h, bins) = ctx.check(7, "five numbers, an integer and a file name", |a| {
        Some((a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?, a[3].as_f64()?, a[4].as_f64()?, a[5].as_int()?))
    })?;
    for (what, v) in [("x0", x0), ("y0", y0), ("x1", x1), ("y1", y1), ("h", h)] {
        finite(ctx, what, v)?;
    }
    let (Some((i0, j0)), Some((i1, j1)), Ok(bins)) = (s.cell_at(x0, y0), s.cell_at(x1, y1), usize::try_from(bins))
    else {
        return Err(fail(ctx, VisionError::InvalidArgument("the rectangle must lie on the grid".into())));
    };
    let cells = (i0.min(i1), i0.max(i1), j0.min(j1), j0.max(j1));
    let img = crate::epi::light_slab(&s.stream, &s.grid, cells, h, bins, &s.render, s.config.memory_limit)
        .map_err(|e| fail(ctx, e))?;
    save_png(&img, &path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(7);
    Ok(())
}

/// `maps/<name>.lfmap` under the data folder, for a plain name.
fn map_path(ctx: &mut Ctx, s: &VisionState) -> Result<PathBuf, RuntimeError> {
    let name = plain_name(ctx, "a map name")?;
    Ok(s.path(&format!("maps/{name}.lfmap")))
}

fn save_map(ctx: &mut Ctx, s: &mut VisionState, background: bool) -> Result<(), RuntimeError> {
    let path = map_path(ctx, s)?;
    let file = if background {
        let bg = s.background.clone().ok_or_else(|| ctx.error("there is no background to save"))?;
        MapFile::Stats(bg)
    } else {
        match &s.observed {
            Observed::Sums(m) => MapFile::Sums(m.clone()),
            Observed::Stats(m) => MapFile::Stats(m.clone()),
        }
    };
    file.save(&path).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    Ok(())
}

fn load_map(ctx: &mut Ctx, s: &mut VisionState, background: bool) -> Result<(), RuntimeError> {
    let path = map_path(ctx, s)?;
    let file = MapFile::load(&path, s.depth.sigma2_min).map_err(|e| fail(ctx, e))?;
    ctx.drop_args(1);
    if background {
        s.background = Some(match file {
            MapFile::Sums(m) => StatsMap::from_sums(&m, s.depth.sigma2_min),
            MapFile::Stats(m) => m,
        });
    } else {
        // The observed map brings its grid with it.
        s.grid = file.grid().clone();
        s.clear_scene();
        s.observed = match file {
            MapFile::Sums(m) => Observed::Sums(m),
            MapFile::Stats(m) => Observed::Stats(m),
        };
    }
    Ok(())
}

fn start_recording(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    if s.recorder.is_some() {
        return Err(ctx.error("already recording (deactivateSensorStreaming first)"));
    }
    let Some(feed) = s.focused_feed.as_ref().and_then(|id| s.feeds.get(id)).cloned() else {
        return Err(ctx.error("the focused camera is not a feed (lf.setCamera one of the robot's cameras first)"));
    };
    let cam = feed.model();
    match s.stream.cameras.get(&cam.id) {
        Some(c) if *c != cam => {
            return Err(ctx.error(format!("the stream's camera `{}` differs from the feed's", cam.id)))
        }
        Some(_) => {}
        None => s.stream.add_camera(cam).map_err(|e| fail(ctx, e))?,
    }
    let mut recorder = Recorder::start(feed);
    recorder.swapped_weights = s.compat.swapped_interpolation;
    s.recorder = Some(recorder);
    Ok(())
}

fn stop_recording(ctx: &mut Ctx, s: &mut VisionState) -> Result<(), RuntimeError> {
    let r = s.recorder.take().ok_or_else(|| ctx.error("not recording (activateSensorStreaming first)"))?;
    s.record_stats = Some(r.stop(&mut s.stream));
    Ok(())
}

fn save_stream(ctx: &Ctx, s: &VisionState) -> Result<Work, RuntimeError> {
    let dir = s.path(&str_arg(ctx)?);
    Ok(Box::new(move |s: &mut VisionState| {
        s.stream.save(&dir).map_err(msg)?;
        Ok(Reply::default())
    }))
}

/// `lf.loadStream` (replace) and `lf.appendStream` (extend).
fn load_stream(ctx: &Ctx, s: &VisionState, append: bool) -> Result<Work, RuntimeError> {
    let dir = s.path(&str_arg(ctx)?);
    Ok(Box::new(move |s: &mut VisionState| {
        let loaded = Stream::load(&dir, LoadOptions::default()).map_err(msg)?;
        let mut stream = if append { s.stream.clone() } else { Stream::new() };
        for (id, cam) in &loaded.stream.cameras {
            if stream.cameras.get(id).is_some_and(|c| c != cam) {
                return Err(format!("camera `{id}` of {} differs from the stream's", dir.display()));
            }
            stream.cameras.insert(id.clone(), cam.clone());
        }
        for (id, m) in loaded.stream.masks {
            stream.masks.entry(id).or_insert(m);
        }
        let good = loaded.stream.frames.len();
        for f in loaded.stream.frames {
            stream.push(f).map_err(msg)?;
        }
        s.stream = stream;
        let lines: Vec<String> = loaded.problems.iter().map(ToString::to_string).collect();
        let bad = loaded.problems.iter().filter(|p| !p.is_note()).count();
        Ok(Reply::warnings(lines).push(Out::Int(good as i64)).push(Out::Int(bad as i64)))
    }))
}

/// The aperture and baffle setters: which setting (0 rows, 1 columns) of which window.
fn set_window(ctx: &mut Ctx, s: &mut VisionState, baffle: bool, axis: usize) -> Result<(), RuntimeError> {
    let n = count(ctx, if baffle { "the baffle size" } else { "the aperture size" }, i64::from(!baffle), 16384)? as u32;
    if baffle {
        s.render.baffle[axis] = n;
    } else {
        s.render.aperture[axis] = n;
    }
    Ok(())
}

const WORDS: &[VisionWord] = &[
    w("lf.setCamera", "( \"id\" -- )", "focus a camera: one of the stream's, or a preset (baxter_wrist, ci_wrist)", set_camera),
    job(
        "lf.synthStream",
        "( \"scene\" \"scan\" seed -- n )",
        "append a synthetic scan (Standard quality) seen by the focused camera (else baxter_wrist); scene = flat, calib, objects10, an object name or a .json scene file; scan = \"spiral N\", \"line N\", \"point N\" or a .json scan file; pushes the frames added",
        synth_stream,
    ),
    w("clearStreamBuffers", "( -- )", "empty the current stream", |_, s| {
        s.stream = Stream::new();
        Ok(())
    }),
    w("streamImageBufferSize", "( -- n )", "the frames in the current stream", |c, s| {
        c.push_int(s.stream.len() as i64);
        Ok(())
    }),
    w("activateSensorStreaming", "( -- )", "start recording the focused camera's frames and poses into the stream", start_recording),
    w("deactivateSensorStreaming", "( -- )", "stop recording: drain the feed once more and finish", stop_recording),
    w("lf.recordStats", "( -- kept dropped )", "frames kept and dropped (for any reason) by the last recording", |c, s| {
        let r = match (&s.recorder, &s.record_stats) {
            (Some(r), _) => r.stats,
            (None, Some(st)) => *st,
            (None, None) => return Err(c.error("nothing has been recorded yet")),
        };
        c.push_int(r.kept as i64);
        c.push_int(r.dropped() as i64);
        Ok(())
    }),
    w("streamImageBufferCurrentIdx", "( -- i )", "the frame cursor", |c, s| {
        c.push_int(s.cursor as i64);
        Ok(())
    }),
    w("streamSetImageBufferCurrentIdx", "( i -- )", "move the frame cursor to frame i", |c, s| {
        let i = frame_index(c, s)?;
        c.drop_args(1);
        s.cursor = i;
        Ok(())
    }),
    w("streamPoseForCurrentImage", "( -- pose )", "the EE pose of the cursor frame (the camera pose less the hand offset if none was stored)", |c, s| {
        let f = s.stream.frames.get(s.cursor).ok_or_else(|| c.error("the cursor is past the stream's frames"))?;
        let ee = match f.ee_pose {
            Some(p) => p,
            None => f.pose * s.stream.cameras.get(&f.camera).map_or(crate::camera::Iso3::identity(), |cam| cam.hand_offset.inverse()),
        };
        c.push(pose_value(&ee));
        Ok(())
    }),
    w("lf.framePose", "( i -- pose )", "the camera pose T_BC of frame i", |c, s| {
        let i = frame_index(c, s)?;
        let p = pose_value(&s.stream.frames[i].pose);
        c.drop_args(1);
        c.push(p);
        Ok(())
    }),
    w("lf.cropStream", "( rows cols -- )", "keep only the centred rows × cols of every frame's pixels (saves memory; saving still writes the whole images)", |c, s| {
        let (rows, cols) = c.check(2, "two integers", |a| Some((a[0].as_int()?, a[1].as_int()?)))?;
        let (Ok(rows), Ok(cols)) = (u32::try_from(rows), u32::try_from(cols)) else {
            return Err(fail(c, VisionError::InvalidArgument(format!("a crop of {rows} × {cols}"))));
        };
        s.stream.crop(rows, cols).map_err(|e| fail(c, e))?;
        c.drop_args(2);
        Ok(())
    }),
    job("lf.saveStream", "( \"dir\" -- )", "write the stream as a folder (index and PNG frames); the folder must be new or empty", save_stream),
    job("lf.loadStream", "( \"dir\" -- nGood nBad )", "replace the stream by the one in a folder; frames loaded and problems (each printed)", |c, s| load_stream(c, s, false)),
    job("lf.appendStream", "( \"dir\" -- nGood nBad )", "add the frames of a stream folder to the current stream", |c, s| load_stream(c, s, true)),
    w(
        "lf.setGrid",
        "( cell extentX extentY cx cy -- )",
        "the map grid: cells of `cell` m covering the extents (odd sizes), centred at (cx, cy, table z), yaw 0; clears the scene",
        set_grid,
    ),
    w("lf.setTableZ", "( z -- )", "the base-frame height of the table plane (h = 0); clears the scene", set_table_z),
    w("sceneSetAngularApertureRows", "( n -- )", "aperture rows (pixels, centred on the principal point)", |c, s| set_window(c, s, false, 0)),
    w("sceneSetAngularApertureCols", "( n -- )", "aperture columns", |c, s| set_window(c, s, false, 1)),
    w("sceneSetAngularBaffleRows", "( n -- )", "central baffle rows (0 = off)", |c, s| set_window(c, s, true, 0)),
    w("sceneSetAngularBaffleCols", "( n -- )", "central baffle columns (0 = off)", |c, s| set_window(c, s, true, 1)),
    w("sceneSetCellCountThreshold", "( n -- )", "n_min: sparser cells take no part in depth", |c, s| {
        s.depth.min_count = count(c, "the cell count threshold", 1, i64::MAX)? as u64;
        Ok(())
    }),
    w("sceneSetMinSigmaSquared", "( v -- )", "σ²_min, the variance floor (> 0)", |c, s| {
        let v = c.check(1, "a number", |a| a[0].as_f64())?;
        if !(v.is_finite() && v > 0.0) {
            return Err(fail(c, VisionError::InvalidArgument(format!("σ²_min must be positive, not {v}"))));
        }
        c.drop_args(1);
        s.depth.sigma2_min = v;
        Ok(())
    }),
    w("lf.setImageCap", "( n -- )", "use at most n frames per render", |c, s| {
        s.render.cap = count(c, "the frame cap", 1, i64::MAX)? as usize;
        Ok(())
    }),
    w("lf.setMaxTilt", "( deg -- )", "skip frames tilted more than this", |c, s| {
        let d = c.check(1, "a number", |a| a[0].as_f64())?;
        if !(d.is_finite() && (0.0..=90.0).contains(&d)) {
            return Err(fail(c, VisionError::InvalidArgument(format!("the tilt limit {d}° is outside [0, 90]"))));
        }
        c.drop_args(1);
        s.render.max_tilt = d.to_radians();
        Ok(())
    }),
    w("sceneClearObservedMap", "( -- )", "empty the observed map", |_, s| {
        s.observed = Observed::Sums(SumsMap::new(s.grid.clone()));
        Ok(())
    }),
    w("sceneRecalculateObservedMusAndSigmas", "( -- )", "no-op: statistics are computed on demand", |_, _| Ok(())),
    job("lf.render", "( h -- )", "clear the observed map and render the plane h metres above the table", render_plane),
    w("lf.renderReport", "( -- used skipped raysInMap )", "the last render's frames used and skipped, and rays on the map", render_report),
    job("lf.suppressReflections", "( hLow hHigh dh -- nPass2 )", "reflection suppression (§12): a second sweep without the rays that look like the first map's highlights (or, in the similar mode, with only those); observed := the result; pushes the cells won by the second pass", suppress_word),
    w("lf.setGlareKeep", "( \"dissimilar\"|\"similar\" -- )", "which rays reflection suppression keeps: dissimilar (the dissertation, default) or similar (Ein)", set_glare_keep),
    w("lf.saveGlareMask", "( \"file.png\" -- )", "the last suppression's winners: grey 64 where the first pass won, 255 where the second did", save_glare_mask),
    job("lf.labelRays", "( hLow hHigh dh -- changedFraction )", "ray labelling by hard EM over the planes (§14); observed := each cell's mode plane; pushes the last fraction of rays that changed label", label_word),
    w("lf.saveUnobserved", "( \"file.png\" -- )", "the last labelling's unobserved cells: 255 where nothing terminates, else 0", save_unobserved),
    job("lf.refinePoses", "( h sweeps -- rms )", "re-estimate each frame's in-plane pose against the plane at height h (§15); pushes the RMS translation offset in metres", refine_word),
    w("lf.resetPoses", "( -- )", "put every refined frame back at its recorded pose", |_, s| {
        reset_poses(&mut s.stream);
        Ok(())
    }),
    job("lf.sweep", "( hLow hHigh dh -- k )", "focus sweep over the planes hLow, hLow + dh, …, hHigh; computes ML and marginal depth; pushes the plane count", focus_sweep),
    w("lf.depthML", "( -- )", "observed := the last sweep's maximum-likelihood depth map", depth_ml),
    w("lf.depthMarginal", "( -- )", "observed := the last sweep's marginal depth map", depth_marginal),
    w("lf.setKeepStack", "( b -- )", "with a true value, each sweep leaves its planes on the depth stack", |c, s| {
        let v = c.check(1, "a value", |a| Some(a[0].clone()))?;
        c.drop_args(1);
        s.keep_stack = v.truthy();
        Ok(())
    }),
    w("lf.setEinCompat", "( b -- )", "with a true value, reproduce Ein where the spec marks a difference † (swapped pose interpolation while recording, similar-ray glare, 1/√E marginal weights, naive Bayes with s_Y 94); false restores the defaults", |c, s| {
        let on = c.check(1, "a value", |a| Some(a[0].truthy()))?;
        c.drop_args(1);
        s.compat = if on { EinCompat::ALL } else { EinCompat::default() };
        let compat = s.compat;
        compat.apply(&mut s.depth, &mut s.change, &mut s.glare_mode);
        if let Some(r) = s.recorder.as_mut() {
            r.swapped_weights = compat.swapped_interpolation;
        }
        Ok(())
    }),
    w("lf.setMemoryLimit", "( MiB -- )", "the memory limit grids and renders are checked against", |c, s| {
        let mib = count(c, "the memory limit in MiB", 1, 1 << 30)? as u64;
        s.config.memory_limit = mib << 20;
        Ok(())
    }),
    w("streamEnableSisImageAndPoses", "( -- )", "accepted for Ein parity: streams always hold images and poses", |_, _| Ok(())),
    w("setSisFlags", "( pose range image joints word label -- )", "accepted for Ein parity; only image and pose streams exist (other flags warn)", |c, _| {
        let flags = c.check(6, "six values", |a| Some(a.iter().map(Value::truthy).collect::<Vec<bool>>()))?;
        c.drop_args(6);
        let names = ["range", "joints", "word", "label"];
        let others: Vec<&str> = [flags[1], flags[3], flags[4], flags[5]].iter().zip(names).filter(|(on, _)| **on).map(|(_, n)| n).collect();
        if !others.is_empty() {
            c.print_line(&format!("warning: streams hold only images and poses; {} not recorded", others.join(", ")));
        }
        Ok(())
    }),
    w("scenePushAverageCrCbSigmaSquared", "( -- v )", "the calibration objective: mean var_Cb + var_Cr over cells with at least 40 rays (inf if none)", |c, s| {
        c.push_double(chroma_sharpness(&s.stats()));
        Ok(())
    }),
    w("lf.setDepthRule", "( \"variance\"|\"logvariance\" -- )", "what the ML plane minimises", set_depth_rule),
    w("lf.setMarginalSharpness", "( γ -- )", "the marginal's weights Π var^(−γ/2) (default 1)", set_sharpness),
    w("sceneSetDepthPatchHalfWidth", "( n -- )", "ML costs sum over a (2n + 1)² patch", |c, s| {
        s.depth.patch_half_width = count(c, "the patch half width", 0, 64)? as u32;
        Ok(())
    }),
    w("lf.heightAt", "( x y -- h )", "the observed height at a base-frame point (NaN if unknown)", height_at),
    w("sceneSaveObservedMapImage", "( \"file.png\" -- )", "the observed map's mean colours as a north-up PNG", save_mean),
    w("lf.saveVariance", "( \"file.png\" -- )", "the observed map's variance through the colormap", save_variance),
    w("lf.saveDepth", "( \"file.png\" -- )", "the observed heights through the colormap over the sweep's range", save_depth),
    w(
        "lf.saveHeightRows",
        "( rows lo hi \"file.png\" -- )",
        "a raster of heights (rows south to north, each west to east) through the colormap from lo to hi; NaN black",
        save_height_rows,
    ),
    w("lf.saveDepthRaw", "( \"file.png\" -- )", "the observed heights as 16-bit grey, 0.1 mm steps (65535 unknown)", save_depth_raw),
    w("lf.saveCounts", "( \"file.png\" -- )", "the observed rays per cell through the colormap (log scale)", save_counts),
    w("sceneInitDimensions", "( cell nx ny -- )", "grid of nx × ny cells (made odd) anchored at (0, 0, table z); clears the scene", scene_init_dimensions),
    w("sceneInit", "( -- )", "the grid of 901 × 901 cells of 2.5 mm at (0, 0, table z)", |c, s| {
        init_grid(c, s, 0.0025, 901, 901, anchor_at(0.0, 0.0, s.table_z, 0.0))
    }),
    w("sceneInitFromEePoseScaleDimensions", "( cell nx ny pose -- )", "grid anchored under an EE pose (its x, y and yaw; z = table z)", scene_init_from_ee_pose),
    job("sceneUpdateObservedFromStreamBufferAtZNoRecalcAll", "( stride z -- )", "add a render at camera depth z (Ein's plane) of every stride-th frame to the observed map", camera_depth_render),
    w("scenePushOntoDepthStack", "( -- )", "push a copy of the observed map (one plane's render) onto the depth stack", push_onto_depth_stack),
    w("sceneClearDepthStack", "( -- )", "empty the depth stack", |_, s| {
        s.depth_stack.clear();
        Ok(())
    }),
    w("scenePushDepthStackSize", "( -- n )", "planes on the depth stack", |c, s| {
        c.push_int(s.depth_stack.len() as i64);
        Ok(())
    }),
    w("sceneRecallDepthStackIndex", "( i -- )", "observed := plane i of the depth stack", |c, s| {
        let k = index_arg(c, s.depth_stack.len(), |i, n| format!("plane {i} is not on the stack of {n}"))?;
        c.drop_args(1);
        s.observed = Observed::Sums(s.depth_stack[k].clone());
        Ok(())
    }),
    w("sceneInitRegisterMax", "( -- )", "reset the depth register", |_, s| {
        s.register = None;
        Ok(())
    }),
    w("sceneInitRegisterZero", "( -- )", "reset the depth register", |_, s| {
        s.register = None;
        Ok(())
    }),
    w("sceneMinDepthStackIntoRegister", "( -- )", "register := the ML depth over the stack's planes", |c, s| {
        let r = stack_registers(c, s)?;
        s.register = Some(Observed::Sums(r.ml()));
        Ok(())
    }),
    w("sceneMarginalizeDepthStackIntoRegister", "( -- )", "register := the marginal depth over the stack's planes", |c, s| {
        let r = stack_registers(c, s)?;
        s.register = Some(Observed::Stats(r.marginal()));
        Ok(())
    }),
    w("sceneRecallFromRegister", "( -- )", "observed := the depth register", |c, s| {
        let r = s.register.clone().ok_or_else(|| c.error("the depth register is empty"))?;
        s.observed = r;
        Ok(())
    }),
    w("sceneSetScoreThresh", "( t -- )", "τ_s: the discrepancy density a model's support needs (default 0.5)", |c, s| {
        let t = c.check(1, "a number", |a| a[0].as_f64())?;
        finite(c, "the support threshold", t)?;
        c.drop_args(1);
        s.model_settings.support_threshold = t;
        Ok(())
    }),
    w("lf.setFocusedClass", "( \"label\" -- )", "the class the Ein class words use", |c, s| {
        let l = str_arg(c)?;
        c.drop_args(1);
        s.focused_class = Some(l);
        Ok(())
    }),
    w("lf.captureModel", "( \"name\" -- )", "capture the discrepant crop (D > τ_s) as the model `name` (label#k for a further configuration)", |c, s| {
        let name = str_arg(c)?;
        let tau = s.model_settings.support_threshold;
        capture_named(c, s, name, tau)?;
        c.drop_args(1);
        Ok(())
    }),
    w("sceneGrabDiscrepantCropAsClass", "( t -- )", "capture the crop with D > t as the focused class (its next configuration if it has one)", |c, s| {
        let t = c.check(1, "a number", |a| a[0].as_f64())?;
        finite(c, "the threshold", t)?;
        let class = s.focused_class.clone().ok_or_else(|| fail(c, VisionError::NoFocusedClass))?;
        let name = next_configuration(s, &class);
        capture_named(c, s, name, t)?;
        c.drop_args(1);
        Ok(())
    }),
    w("lf.clearModels", "( -- )", "forget every captured or loaded model (and the objects placed from them)", |_, s| {
        s.models.clear();
        s.placed.clear();
        Ok(())
    }),
    w("lf.modelCount", "( -- n )", "the models captured or loaded", |c, s| {
        c.push_int(s.models.len() as i64);
        Ok(())
    }),
    w("lf.setOrientations", "( n -- )", "N_θ: orientations searched (default 37)", |c, s| {
        s.model_settings.orientations = count(c, "the orientation count", 1, 3600)? as usize;
        Ok(())
    }),
    w("lf.setSurround", "( cells -- )", "the ring of cells just outside a model's support that a score wants free of other changes: each changed cell there costs what another object could explain of it (default 0: the support alone, as vision.md §11.3)", |c, s| {
        s.model_settings.surround = count(c, "the surround width", 0, 50)? as u32;
        Ok(())
    }),
    w("lf.setRefineCandidates", "( k -- )", "refinement starts from the best candidate of each of the k best-scoring orientations, and the best refined pose wins (default 1: the best candidate alone, as vision.md §11.3)", |c, s| {
        s.model_settings.refine_candidates = count(c, "the refined candidate count", 1, 3600)? as usize;
        Ok(())
    }),
    w("lf.setHeightSigma", "( σ -- )", "σ_h in metres: where model and photograph both carry measured heights (ML-depth maps), a score also weighs each supported cell's height against the model's, allowing a tenth of cells to read anything (default 0: colour alone, as vision.md §11.3)", |c, s| {
        let v = c.check(1, "a number", |a| a[0].as_f64())?;
        if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
            return Err(fail(c, VisionError::InvalidArgument(format!("σ_h must be in 0 ..= 1 m, not {v}"))));
        }
        c.drop_args(1);
        s.model_settings.height_sigma = v;
        Ok(())
    }),
    w("sceneSetDiscrepancySearchDepth", "( D -- )", "candidates scored per model (default 3000)", |c, s| {
        s.model_settings.search_depth = count(c, "the search depth", 1, 10_000_000)? as usize;
        Ok(())
    }),
    w("sceneSetClassificationMode", "( m -- )", "0 ranks by correlation only, 1 by the log-likelihood score", |c, s| {
        s.model_settings.classification_mode = count(c, "the classification mode", 0, 1)? as u8;
        Ok(())
    }),
    job("lf.localize", "( \"name\" -- x y theta score )", "the best base-frame pose of a model in the scene, outside the cells predicted objects cover ((0, 0, 0, −∞) without candidates)", localize_word),
    job("lf.classify", "( -- \"name\" x y theta score )", "the model that scores best, and its pose", classify_word),
    w("sceneScoreObjectAtPose", "( x y theta -- score )", "the score of the focused class's model at a base-frame pose", score_at_pose),
    w("scenePredictFocusedObject", "( -- )", "add the focused class's best placement if its score is positive", |c, s| {
        let k = focused_model(c, s)?;
        predict_best(s, &[k]).map(|_| ()).map_err(|m| c.error(m))
    }),
    w("scenePredictBestObject", "( -- )", "add the best placement of any model if its score is positive", |c, s| {
        let all: Vec<usize> = (0..s.models.len()).collect();
        predict_best(s, &all).map(|_| ()).map_err(|m| c.error(m))
    }),
    job("lf.inferScene", "( maxObjects -- n )", "greedy scene inference: add the best object while its score is positive, each searched outside the cells of those already added; pushes how many were added", |c, s| infer_scene(c, s, false)),
    job("lf.inferDistinctObjects", "( maxObjects -- n )", "lf.inferScene for a scene of distinct objects: each label (with all its configurations) is added at most once", |c, s| infer_scene(c, s, true)),
    w("sceneAddPredictedFocusedObject", "( x y theta -- )", "place the focused class's model at a base-frame pose", |c, s| {
        let [x, y, theta] = c.check(3, "three numbers", |a| Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?]))?;
        for (what, v) in [("x", x), ("y", y), ("theta", theta)] {
            finite(c, what, v)?;
        }
        let k = focused_model(c, s)?;
        c.drop_args(3);
        let ((mx, my), t) = (s.to_map(x, y), wrap(theta - s.map_yaw()));
        let (observed, predicted) = (s.observed_stats(), s.predicted.clone());
        let score = predicted.map_or(f64::NAN, |pr| model_score(&s.models[k], &observed, &pr, [mx, my, t], &s.model_settings(), &s.change));
        s.placed.push(PlacedModel { model: k, pose: Located { x: mx, y: my, theta: t, score } });
        Ok(())
    }),
    w("sceneClearPredictedObjects", "( -- )", "remove every placed object", |_, s| {
        s.placed.clear();
        Ok(())
    }),
    w("scenePushNumSceneObjects", "( -- n )", "the objects placed", |c, s| {
        c.push_int(s.placed.len() as i64);
        Ok(())
    }),
    w("scenePushSceneObjectPose", "( i -- pose )", "object i's pose: at (x, y, table z) with yaw θ about +Z", |c, s| {
        let i = placed_index(c, s)?;
        let (x, y, t) = s.to_base(&s.placed[i].pose);
        c.drop_args(1);
        c.push(pose_value(&anchor_at(x, y, s.table_z, t)));
        Ok(())
    }),
    w("scenePushSceneObjectLabel", "( i -- \"name\" )", "object i's model name", |c, s| {
        let i = placed_index(c, s)?;
        let name = s.models[s.placed[i].model].name.clone();
        c.drop_args(1);
        c.push(Value::str(name));
        Ok(())
    }),
    w("lf.objectScore", "( i -- s )", "object i's score when it was placed", |c, s| {
        let i = placed_index(c, s)?;
        let v = s.placed[i].pose.score;
        c.drop_args(1);
        c.push_double(v);
        Ok(())
    }),
    w("lf.saveModel", "( \"name\" -- )", "write a model to objects/<name>/model.lfmodel", save_model),
    w("sceneLoadObjectModel", "( \"name\" -- )", "load objects/<name>/model.lfmodel", load_model),
    w("streamWriteBuffersToDisk", "( -- )", "save the stream to objects/<focused class>/stream/", |c, s| {
        let dir = class_stream_dir(c, s)?;
        s.stream.save(&dir).map_err(|e| fail(c, e))
    }),
    w("populateStreamBuffers", "( -- )", "replace the stream by objects/<focused class>/stream/", |c, s| {
        let dir = class_stream_dir(c, s)?;
        let loaded = Stream::load(&dir, LoadOptions::default()).map_err(|e| fail(c, e))?;
        let lines: Vec<String> = loaded.problems.iter().map(ToString::to_string).collect();
        warn(c, &lines);
        s.stream = loaded.stream;
        Ok(())
    }),
    job("lf.calibrate", "( \"param\" centre step steps -- best objective )", "grid search of a focused-camera parameter (muX, muY, kappaX, kappaY, centerX, centerY) for the sharpest table; the camera keeps the best value", calibrate_word),
    w("setCameraMuX", "( v -- )", "the focused camera's μx", |c, s| camera_setter(c, s, |m, v, _| m.mu[0] = v)),
    w("setCameraMuY", "( v -- )", "the focused camera's μy", |c, s| camera_setter(c, s, |m, v, _| m.mu[1] = v)),
    w("setCameraKappaX", "( v -- )", "the focused camera's κx", |c, s| camera_setter(c, s, |m, v, _| m.kappa[0] = v)),
    w("setCameraKappaY", "( v -- )", "the focused camera's κy", |c, s| camera_setter(c, s, |m, v, _| m.kappa[1] = v)),
    w("setCameraCenterX", "( v -- )", "the focused camera's centre x (principal point = centre − crop corner)", |c, s| {
        camera_setter(c, s, |m, v, crop| m.principal[0] = v - crop[0])
    }),
    w("setCameraCenterY", "( v -- )", "the focused camera's centre y", |c, s| camera_setter(c, s, |m, v, crop| m.principal[1] = v - crop[1])),
    w("setCameraCropUpperLeftCornerX", "( v -- )", "the crop corner x (the centre stays)", |c, s| {
        camera_setter(c, s, |m, v, crop| {
            m.principal[0] += crop[0] - v;
            crop[0] = v;
        })
    }),
    w("setCameraCropUpperLeftCornerY", "( v -- )", "the crop corner y (the centre stays)", |c, s| {
        camera_setter(c, s, |m, v, crop| {
            m.principal[1] += crop[1] - v;
            crop[1] = v;
        })
    }),
    w("setCameraR00", "( v -- )", "axis permutation entry (0, 0): −1, 0 or 1", |c, s| camera_setter(c, s, |m, v, _| m.perm[0][0] = v.round().clamp(-2.0, 2.0) as i8)),
    w("setCameraR01", "( v -- )", "axis permutation entry (0, 1)", |c, s| camera_setter(c, s, |m, v, _| m.perm[0][1] = v.round().clamp(-2.0, 2.0) as i8)),
    w("setCameraR10", "( v -- )", "axis permutation entry (1, 0)", |c, s| camera_setter(c, s, |m, v, _| m.perm[1][0] = v.round().clamp(-2.0, 2.0) as i8)),
    w("setCameraR11", "( v -- )", "axis permutation entry (1, 1)", |c, s| camera_setter(c, s, |m, v, _| m.perm[1][1] = v.round().clamp(-2.0, 2.0) as i8)),
    w("cameraMuX", "( -- v )", "the focused camera's μx", |c, s| camera_getter(c, s, |m, _| m.mu[0])),
    w("cameraMuY", "( -- v )", "the focused camera's μy", |c, s| camera_getter(c, s, |m, _| m.mu[1])),
    w("cameraKappaX", "( -- v )", "the focused camera's κx", |c, s| camera_getter(c, s, |m, _| m.kappa[0])),
    w("cameraKappaY", "( -- v )", "the focused camera's κy", |c, s| camera_getter(c, s, |m, _| m.kappa[1])),
    w("cameraCenterX", "( -- v )", "the focused camera's centre x", |c, s| camera_getter(c, s, |m, crop| m.principal[0] + crop[0])),
    w("cameraCenterY", "( -- v )", "the focused camera's centre y", |c, s| camera_getter(c, s, |m, crop| m.principal[1] + crop[1])),
    w("lf.imageEpi", "( row \"file.png\" -- )", "the image EPI of an image row: one row per frame, in time order", image_epi_word),
    w("lf.epi", "( row h bins \"file.png\" -- )", "the focal-plane EPI of a map row on the plane h: rays by their slope in x", focal_epi_word),
    w("lf.slab", "( x0 y0 x1 y1 h bins \"file.png\" -- )", "the light slab of a base-frame rectangle on the plane h: each cell's rays by slope", slab_word),
    w("sceneSaveBackgroundMap", "( \"name\" -- )", "write the background to maps/<name>.lfmap", |c, s| save_map(c, s, true)),
    w("sceneLoadBackgroundMap", "( \"name\" -- )", "background := maps/<name>.lfmap", |c, s| load_map(c, s, true)),
    w("sceneSaveObservedMap", "( \"name\" -- )", "write the observed map to maps/<name>.lfmap", |c, s| save_map(c, s, false)),
    w("sceneLoadObservedMap", "( \"name\" -- )", "observed := maps/<name>.lfmap (its grid becomes the grid)", |c, s| load_map(c, s, false)),
    w("sceneSetBackgroundFromObserved", "( -- )", "background := the observed map (the empty scene)", set_background),
    w("sceneSetDiscrepancyModePoint", "( -- )", "change test: naive Bayes over the channels", |_, s| {
        s.change.mode = DiscrepancyMode::Point;
        Ok(())
    }),
    w("sceneSetDiscrepancyModeNoisyOr", "( -- )", "change test: Noisy-Or of per-channel indicators (default)", |_, s| {
        s.change.mode = DiscrepancyMode::NoisyOr;
        Ok(())
    }),
    w("sceneSetDiscrepancyModeDot", "( -- )", "change test: the overlap of observed and predicted Gaussians", |_, s| {
        s.change.mode = DiscrepancyMode::Dot;
        Ok(())
    }),
    w("sceneDiscrepancyMode", "( -- n )", "0 Point, 1 NoisyOr, 2 Dot", |c, s| {
        c.push_int(s.change.mode.number());
        Ok(())
    }),
    w("sceneSetPredictedStdDevY", "( σ -- )", "s_Y, the predicted deviation of a cell mean's Y (default 16)", |c, s| set_std_dev(c, s, 0)),
    w("sceneSetPredictedStdDevColor", "( σ -- )", "s_C, the predicted deviation of Cb and Cr (default 4)", |c, s| set_std_dev(c, s, 1)),
    w("sceneComposePredictedMap", "( -- )", "predicted := the background resampled onto the grid", compose_predicted),
    w("sceneUpdateDiscrepancy", "( -- )", "the change magnitude and density of observed against predicted", update_discrepancy),
    w("sceneCountDiscrepantCells", "( t -- n )", "cells whose discrepancy density exceeds t", count_discrepant),
    w("scenePushTotalDiscrepancy", "( -- v )", "the sum of the discrepancy density", |c, s| {
        let v = last_discrepancy(c, s)?.total();
        c.push_double(v);
        Ok(())
    }),
    w("lf.discrepancyAt", "( x y -- p )", "the change magnitude at a base-frame point (0 off the map)", discrepancy_at),
    w("sceneSaveDiscrepancyDensityImage", "( \"file.png\" -- )", "the discrepancy density as 8-bit grey", save_density),
];

/// The `vision.back` recipes built so far (§18.3).
const RECIPES: &str = "
( sceneSetDiscrepancyModeNoisyOr 20 sceneSetCellCountThreshold )
\"( -- ) the table defaults: Noisy-Or change detection, 20 rays per cell\" \"tableInit\" define
( sceneComposePredictedMap sceneUpdateDiscrepancy )
\"( -- ) compose the predicted map and compute the discrepancy\" \"tableUpdateMaps\" define
( 0 lf.render ) \"( -- ) render the table plane from the stream\" \"tableReconstructFromStream\" define
( 0 0.12 0.01 lf.suppressReflections pop )
\"( -- ) observed := the reflection-suppressed map of 0 … 0.12 by 1 cm\" \"tableReconstructGCAll\" define
( \"muX\" cameraMuX cameraMuX 0.0025 * 32 lf.calibrate pop pop
  \"muY\" cameraMuY cameraMuY 0.0025 * 32 lf.calibrate pop pop
  \"muX\" cameraMuX cameraMuX 0.0025 * 32 lf.calibrate pop pop )
\"( -- ) calibrate μx, μy, then μx again (±4 % by 0.25 %) on the current stream\" \"calibrateFullMus\" define
( \"kappaY\" 8e-7 1e-7 16 lf.calibrate pop pop )
\"( -- ) calibrate κy (8e-7 ± 8e-7 by 1e-7) on the current stream\" \"calibrateFullKappas\" define
( sceneMinDepthStackIntoRegister sceneRecallFromRegister )
\"( -- ) observed := the ML depth over the depth stack\" \"tableReconstructMaxLikelihoodFromStack\" define
( sceneMarginalizeDepthStackIntoRegister sceneRecallFromRegister )
\"( -- ) observed := the marginal depth over the depth stack\" \"tableReconstructMarginalsFromStack\" define
";
