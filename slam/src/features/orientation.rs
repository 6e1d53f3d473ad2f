//! Keypoint orientation by the intensity centroid (thesis §4.1.4, Eq 4.20–4.22).
//!
//! Moments over the disc `u² + v² ≤ r²` centred on the keypoint (u right, v down, image frame):
//! `m_ab = Σ u^a v^b I(x + u, y + v)` (Eq 4.20), centroid `C = (m10 / m00, m01 / m00)` (Eq 4.21)
//! and angle `θ = atan2(m01, m10)` (Eq 4.22), in radians in (−π, π]. Because y points down, a
//! positive angle is clockwise on screen; rotating image content by +θ about the keypoint (in
//! the same frame) adds θ to the angle. A flat patch gives θ = 0. Computed on the unsmoothed
//! image, like ORB.

use super::Keypoint;
use crate::GrayImage;

/// Default moment radius (ORB: half the 31-pixel patch).
pub const ORIENTATION_RADIUS: usize = 15;

/// Half-widths of the disc rows: `umax[|v|] = floor(sqrt(r² − v²))`.
pub fn disc_half_widths(radius: usize) -> Vec<usize> {
    (0..=radius)
        .map(|v| {
            let mut u = ((radius * radius - v * v) as f64).sqrt() as usize;
            while (u + 1) * (u + 1) + v * v <= radius * radius {
                u += 1;
            }
            while u * u + v * v > radius * radius {
                u -= 1;
            }
            u
        })
        .collect()
}

/// Largest supported moment radius (keeps the row sums exact in 32-bit integers).
pub const MAX_ORIENTATION_RADIUS: usize = 127;

/// `RAMP[i] = i − 127`: the column offsets u of a disc row.
const RAMP: [i16; 2 * MAX_ORIENTATION_RADIUS + 1] = {
    let mut r = [0i16; 2 * MAX_ORIENTATION_RADIUS + 1];
    let mut i = 0;
    while i < r.len() {
        r[i] = i as i16 - MAX_ORIENTATION_RADIUS as i16;
        i += 1;
    }
    r
};

/// Intensity-centroid angle at integer pixel (x, y), or `None` when the disc leaves the image
/// or its radius (`umax.len() − 1`) exceeds [`MAX_ORIENTATION_RADIUS`].
pub fn centroid_angle(img: &GrayImage, x: usize, y: usize, umax: &[usize]) -> Option<f32> {
    let r = umax.len().checked_sub(1)?;
    if r > MAX_ORIENTATION_RADIUS || umax.iter().any(|&u| u > r) {
        return None;
    }
    let (w, h) = (img.width(), img.height());
    if x < r || y < r || x + r >= w || y + r >= h {
        return None;
    }
    let d = img.data();
    let c = y * w + x;
    let (mut m10, mut m01) = (0i64, 0i64);
    let row = &d[c - umax[0]..=c + umax[0]];
    for (i, &p) in row.iter().enumerate() {
        m10 += (i as i64 - umax[0] as i64) * p as i64;
    }
    for (v, &u) in umax.iter().enumerate().skip(1) {
        let below = &d[c + v * w - u..=c + v * w + u];
        let above = &d[c - v * w - u..=c - v * w + u];
        // i32 is exact here: |usum| ≤ 2 r² · 510 and |vsum| ≤ (2r + 1) · 255 for r ≤ 127.
        // 16-bit products summed in 32 bits (vectorises to pmaddwd).
        let ramp = &RAMP[MAX_ORIENTATION_RADIUS - u..=MAX_ORIENTATION_RADIUS + u];
        let mut vsum = 0i32;
        let mut usum = 0i32;
        for ((&b, &a), &du) in below.iter().zip(above).zip(ramp) {
            vsum += b as i32 - a as i32;
            usum += du as i32 * (b as i16 + a as i16) as i32;
        }
        m10 += usum as i64;
        m01 += v as i64 * vsum as i64;
    }
    Some((m01 as f64).atan2(m10 as f64) as f32)
}

/// Sets `angle` of every keypoint whose disc fits in the image; returns, per keypoint, whether
/// its angle was computed (others keep their angle).
pub fn compute_orientations(
    img: &GrayImage,
    keypoints: &mut [Keypoint],
    radius: usize,
) -> Vec<bool> {
    let umax = disc_half_widths(radius);
    keypoints
        .iter_mut()
        .map(|kp| {
            let (x, y) = (kp.x.round(), kp.y.round());
            if !(x >= 0.0 && y >= 0.0) {
                return false;
            }
            match centroid_angle(img, x as usize, y as usize, &umax) {
                Some(a) => {
                    kp.angle = a;
                    true
                }
                None => false,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_rows() {
        let u = disc_half_widths(15);
        assert_eq!(u[0], 15);
        assert_eq!(u[15], 0);
        assert_eq!(u[9], 12); // 12² + 9² = 225
        assert_eq!(u[10], 11); // 11² + 10² = 221 ≤ 225 < 12² + 10²
    }

    #[test]
    fn angle_of_linear_ramps_points_up_the_gradient() {
        let umax = disc_half_widths(15);
        let cases = [(1i32, 0i32), (0, 1), (-1, 0), (1, 1), (-1, 2), (0, -1)];
        for (gx, gy) in cases {
            let img = GrayImage::from_fn(41, 41, |x, y| {
                (128 + 2 * (gx * (x as i32 - 20) + gy * (y as i32 - 20))) as u8
            });
            let a = centroid_angle(&img, 20, 20, &umax).unwrap() as f64;
            let want = f64::atan2(gy as f64, gx as f64);
            // The disc is symmetric, so the centroid lies exactly along the ramp direction.
            assert!((a - want).abs() < 1e-6, "{a} vs {want}");
        }
        let flat = GrayImage::filled(41, 41, 50);
        assert_eq!(centroid_angle(&flat, 20, 20, &umax), Some(0.0));
        assert_eq!(centroid_angle(&flat, 14, 20, &umax), None);
    }
}
