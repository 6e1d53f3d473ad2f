//! `twin export` of thesis_square, images included (issue #19: the MCAP export ≤ 1.5× the TUM
//! export's time). Each sample simulates, renders and writes all 556 frames into a fresh
//! directory, as `twin export` does; the difference between the formats is the writing.

use std::path::{Path, PathBuf};

use twin::export::mcap::Profile;
use twin::export::{export_with, ExportOptions, Format};

fn main() {
    divan::main();
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("twin-bench-export-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Removes an export when dropped, which divan does after the sample's timing.
struct Remove(PathBuf);

impl Drop for Remove {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[divan::bench(args = ["tum", "mcap-foxglove", "mcap-ros2"], sample_count = 2, sample_size = 1)]
fn thesis_square_export(bencher: divan::Bencher, format: &str) {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/thesis_square.ron");
    let (f, profile) = match format {
        "tum" => (Format::Tum, Profile::Foxglove),
        "mcap-foxglove" => (Format::Mcap, Profile::Foxglove),
        _ => (Format::Mcap, Profile::Ros2),
    };
    bencher.with_inputs(|| out_dir(format)).bench_values(|out| {
        let opts = ExportOptions {
            profile,
            ..ExportOptions::default()
        };
        export_with(Some(&scenario), &[f], &out, opts).expect("export");
        Remove(out)
    });
}
