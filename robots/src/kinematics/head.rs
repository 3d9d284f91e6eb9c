//! Pointing a pan-tilt head (robots.md §7.7 `lookAt`): the pan and tilt that aim the head's
//! pan axis at a point, all in the config frame.

use nalgebra::Vector3;

/// pan = atan2(y − h_y, x − h_x), tilt = atan2(h_z − z, horizontal distance), where `pivot` h
/// is the pan axis position; positive tilt looks down. Checking them against the head's
/// limits is the caller's (the limiter refuses results outside them).
pub fn look_at(pivot: &Vector3<f64>, point: &Vector3<f64>) -> (f64, f64) {
    let d = point - pivot;
    let pan = d.y.atan2(d.x);
    let tilt = (-d.z).atan2(d.x.hypot(d.y));
    (pan, tilt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

    #[test]
    fn pan_follows_the_bearing_and_tilt_the_drop() {
        let h = Vector3::new(0.06, 0.0, 0.686);
        let (pan, tilt) = look_at(&h, &Vector3::new(1.06, 0.0, 0.686));
        assert_eq!((pan, tilt), (0.0, 0.0));
        let (pan, tilt) = look_at(&h, &Vector3::new(0.06, 1.0, -0.314));
        assert!((pan - FRAC_PI_2).abs() < 1e-12 && (tilt - FRAC_PI_4).abs() < 1e-12);
        let (_, tilt) = look_at(&h, &Vector3::new(1.06, 0.0, 1.686));
        assert!((tilt + FRAC_PI_4).abs() < 1e-12, "a point above looks up: negative tilt");
    }
}
