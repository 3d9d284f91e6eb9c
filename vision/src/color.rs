//! Colour (vision.md §4, §9): 8-bit RGB → YCbCr by the integer BT.601 full-range formula, its
//! real-valued display inverse, and the 5-stop viridis colormap of the map images.

/// (Y, Cb, Cr) of an 8-bit RGB pixel, exactly as §4 writes it (14-bit fixed point).
pub fn rgb_to_ycc(rgb: [u8; 3]) -> [u8; 3] {
    let [r, g, b] = rgb.map(i32::from);
    let y = (4899 * r + 9617 * g + 1868 * b + 8192) >> 14;
    let cr = (((r - y) * 11682 + 2_105_344) >> 14).clamp(0, 255);
    let cb = (((b - y) * 9241 + 2_105_344) >> 14).clamp(0, 255);
    // y is a weighted mean of values in 0..=255 (the weights sum to 2^14), so it fits a byte.
    [y.clamp(0, 255) as u8, cb as u8, cr as u8]
}

/// Interleaved 8-bit RGB pixels as interleaved (Y, Cb, Cr), converted once (§4).
pub fn rgb_to_ycc_pixels(rgb: &[u8]) -> Vec<u8> {
    rgb.chunks_exact(3).flat_map(|p| rgb_to_ycc([p[0], p[1], p[2]])).collect()
}

/// The display inverse: real-valued, rounded half up and clamped. Lossy by a few DN.
pub fn ycc_to_rgb(ycc: [f64; 3]) -> [u8; 3] {
    let [y, cb, cr] = ycc;
    let r = y + 1.403 * (cr - 128.0);
    let g = y - 0.714 * (cr - 128.0) - 0.344 * (cb - 128.0);
    let b = y + 1.773 * (cb - 128.0);
    [r, g, b].map(to_byte)
}

/// Rounds half up and clamps to 0..=255 (NaN becomes 0).
fn to_byte(v: f64) -> u8 {
    let r = (v + 0.5).floor();
    if r.is_nan() {
        0
    } else {
        r.clamp(0.0, 255.0) as u8
    }
}

/// The stops of the colormap at t = 0, 0.25, 0.5, 0.75, 1.
const VIRIDIS: [[f64; 3]; 5] =
    [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];

/// The colour of t on the 5-stop viridis (t clamped to [0, 1]; NaN is the t = 0 colour).
pub fn colormap(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    [0, 1, 2].map(|c| to_byte(a[c] + (b[c] - a[c]) * f))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_seven_examples_of_section_4() {
        for (rgb, ycc) in [
            ([255, 0, 0], [76, 85, 255]),
            ([0, 255, 0], [150, 43, 21]),
            ([0, 0, 255], [29, 255, 107]),
            ([255, 255, 255], [255, 128, 128]),
            ([0, 0, 0], [0, 128, 128]),
            ([200, 150, 50], [154, 69, 161]),
            ([10, 20, 30], [18, 135, 122]),
        ] {
            assert_eq!(rgb_to_ycc(rgb), ycc, "{rgb:?}");
        }
        assert_eq!(rgb_to_ycc([77, 77, 77]), [77, 128, 128]);
    }

    #[test]
    fn every_grey_is_y_with_neutral_chroma() {
        for v in 0..=255u8 {
            assert_eq!(rgb_to_ycc([v, v, v]), [v, 128, 128]);
        }
    }

    #[test]
    fn the_inverse_is_lossy_by_a_few_dn() {
        assert_eq!(ycc_to_rgb([128.0, 128.0, 128.0]), [128, 128, 128]);
        assert_eq!(ycc_to_rgb([76.0, 85.0, 255.0]), [254, 0, 0]);
    }

    #[test]
    fn colormap_examples() {
        assert_eq!(colormap(0.5), [33, 145, 140]);
        assert_eq!(colormap(0.6), [57, 167, 123]);
        assert_eq!(colormap(0.125), [64, 42, 112]);
        assert_eq!(colormap(0.0), [68, 1, 84]);
        assert_eq!(colormap(1.0), [253, 231, 37]);
        assert_eq!(colormap(7.0), [253, 231, 37]);
        assert_eq!(colormap(f64::NAN), [68, 1, 84]);
    }
}
