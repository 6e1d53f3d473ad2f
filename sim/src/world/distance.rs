//! Distances in the floor plane (world x forward, y left, metres): from a point to a segment,
//! and to a rotated rectangle (a box footprint; 0 inside). Used by scenario validation and by
//! the navigation map.

use crate::spec::P2;

/// Distance from point `p` to segment `a`–`b`.
pub fn point_segment_distance(p: P2, a: P2, b: P2) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

/// Distance from point `p` to a rotated rectangle (0 inside).
pub fn point_box_distance(p: P2, center: P2, size: P2, yaw_deg: f64) -> f64 {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    let (rx, ry) = (p.0 - center.0, p.1 - center.1);
    let (lx, ly) = (c * rx + s * ry, -s * rx + c * ry);
    let ox = (lx.abs() - 0.5 * size.0).max(0.0);
    let oy = (ly.abs() - 0.5 * size.1).max(0.0);
    ox.hypot(oy)
}
