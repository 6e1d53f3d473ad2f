//! Readers of the committed fixtures (`benches/data/`) and a thread-CPU clock.

use std::path::PathBuf;
use std::sync::OnceLock;

use nalgebra::Vector2;
use slam::GrayImage;

/// The match fixture: normalized and undistorted-pixel coordinates, and the focal lengths.
pub struct Matches {
    /// Undistorted normalized coordinates, image 1.
    pub n1: Vec<Vector2<f64>>,
    /// Undistorted normalized coordinates, image 2.
    pub n2: Vec<Vector2<f64>>,
    /// Undistorted pixels `fx·xn + cx, fy·yn + cy`, image 1.
    pub u1: Vec<Vector2<f64>>,
    /// Undistorted pixels, image 2.
    pub u2: Vec<Vector2<f64>>,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
}

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/data")
}

/// Parses `matches_stereo_square_f0_f10.txt` (format: `tools/src/cmd/match_fixture.rs`).
pub fn load_matches() -> Matches {
    let path = data_dir().join("matches_stereo_square_f0_f10.txt");
    let text = std::fs::read_to_string(&path).expect("match fixture readable");
    let mut cal = None;
    let (mut n1, mut n2) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut it = line.split_whitespace();
        let tag = it.next();
        let v: Vec<f64> = it.map(|s| s.parse().expect("number in fixture")).collect();
        match tag {
            Some("calibration") => cal = Some((v[0], v[1], v[2], v[3])),
            Some("match") => {
                n1.push(Vector2::new(v[4], v[5]));
                n2.push(Vector2::new(v[6], v[7]));
            }
            _ => {}
        }
    }
    let (fx, fy, cx, cy) = cal.expect("calibration line in fixture");
    let px = |p: &Vector2<f64>| Vector2::new(fx * p.x + cx, fy * p.y + cy);
    Matches {
        u1: n1.iter().map(px).collect(),
        u2: n2.iter().map(px).collect(),
        n1,
        n2,
        fx,
        fy,
    }
}

/// The rectified stereo pair `stereo_square_f0_{left,right}_rect.png`.
pub fn load_pair() -> &'static (GrayImage, GrayImage) {
    static PAIR: OnceLock<(GrayImage, GrayImage)> = OnceLock::new();
    PAIR.get_or_init(|| {
        let read = |name: &str| {
            let img = image::open(data_dir().join(name))
                .expect("rectified PNG readable")
                .to_luma8();
            let (w, h) = img.dimensions();
            GrayImage::new(w as usize, h as usize, img.into_raw()).expect("valid image")
        };
        (
            read("stereo_square_f0_left_rect.png"),
            read("stereo_square_f0_right_rect.png"),
        )
    })
}

/// Median of a sample (upper median for an even count).
pub fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Hash of every output field of a disparity image (values and costs by their bits): equal
/// hashes before and after an optimisation show identical outputs.
pub fn digest(d: &slam::stereo::Disparity) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    (d.width, d.height, d.evaluations, d.shifted).hash(&mut h);
    d.valid.hash(&mut h);
    d.dy.hash(&mut h);
    for (v, c) in d.values.iter().zip(&d.cost) {
        (v.to_bits(), c.to_bits()).hash(&mut h);
    }
    h.finish()
}
