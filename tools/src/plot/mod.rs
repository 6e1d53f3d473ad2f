//! Pictures, drawn with `plotters` on its bitmap backend (PNG, written by `sim::image_io`) and
//! its SVG backend: the top-down view of a run beside its error curves ([`topdown()`]), and the
//! sweep charts (`crate::sweep::chart`). Text is set in DejaVu Sans, embedded in the binary
//! (`tools/assets/`), so no system font or font library is needed. Every picture is laid out
//! in explicit pixel rectangles ([`Rect`], [`Panel`]) before anything is drawn, so that the
//! layout (a legend never covering the data) can be tested without reading pixels.

/// What a reader sees instead of field names.
pub mod labels;
/// `map.png`: the SLAM's map seen from above against the true walls (thesis Fig 36).
pub mod map;
/// `trajectory.png` of `twin run --out`: the top-down view beside the error curves (Figs 33–37).
pub mod topdown;

pub use labels::number;
pub use topdown::{topdown, topdown_layout, TopdownLayout};

use std::path::Path;
use std::sync::OnceLock;

use anyhow::{bail, Result};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::imageio::Rgb;

/// DejaVu Sans 2.37 (Bitstream Vera licence, DejaVu changes public domain; see
/// `tools/assets/README.md`).
pub static FONT_TTF: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// The family name every style uses; the embedded font is registered under it.
pub const FONT: &str = "sans-serif";

/// Registers the embedded font with `plotters` (once per process).
pub fn register_font() -> Result<()> {
    static OK: OnceLock<bool> = OnceLock::new();
    let ok = *OK
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, FONT_TTF).is_ok());
    if !ok {
        bail!("the embedded font (DejaVu Sans) did not load");
    }
    Ok(())
}

/// The text style of the embedded font at `size` pixels.
pub fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT), size, FontStyle::Normal)
}

/// Width and height in pixels of `text` set at `size` (0 when the font cannot measure it).
pub fn text_size(text: &str, size: f64) -> (i32, i32) {
    if register_font().is_err() {
        return (0, 0);
    }
    font(size)
        .box_size(text)
        .map(|(w, h)| (w as i32, h as i32))
        .unwrap_or((0, 0))
}

/// The "nice" step (1, 2 or 5 × 10ⁿ) giving at most about `n` intervals over `span`.
pub fn nice_step(span: f64, n: usize) -> f64 {
    let span = span.abs().max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

/// The multiples of `step` in [lo, hi] (tick positions), rounded to the step.
pub fn ticks(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let start = (lo / step - 1e-9).ceil() as i64;
    let end = (hi / step + 1e-9).floor() as i64;
    (start..=end).map(|k| k as f64 * step).collect()
}

/// A linear f64 axis from `lo` to `hi` whose tick marks, labels and grid lines are exactly the
/// given values (plotters' own choice would differ between x and y of an equal-aspect view).
#[derive(Debug, Clone)]
pub struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ticked {
    /// The axis over `range` with ticks at the multiples of `step` inside it.
    pub fn new(range: std::ops::Range<f64>, step: f64) -> Ticked {
        Ticked {
            ticks: ticks(range.start, range.end, step),
            lo: range.start,
            hi: range.end,
        }
    }

    /// The axis over `range` with ticks at `ticks`.
    pub fn with_ticks(range: std::ops::Range<f64>, ticks: Vec<f64>) -> Ticked {
        Ticked {
            lo: range.start,
            hi: range.end,
            ticks,
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        RangedCoordf64::from(self.lo..self.hi).map(v, limit)
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold points only: no light grid lines between the ticks.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// An axis-aligned pixel rectangle (x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
    /// Width.
    pub w: i32,
    /// Height.
    pub h: i32,
}

impl Rect {
    /// A rectangle from its top-left corner and size.
    pub const fn new(x: i32, y: i32, w: i32, h: i32) -> Rect {
        Rect { x, y, w, h }
    }

    /// One past the right edge.
    pub fn right(&self) -> i32 {
        self.x + self.w
    }

    /// One past the bottom edge.
    pub fn bottom(&self) -> i32 {
        self.y + self.h
    }

    /// Whether the two share any pixel.
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x < o.right() && o.x < self.right() && self.y < o.bottom() && o.y < self.bottom()
    }

    /// Whether `o` lies inside this rectangle.
    pub fn contains(&self, o: &Rect) -> bool {
        o.x >= self.x && o.y >= self.y && o.right() <= self.right() && o.bottom() <= self.bottom()
    }

    /// The smallest rectangle holding the points (x, y) given, in pixels.
    pub fn bounding(points: impl IntoIterator<Item = (i32, i32)>) -> Option<Rect> {
        let mut it = points.into_iter();
        let (x, y) = it.next()?;
        let (mut x0, mut y0, mut x1, mut y1) = (x, y, x, y);
        for (x, y) in it {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        Some(Rect::new(x0, y0, x1 - x0 + 1, y1 - y0 + 1))
    }

    /// The part of `root` this rectangle covers.
    pub fn area<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawingArea<DB, Shift> {
        root.clone().shrink(
            (self.x, self.y),
            (self.w.max(1) as u32, self.h.max(1) as u32),
        )
    }
}

/// A chart panel: its outer rectangle, the label areas left (y ticks and title) and below (x
/// ticks and title) of the plotting area, and margins above and to the right of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Panel {
    /// The whole panel.
    pub outer: Rect,
    /// Width of the y label area.
    pub left: i32,
    /// Height of the x label area.
    pub bottom: i32,
    /// Margin above the plotting area.
    pub top: i32,
    /// Margin right of the plotting area (room for the last x tick label).
    pub right: i32,
}

impl Panel {
    /// The plotting area, where the data are drawn.
    pub fn plot(&self) -> Rect {
        Rect::new(
            self.outer.x + self.left,
            self.outer.y + self.top,
            self.outer.w - self.left - self.right,
            self.outer.h - self.top - self.bottom,
        )
    }

    /// A `plotters` chart builder on this panel whose plotting area is [`Panel::plot`].
    pub fn builder<'a, 'b, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut b = ChartBuilder::on(area);
        b.margin_top(self.top)
            .margin_right(self.right)
            .margin_left(0)
            .margin_bottom(0)
            .y_label_area_size(self.left)
            .x_label_area_size(self.bottom);
        b
    }
}

/// A picture with a fixed size, drawable on any `plotters` backend.
pub trait Picture {
    /// Width and height, pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the picture on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Renders a picture into an RGB canvas (bitmap backend).
pub fn render<P: Picture>(p: &P) -> Result<Rgb> {
    register_font()?;
    let (w, h) = p.size();
    let mut data = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut data, (w, h)).into_drawing_area();
        root.fill(&WHITE)?;
        p.draw(&root)?;
        root.present()?;
    }
    Ok(Rgb {
        width: w as usize,
        height: h as usize,
        data,
    })
}

/// Renders a picture and writes it as an RGB PNG.
pub fn save_png<P: Picture>(p: &P, path: &Path) -> Result<()> {
    render(p)?.save(path)
}

/// The picture as an SVG document (text as `<text>` in the `sans-serif` family).
pub fn svg<P: Picture>(p: &P) -> Result<String> {
    register_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, p.size()).into_drawing_area();
        root.fill(&WHITE)?;
        p.draw(&root)?;
        root.present()?;
    }
    Ok(s)
}

/// Text drawn with its anchor at `pos`.
pub fn text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &str,
    pos: (i32, i32),
    size: f64,
    color: &RGBColor,
    anchor: (HPos, VPos),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let style = font(size).color(color).pos(Pos::new(anchor.0, anchor.1));
    area.draw(&Text::new(s.to_string(), pos, style))?;
    Ok(())
}

pub use plotters::style::text_anchor::{HPos, Pos, VPos};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_font_registers_and_measures_text() {
        register_font().expect("font");
        let (w, h) = text_size("ATE RMSE [cm]", 16.0);
        assert!(w > 60 && w < 200, "{w}");
        assert!(h > 8 && h < 30, "{h}");
        // σ and ° are in the font (a missing glyph would measure as a box or nothing).
        assert!(text_size("σ°", 16.0).0 > 8);
    }

    #[test]
    fn panel_builder_puts_the_plotting_area_where_the_layout_says() {
        register_font().expect("font");
        let panel = Panel {
            outer: Rect::new(30, 40, 500, 300),
            left: 70,
            bottom: 50,
            top: 10,
            right: 20,
        };
        let mut buf = vec![255u8; 600 * 400 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (600, 400)).into_drawing_area();
        let area = panel.outer.area(&root);
        let chart = panel
            .builder(&area)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .expect("chart");
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let p = panel.plot();
        assert_eq!(
            (xr.start, xr.end, yr.start, yr.end),
            (p.x, p.right(), p.y, p.bottom())
        );
    }

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        assert_eq!(nice_step(4.0, 8), 0.5);
        assert_eq!(
            ticks(0.0, 4.0, 0.5),
            vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
        );
        // Raw step 0.074 / 6 = 0.0123 rounds up to the nice step 0.02.
        let step = nice_step(0.087 - 0.013, 6);
        assert!((step - 0.02).abs() < 1e-15);
        let t = ticks(0.013, 0.087, step);
        assert_eq!(t.len(), 4);
        assert!(t[0] >= 0.013 && t[3] <= 0.087, "{t:?}");
        assert_eq!(ticks(-12.5, 30.0, 10.0), vec![-10.0, 0.0, 10.0, 20.0, 30.0]);
    }

    #[test]
    fn rectangles_intersect_only_when_they_share_pixels() {
        let a = Rect::new(0, 0, 10, 10);
        assert!(a.intersects(&Rect::new(9, 9, 5, 5)));
        assert!(!a.intersects(&Rect::new(10, 0, 5, 5)));
        assert!(a.contains(&Rect::new(2, 2, 8, 8)));
        assert_eq!(
            Rect::bounding([(3, 4), (1, 9), (5, 2)]),
            Some(Rect::new(1, 2, 5, 8))
        );
    }
}
