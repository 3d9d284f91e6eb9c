//! Map files (vision.md §6.4): `LFMAP\0v1`, a little-endian u32 header length, a JSON header
//! (kind, grid, layers), then the payload arrays in cell order, all little-endian. Loading
//! checks the magic, that the payload has exactly the header's size, and that numbers are finite.

use super::{CellStats, GridSpec, StatsMap, SumsMap};
use crate::camera::Iso3;
use crate::error::{Result, VisionError};
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"LFMAP\0v1";

#[derive(Serialize, Deserialize)]
struct PoseJson {
    p: [f64; 3],
    q: [f64; 4],
}

#[derive(Serialize, Deserialize)]
struct Header {
    kind: String,
    cell: f64,
    nx: u32,
    ny: u32,
    anchor: PoseJson,
    layers: Vec<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    label: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    support_threshold: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    capture_pose: Option<[f64; 3]>,
}

/// What an object model file adds to a stats map: its name, support threshold, capture pose and
/// the support weights (the `density` layer).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelExtras {
    pub label: String,
    pub support_threshold: f64,
    pub capture_pose: [f64; 3],
    pub density: Vec<f64>,
}

/// A map as stored: exact sums, or finished statistics.
#[derive(Clone, Debug, PartialEq)]
pub enum MapFile {
    Sums(SumsMap),
    Stats(StatsMap),
}

fn bad(path: &Path, reason: impl std::fmt::Display) -> VisionError {
    VisionError::io(path, format!("not a map file: {reason}"))
}

/// Writes `bytes` to `path`, creating its folder.
fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| VisionError::io(dir, e))?;
    }
    std::fs::write(path, bytes).map_err(|e| VisionError::io(path, e))
}

fn header_for(grid: &GridSpec, kind: &str, height: bool) -> Header {
    let t = grid.anchor.translation.vector;
    let q = grid.anchor.rotation.quaternion();
    Header {
        kind: kind.into(),
        cell: grid.cell,
        nx: grid.nx,
        ny: grid.ny,
        anchor: PoseJson { p: [t.x, t.y, t.z], q: [q.i, q.j, q.k, q.w] },
        layers: if height { vec!["height".into()] } else { vec![] },
        label: None,
        support_threshold: None,
        capture_pose: None,
    }
}

impl MapFile {
    pub fn grid(&self) -> &GridSpec {
        match self {
            MapFile::Sums(m) => &m.grid,
            MapFile::Stats(m) => &m.grid,
        }
    }

    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        self.bytes_with(None)
    }

    /// The bytes of an object model file: the stats map, then the extras in its header and the
    /// `density` layer.
    pub fn model_bytes(map: &StatsMap, extras: &ModelExtras) -> Result<Vec<u8>> {
        MapFile::Stats(map.clone()).bytes_with(Some(extras))
    }

    fn bytes_with(&self, extras: Option<&ModelExtras>) -> Result<Vec<u8>> {
        let (grid, kind, height) = match self {
            MapFile::Sums(m) => (&m.grid, "sums", m.height.as_ref()),
            MapFile::Stats(m) => (&m.grid, "stats", m.height.as_ref()),
        };
        let mut h = header_for(grid, kind, height.is_some());
        if let Some(x) = extras {
            h.layers.push("density".into());
            h.label = Some(x.label.clone());
            h.support_threshold = Some(x.support_threshold);
            h.capture_pose = Some(x.capture_pose);
        }
        let header = serde_json::to_vec(&h).map_err(|e| VisionError::InvalidArgument(e.to_string()))?;
        let mut out = MAGIC.to_vec();
        out.extend((header.len() as u32).to_le_bytes());
        out.extend(header);
        match self {
            MapFile::Sums(m) => {
                for slot in 0..7 {
                    for s in &m.sums {
                        out.extend(s[slot].to_le_bytes());
                    }
                }
            }
            MapFile::Stats(m) => {
                for c in &m.cells {
                    out.extend(c.n.to_le_bytes());
                }
                for k in 0..3 {
                    for c in &m.cells {
                        out.extend(c.mean[k].to_le_bytes());
                    }
                }
                for k in 0..3 {
                    for c in &m.cells {
                        out.extend(c.raw_var[k].to_le_bytes());
                    }
                }
            }
        }
        for h in height.into_iter().flatten() {
            out.extend(h.to_le_bytes());
        }
        for d in extras.iter().flat_map(|x| &x.density) {
            out.extend((*d as f32).to_le_bytes());
        }
        Ok(out)
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        write_file(path, &self.to_bytes()?)
    }

    /// Writes an object model file.
    pub fn save_model(map: &StatsMap, extras: &ModelExtras, path: &Path) -> Result<()> {
        write_file(path, &MapFile::model_bytes(map, extras)?)
    }

    /// Reads a map file; statistics get σ²_min as their variance floor.
    pub fn load(path: &Path, sigma2_min: f64) -> Result<MapFile> {
        let bytes = std::fs::read(path).map_err(|e| VisionError::io(path, e))?;
        MapFile::from_bytes(&bytes, sigma2_min).map_err(|reason| bad(path, reason))
    }

    pub fn from_bytes(bytes: &[u8], sigma2_min: f64) -> std::result::Result<MapFile, String> {
        MapFile::parse(bytes, sigma2_min).map(|(m, _)| m)
    }

    /// Reads an object model file: the stats map and its extras.
    pub fn load_model(path: &Path, sigma2_min: f64) -> Result<(StatsMap, ModelExtras)> {
        let bytes = std::fs::read(path).map_err(|e| VisionError::io(path, e))?;
        match MapFile::parse(&bytes, sigma2_min).map_err(|r| bad(path, r))? {
            (MapFile::Stats(m), Some(x)) => Ok((m, x)),
            _ => Err(bad(path, "a map, not an object model (no label, capture pose or density)")),
        }
    }

    fn parse(bytes: &[u8], sigma2_min: f64) -> std::result::Result<(MapFile, Option<ModelExtras>), String> {
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err("the magic LFMAP\\0v1 is missing".into());
        }
        let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
        let body = bytes.get(12..12 + len).ok_or("the header is cut short")?;
        let h: Header = serde_json::from_slice(body).map_err(|e| format!("the header: {e}"))?;
        let [x, y, z] = h.anchor.p;
        let [qx, qy, qz, qw] = h.anchor.q;
        if ![h.cell, x, y, z, qx, qy, qz, qw].iter().all(|v| v.is_finite()) {
            return Err("the header holds a non-finite number".into());
        }
        let anchor = Iso3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz)),
        );
        let grid =
            GridSpec::new(h.cell, u64::from(h.nx), u64::from(h.ny), anchor, 1, u64::MAX).map_err(|e| e.to_string())?;
        let n = grid.cells();
        let (height, with_density) = match h.layers.iter().map(String::as_str).collect::<Vec<_>>().as_slice() {
            [] => (false, false),
            ["height"] => (true, false),
            ["density"] => (false, true),
            ["height", "density"] => (true, true),
            other => return Err(format!("unknown layers {other:?}")),
        };
        let payload = &bytes[12 + len..];
        let arrays = match h.kind.as_str() {
            "sums" | "stats" => 7 * 8 * n,
            other => return Err(format!("unknown kind `{other}`")),
        } + if height { 4 * n } else { 0 }
            + if with_density { 4 * n } else { 0 };
        if payload.len() != arrays {
            return Err(format!("the payload is {} bytes; the header needs {arrays}", payload.len()));
        }
        let u64_at = |k: usize| u64::from_le_bytes(payload[8 * k..8 * k + 8].try_into().unwrap_or([0; 8]));
        let f64_at = |k: usize| f64::from_le_bytes(payload[8 * k..8 * k + 8].try_into().unwrap_or([0; 8]));
        let layer: Option<Vec<f32>> = height.then(|| {
            (0..n)
                .map(|k| f32::from_le_bytes(payload[56 * n + 4 * k..56 * n + 4 * k + 4].try_into().unwrap_or([0; 4])))
                .collect()
        });
        if layer.as_ref().is_some_and(|l| l.iter().any(|v| v.is_infinite())) {
            return Err("the height layer holds an infinite value".into());
        }
        let dens_at = 56 * n + if height { 4 * n } else { 0 };
        let extras = if with_density {
            let density: Vec<f64> = (0..n)
                .map(|k| {
                    f64::from(f32::from_le_bytes(
                        payload[dens_at + 4 * k..dens_at + 4 * k + 4].try_into().unwrap_or([0; 4]),
                    ))
                })
                .collect();
            let (Some(label), Some(t), Some(c)) = (h.label.clone(), h.support_threshold, h.capture_pose) else {
                return Err("a density layer without the model's label, threshold and capture pose".into());
            };
            if !density.iter().chain(&c).chain([&t]).all(|v| v.is_finite()) {
                return Err("the model holds a non-finite number".into());
            }
            Some(ModelExtras { label, support_threshold: t, capture_pose: c, density })
        } else {
            None
        };
        if h.kind == "sums" {
            let sums =
                (0..n).map(|c| std::array::from_fn(|slot| if slot < 7 { u64_at(slot * n + c) } else { 0 })).collect();
            Ok((MapFile::Sums(SumsMap { grid, sums, height: layer }), extras))
        } else {
            let mut cells = Vec::with_capacity(n);
            for c in 0..n {
                let count = u64_at(c);
                let mean = [0, 1, 2].map(|k| f64_at(n + k * n + c));
                let raw = [0, 1, 2].map(|k| f64_at(4 * n + k * n + c));
                let cell = if count == 0 {
                    CellStats::EMPTY
                } else {
                    if !mean.iter().chain(&raw).all(|v| v.is_finite()) {
                        return Err(format!("cell {c} holds a non-finite statistic"));
                    }
                    CellStats { n: count, mean, var: raw.map(|r| r.max(sigma2_min)), raw_var: raw }
                };
                cells.push(cell);
            }
            Ok((MapFile::Stats(StatsMap { grid, cells, height: layer }), extras))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn grid() -> GridSpec {
        GridSpec::new(0.002, 3, 5, GridSpec::default_at(-0.172).anchor, 1, u64::MAX).unwrap()
    }

    #[test]
    fn sums_and_stats_round_trip_exactly() {
        let g = grid();
        let mut sums = SumsMap::new(g.clone());
        for (k, s) in sums.sums.iter_mut().enumerate() {
            *s = [k as u64 + 20, 100, 200, 300, 40_000, 50_000, 60_000, 0];
        }
        sums.height = Some((0..15).map(|k| k as f32 * 0.01).collect());
        let f = MapFile::Sums(sums);
        assert_eq!(MapFile::from_bytes(&f.to_bytes().unwrap(), 10.0).unwrap(), f);
        let mut stats = StatsMap::from_sums(
            match &f {
                MapFile::Sums(m) => m,
                MapFile::Stats(_) => unreachable!(),
            },
            10.0,
        );
        stats.cells[3] = CellStats::EMPTY;
        let f = MapFile::Stats(stats.clone());
        let back = MapFile::from_bytes(&f.to_bytes().unwrap(), 10.0).unwrap();
        match back {
            MapFile::Stats(m) => {
                assert_eq!(m.grid, stats.grid);
                assert_eq!(m.height, stats.height);
                for (a, b) in m.cells.iter().zip(&stats.cells) {
                    assert_eq!(a.n, b.n);
                    if a.n > 0 {
                        assert_eq!((a.mean, a.var, a.raw_var), (b.mean, b.var, b.raw_var));
                    }
                }
            }
            MapFile::Sums(_) => panic!("stats come back as stats"),
        }
    }

    #[test]
    fn broken_files_are_clear_errors() {
        let f = MapFile::Sums(SumsMap::new(grid()));
        let bytes = f.to_bytes().unwrap();
        assert!(MapFile::from_bytes(&bytes[..bytes.len() - 1], 10.0).unwrap_err().contains("payload"));
        assert!(MapFile::from_bytes(b"NOTAMAP!0000", 10.0).unwrap_err().contains("magic"));
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(MapFile::from_bytes(&longer, 10.0).is_err());
        assert!(MapFile::from_bytes(&bytes[..20], 10.0).is_err());
    }
}
