//! The objects of a running simulation: where they are, what rests on what, and ray casting
//! against the table, the floor, the walls and the objects (§7.4, §7.5).

use super::scene::{Scene, Shape};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// An object of the scene as it is now.
#[derive(Clone, Debug, PartialEq)]
pub struct SimObject {
    pub name: String,
    pub cylinder: bool,
    /// Box x, y, z extents; a cylinder's diameter in x and y, its height in z.
    pub size: [f64; 3],
    /// The centre of its bottom face, world frame.
    pub position: [f64; 3],
    pub yaw: f64,
    pub color: [u8; 3],
    /// What a camera renderer draws instead of the plain shape (a scene's `look`).
    pub look: Option<String>,
    pub graspable: bool,
    /// The part whose gripper holds it, and its pose relative to that part's EE.
    pub carried_by: Option<(usize, Isometry3<f64>)>,
}

impl SimObject {
    pub fn top(&self) -> f64 {
        self.position[2] + self.size[2]
    }

    /// The pose of the bottom centre (yaw only).
    pub fn pose(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw),
        )
    }

    /// (x, y) in the object's own horizontal frame.
    fn local_xy(&self, x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - self.position[0], y - self.position[1]);
        let (s, c) = self.yaw.sin_cos();
        (c * dx + s * dy, -s * dx + c * dy)
    }

    /// Whether (x, y) lies inside the footprint grown by `margin` on every side.
    pub fn footprint_contains(&self, x: f64, y: f64, margin: f64) -> bool {
        let (lx, ly) = self.local_xy(x, y);
        if self.cylinder {
            (lx * lx + ly * ly).sqrt() <= self.size[0] / 2.0 + margin
        } else {
            lx.abs() <= self.size[0] / 2.0 + margin && ly.abs() <= self.size[1] / 2.0 + margin
        }
    }

    /// The object's width along a horizontal direction (unit `axis`, world frame).
    pub fn width_along(&self, axis: &Vector3<f64>) -> f64 {
        if self.cylinder {
            return self.size[0];
        }
        let (s, c) = self.yaw.sin_cos();
        let h = Vector3::new(axis.x, axis.y, 0.0);
        let n = h.norm();
        if n < 1e-9 {
            // Closing vertically: the object's height is what the fingers meet.
            return self.size[2];
        }
        let h = h / n;
        let along_x = (h.x * c + h.y * s).abs();
        let along_y = (-h.x * s + h.y * c).abs();
        self.size[0] * along_x + self.size[1] * along_y
    }

    /// Distance along the ray to the object's surface, if it is hit (t ≥ 0).
    pub fn intersect(&self, origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let inv = self.pose().inverse();
        let o = inv * origin;
        let d = inv * dir;
        let (zlo, zhi) = (0.0, self.size[2]);
        if self.cylinder {
            cylinder_hit(&o, &d, self.size[0] / 2.0, zlo, zhi)
        } else {
            let lo = [-self.size[0] / 2.0, -self.size[1] / 2.0, zlo];
            let hi = [self.size[0] / 2.0, self.size[1] / 2.0, zhi];
            slab_hit(&o, &d, lo, hi)
        }
    }
}

/// Ray against an axis-aligned box (the slab method); the entry distance, or the exit one when
/// the origin is inside.
fn slab_hit(o: &Point3<f64>, d: &Vector3<f64>, lo: [f64; 3], hi: [f64; 3]) -> Option<f64> {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if d[i].abs() < 1e-15 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return None;
            }
        } else {
            let (a, b) = ((lo[i] - o[i]) / d[i], (hi[i] - o[i]) / d[i]);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    if t1 < t0 || t1 < 0.0 {
        return None;
    }
    Some(if t0 >= 0.0 { t0 } else { t1 })
}

/// Ray against a vertical cylinder about the local z axis, caps included.
fn cylinder_hit(o: &Point3<f64>, d: &Vector3<f64>, r: f64, zlo: f64, zhi: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    let mut consider = |t: f64| {
        if t >= 0.0 && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    let (a, b, c) = (d.x * d.x + d.y * d.y, 2.0 * (o.x * d.x + o.y * d.y), o.x * o.x + o.y * o.y - r * r);
    if a > 1e-15 {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            for t in [(-b - disc.sqrt()) / (2.0 * a), (-b + disc.sqrt()) / (2.0 * a)] {
                let z = o.z + t * d.z;
                if (zlo..=zhi).contains(&z) {
                    consider(t);
                }
            }
        }
    }
    if d.z.abs() > 1e-15 {
        for z in [zlo, zhi] {
            let t = (z - o.z) / d.z;
            let (x, y) = (o.x + t * d.x, o.y + t * d.y);
            if x * x + y * y <= r * r {
                consider(t);
            }
        }
    }
    best
}

/// The objects of a scene, placed on the highest surface below each (in file order, so an
/// object can rest on one listed before it).
pub fn place_objects(scene: &Scene) -> Vec<SimObject> {
    let mut placed: Vec<SimObject> = vec![];
    for o in &scene.objects {
        let cylinder = o.shape == Shape::Cylinder;
        let size = if cylinder {
            let d = o.size.first().copied().unwrap_or(0.0);
            [d, d, o.size.get(1).copied().unwrap_or(0.0)]
        } else {
            [
                o.size.first().copied().unwrap_or(0.0),
                o.size.get(1).copied().unwrap_or(0.0),
                o.size.get(2).copied().unwrap_or(0.0),
            ]
        };
        let mut obj = SimObject {
            name: o.name.clone(),
            cylinder,
            size,
            position: [o.at[0], o.at[1], 0.0],
            yaw: o.at[2],
            color: o.color.unwrap_or([180, 180, 180]),
            look: o.look.clone(),
            graspable: o.graspable,
            carried_by: None,
        };
        obj.position[2] = rest_height(scene, &placed, &obj, f64::INFINITY);
        placed.push(obj);
    }
    placed
}

/// The highest surface under `obj`'s centre that lies at or below `below`: the table, the
/// floor or another (uncarried) object whose footprint holds the centre.
pub fn rest_height(scene: &Scene, others: &[SimObject], obj: &SimObject, below: f64) -> f64 {
    let (x, y) = (obj.position[0], obj.position[1]);
    let mut h = scene.support_height(x, y).filter(|h| *h <= below + 1e-9).unwrap_or(f64::NEG_INFINITY);
    if let (Some(f), true) = (scene.floor.as_ref(), h == f64::NEG_INFINITY) {
        h = f.z;
    }
    for o in others {
        if o.name == obj.name || o.carried_by.is_some() {
            continue;
        }
        if o.footprint_contains(x, y, 0.0) && o.top() <= below + 1e-9 && o.top() > h {
            h = o.top();
        }
    }
    if h == f64::NEG_INFINITY {
        0.0
    } else {
        h
    }
}

/// The first hit of a ray among the table top (inside its extent), the floor, the walls and the
/// objects; the distance along the unit direction `dir`.
pub fn cast_ray(scene: &Scene, objects: &[SimObject], origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
    let mut best: Option<f64> = None;
    let mut consider = |t: Option<f64>| {
        if let Some(t) = t.filter(|t| *t >= 0.0 && t.is_finite()) {
            if best.is_none_or(|b| t < b) {
                best = Some(t);
            }
        }
    };
    if let Some(t) = &scene.table {
        let hit = plane_hit(origin, dir, t.surface_z).filter(|s| {
            let p = origin + dir * *s;
            let [[x0, x1], [y0, y1]] = t.extent;
            (x0..=x1).contains(&p.x) && (y0..=y1).contains(&p.y)
        });
        consider(hit);
    }
    if let Some(f) = &scene.floor {
        consider(plane_hit(origin, dir, f.z));
    }
    let floor_z = scene.floor.as_ref().map_or(0.0, |f| f.z);
    for w in &scene.walls {
        consider(wall_hit(origin, dir, w.from, w.to, floor_z, floor_z + w.height));
    }
    for o in objects {
        consider(o.intersect(origin, dir));
    }
    best
}

fn plane_hit(o: &Point3<f64>, d: &Vector3<f64>, z: f64) -> Option<f64> {
    if d.z.abs() < 1e-15 {
        return None;
    }
    let t = (z - o.z) / d.z;
    (t >= 0.0).then_some(t)
}

fn wall_hit(o: &Point3<f64>, d: &Vector3<f64>, from: [f64; 2], to: [f64; 2], zlo: f64, zhi: f64) -> Option<f64> {
    let (ex, ey) = (to[0] - from[0], to[1] - from[1]);
    let len = (ex * ex + ey * ey).sqrt();
    if len < 1e-12 {
        return None;
    }
    // The wall's horizontal normal.
    let (nx, ny) = (-ey / len, ex / len);
    let denom = nx * d.x + ny * d.y;
    if denom.abs() < 1e-15 {
        return None;
    }
    let t = (nx * (from[0] - o.x) + ny * (from[1] - o.y)) / denom;
    if t < 0.0 {
        return None;
    }
    let p = o + d * t;
    let s = ((p.x - from[0]) * ex + (p.y - from[1]) * ey) / (len * len);
    ((0.0..=1.0).contains(&s) && (zlo..=zhi).contains(&p.z)).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(x: f64, y: f64, yaw: f64) -> SimObject {
        SimObject {
            name: "b".into(),
            cylinder: false,
            size: [0.08, 0.05, 0.05],
            position: [x, y, -0.172],
            yaw,
            color: [1, 2, 3],
            look: None,
            graspable: true,
            carried_by: None,
        }
    }

    #[test]
    fn a_ray_straight_down_hits_the_top_of_a_box() {
        let b = block(0.5, 0.5, 0.3);
        let t = b.intersect(&Point3::new(0.5, 0.5, 0.1), &Vector3::new(0.0, 0.0, -1.0));
        assert!(t.is_some_and(|t| (t - (0.1 - b.top())).abs() < 1e-12));
        assert!(b.intersect(&Point3::new(0.6, 0.5, 0.1), &Vector3::new(0.0, 0.0, -1.0)).is_none());
    }

    #[test]
    fn widths_follow_the_yaw() {
        let b = block(0.0, 0.0, 0.0);
        assert!((b.width_along(&Vector3::y()) - 0.05).abs() < 1e-12);
        assert!((b.width_along(&Vector3::x()) - 0.08).abs() < 1e-12);
        let turned = block(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!((turned.width_along(&Vector3::y()) - 0.08).abs() < 1e-12);
    }

    #[test]
    fn cylinders_and_walls() {
        let mut c = block(0.0, 0.0, 0.0);
        c.cylinder = true;
        c.size = [0.1, 0.1, 0.2];
        let t = c.intersect(&Point3::new(-1.0, 0.0, -0.1), &Vector3::x());
        assert!(t.is_some_and(|t| (t - 0.95).abs() < 1e-12));
        let w = wall_hit(&Point3::new(0.0, 0.0, 0.1), &Vector3::x(), [1.5, -1.5], [1.5, 1.5], 0.0, 0.5);
        assert!(w.is_some_and(|t| (t - 1.5).abs() < 1e-12));
    }
}
