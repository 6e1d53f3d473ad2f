//! Floor roughness under the robot: the camera's pitch and roll from the floor heights under the
//! two drive wheels and the caster (a render-side pose disturbance; the physics stays planar).
//!
//! Each of the three contact tracks rolls over its own random height profile h(s) of the distance
//! s it has travelled: Gaussian heights of σ = `height_rms_m` on a lattice of spacing
//! `length_m`, joined by Catmull–Rom cubics (smooth, so the attitude has no steps). Wheels of
//! radius R see the floor filtered by their own size; with the lattice spacing at or above the
//! contact patch this is ignored. With h_l, h_r under the wheels (track b) and h_c under the
//! caster a distance L behind the axle:
//!
//!   roll  = atan((h_l − h_r) / b)            (about body x: positive = left side up)
//!   pitch = atan((h_c − (h_l + h_r)/2) / L)  (about body y: positive = nose down, the caster
//!                                              behind rises)
//!   Δz    = (h_l + h_r) / 2                  (the axle's rise)
//!
//! The caster's travel is approximated by the mean wheel travel (exact when driving straight;
//! while turning in place it scrubs a circle of radius L, so its profile is sampled at L·|Δθ|
//! on top). Heights are counter-based: lattice node k of track `name` is a standard normal
//! drawn from SplitMix64 of FNV-1a(seed, name, k) by Box–Muller, so the profile is the same
//! whatever order and however often it is queried.

use crate::spec::noise::FloorBumpSpec;

/// Why a floor section is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("noise.floor_bumps.{field} = {value}: {why}")]
pub struct FloorError {
    /// The field.
    pub field: &'static str,
    /// Its value.
    pub value: f64,
    /// The allowed range.
    pub why: &'static str,
}

impl FloorBumpSpec {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), FloorError> {
        let bad = |field, value, why| Err(FloorError { field, value, why });
        if !(self.height_rms_m >= 0.0 && self.height_rms_m <= 0.02) {
            return bad("height_rms_m", self.height_rms_m, "must be in [0, 0.02] m");
        }
        if !(self.length_m >= 0.005 && self.length_m <= 10.0) {
            return bad("length_m", self.length_m, "must be in [0.005, 10] m");
        }
        if !(self.caster_m >= 0.02 && self.caster_m <= 2.0) {
            return bad("caster_m", self.caster_m, "must be in [0.02, 2] m");
        }
        Ok(())
    }
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A rough floor: three height profiles.
#[derive(Debug, Clone)]
pub struct Floor {
    spec: FloorBumpSpec,
    keys: [u64; 3],
}

impl Floor {
    /// The floor of scenario seed `seed`.
    pub fn new(spec: FloorBumpSpec, seed: u64) -> Result<Self, FloorError> {
        spec.validate()?;
        let key = |name: &str| {
            let mut b = seed.to_le_bytes().to_vec();
            b.extend_from_slice(name.as_bytes());
            crate::rng::fnv1a64(&b)
        };
        Ok(Floor {
            spec,
            keys: [key("floor.left"), key("floor.right"), key("floor.caster")],
        })
    }

    fn node(&self, track: usize, k: i64) -> f64 {
        let h = splitmix(self.keys[track] ^ splitmix(k as u64));
        let u1 = ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let u2 = (splitmix(h) >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Height of track `track` (0 left, 1 right, 2 caster) after rolling `s_m`, metres.
    pub fn height_m(&self, track: usize, s_m: f64) -> f64 {
        let x = s_m / self.spec.length_m;
        let k = x.floor();
        let u = x - k;
        let k = k as i64;
        let p = [-1, 0, 1, 2].map(|d| self.node(track, k + d));
        // Catmull–Rom through p1, p2.
        let c = 0.5
            * (2.0 * p[1]
                + (-p[0] + p[2]) * u
                + (2.0 * p[0] - 5.0 * p[1] + 4.0 * p[2] - p[3]) * u * u
                + (-p[0] + 3.0 * p[1] - 3.0 * p[2] + p[3]) * u * u * u);
        c * self.spec.height_rms_m
    }

    /// (roll, pitch, Δz) of the body, radians and metres, for wheel travels `s` (left, right),
    /// the heading change since the start `dtheta_rad` and the track `track_m`.
    pub fn attitude(&self, s: [f64; 2], dtheta_rad: f64, track_m: f64) -> (f64, f64, f64) {
        let hl = self.height_m(0, s[0]);
        let hr = self.height_m(1, s[1]);
        let sc = 0.5 * (s[0] + s[1]).abs() + self.spec.caster_m * dtheta_rad.abs();
        let hc = self.height_m(2, sc);
        let roll = ((hl - hr) / track_m).atan();
        let pitch = ((hc - 0.5 * (hl + hr)) / self.spec.caster_m).atan();
        (roll, pitch, 0.5 * (hl + hr))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Floor {
        let spec = FloorBumpSpec {
            height_rms_m: 0.001,
            length_m: 0.05,
            caster_m: 0.2,
        };
        Floor::new(spec, 4).expect("floor")
    }

    #[test]
    fn profile_passes_through_gaussian_nodes_of_the_given_sigma() {
        let f = floor();
        // At the nodes the cubic equals the node value; over 20 000 nodes σ is within 3 %.
        let v: Vec<f64> = (0..20_000)
            .map(|k| f.height_m(0, f64::from(k) * 0.05))
            .collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        assert!(m.abs() < 3e-5, "mean {m}");
        assert!((s / 0.001 - 1.0).abs() < 0.03, "σ {s}");
        // Continuous and deterministic.
        let (a, b) = (f.height_m(1, 0.123_456), f.height_m(1, 0.123_457));
        assert!((a - b).abs() < 1e-7);
        assert_eq!(f.height_m(2, 3.3), floor().height_m(2, 3.3));
    }

    #[test]
    fn attitude_follows_the_contact_heights() {
        let f = floor();
        let s = [0.31, 0.37];
        let (roll, pitch, dz) = f.attitude(s, 0.0, 0.2);
        let (hl, hr, hc) = (
            f.height_m(0, 0.31),
            f.height_m(1, 0.37),
            f.height_m(2, 0.34),
        );
        assert!((roll - ((hl - hr) / 0.2).atan()).abs() < 1e-15);
        assert!((dz - 0.5 * (hl + hr)).abs() < 1e-18);
        assert!((pitch - ((hc - 0.5 * (hl + hr)) / 0.2).atan()).abs() < 1e-15);
        let bad = FloorBumpSpec {
            caster_m: 0.0,
            ..f.spec
        };
        assert!(bad
            .validate()
            .expect_err("caster")
            .to_string()
            .contains("caster_m"));
    }
}
