//! The `world:` section: walls, boxes, free-standing quads, floor and ceiling.
//!
//! Frames: world x forward, y left, z up, metres. Walls and boxes stand on the floor (z = 0).
//! Every surface carries a [`crate::spec::texture::TextureSpec`]; texture coordinates are in metres along the surface
//! divided by the texture's `texel_m` (metres per texel). The render-ready form is
//! [`crate::world::scene`].

use serde::{Deserialize, Serialize};

use super::texture::TextureSpec;
use super::P2;

/// The static world: walls, boxes, free-standing quads, floor and ceiling.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Wall polylines (each a Rapier collider, rendered as vertical textured rectangles).
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    /// Boxes / pillars: non-planar structure (Rapier colliders, rendered with 4 sides and a top).
    #[serde(default)]
    pub boxes: Vec<BoxSpec>,
    /// Planar textured quads with an arbitrary 3D pose (e.g. a calibration checkerboard). Not colliders.
    #[serde(default)]
    pub quads: Vec<QuadSpec>,
    /// Floor texture (the plane z = 0). `None` renders the floor as uniform mid grey.
    #[serde(default)]
    pub floor: Option<TextureSpec>,
    /// Ceiling: a horizontal plane at `height_m`. `None` means open sky (background).
    #[serde(default)]
    pub ceiling: Option<CeilingSpec>,
    /// Gray level of rays that hit nothing (0–255).
    #[serde(default = "default_background")]
    pub background: u8,
}

fn default_background() -> u8 {
    0
}

/// A wall polyline: consecutive points are joined by vertical rectangles of `height_m`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Polyline vertices in the world, metres. At least two, no zero-length segment.
    pub points: Vec<P2>,
    /// Join the last point back to the first.
    #[serde(default)]
    pub closed: bool,
    /// Wall height above the floor, metres (> 0).
    pub height_m: f64,
    /// Texture, continuous along the polyline (u = arc length, v = height).
    pub texture: TextureSpec,
}

/// An axis-aligned (in its own frame) box standing on the floor.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Centre of the footprint in the world, metres.
    pub center: P2,
    /// Footprint size along the box's own x and y, metres (> 0).
    pub size: P2,
    /// Rotation of the box about z, degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Height, metres (> 0).
    pub height_m: f64,
    /// Texture of the four sides and the top.
    pub texture: TextureSpec,
}

/// A planar textured rectangle with an arbitrary 3D pose.
///
/// Its own frame: origin at the centre, the surface spans local x ∈ [−w/2, w/2] and
/// local y ∈ [−h/2, h/2]; the normal is local z. Texture u runs along local x, v along −local y
/// (so the texture appears upright when the quad faces the camera with local y up).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct QuadSpec {
    /// Centre in the world, metres.
    pub center: (f64, f64, f64),
    /// Orientation as roll, pitch, yaw in degrees (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of the quad frame in the world.
    pub rpy_deg: (f64, f64, f64),
    /// Width and height, metres (> 0).
    pub size: P2,
    /// Texture; u along local x from the left edge, v along −local y from the top edge.
    pub texture: TextureSpec,
}

/// The ceiling plane.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CeilingSpec {
    /// Height of the ceiling plane, metres (> 0).
    pub height_m: f64,
    /// Its texture.
    pub texture: TextureSpec,
}
