//! Scenario loading for the harness: a path, or the embedded thesis twin by default.

use std::path::{Path, PathBuf};

use anyhow::Result;
use sim::spec::scenario::Scenario;

/// The thesis twin, embedded in the binary so that `twin run` works from any directory.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/thesis_square.ron");

/// Name under which the embedded scenario reports errors.
pub const DEFAULT_NAME: &str = "scenarios/thesis_square.ron (embedded)";

/// Loads `path`, or the embedded default when `None`.
pub fn load(path: Option<&Path>) -> Result<Scenario> {
    load_with(path, sim::spec::scenario::DEFAULT_MAX_SIM_SECONDS)
}

/// [`load`] with a limit on simulated time other than the default hour (`--max-sim-seconds`).
pub fn load_with(path: Option<&Path>, max_sim_seconds: f64) -> Result<Scenario> {
    let limits = sim::spec::scenario::Limits { max_sim_seconds };
    match path {
        Some(p) => Ok(Scenario::from_path_with(p, limits)?),
        None => Ok(Scenario::from_str_with(
            DEFAULT_SCENARIO,
            DEFAULT_NAME,
            &PathBuf::from("scenarios"),
            limits,
        )?),
    }
}

/// A named starting point for a scenario's `slam` section, `slam: (preset: Thesis, …)`: the
/// section's other fields override the preset's, nested sections field by field (so
/// `frontend: (two_view: (threshold_px: 1.0))` keeps the preset's solver). Without a preset the
/// fields override [`slam::vo::VslamConfig::default`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
pub enum SlamPreset {
    /// The thesis's own pipeline, [`slam::vo::VslamConfig::thesis`].
    Thesis,
}

impl SlamPreset {
    /// The preset's configuration.
    pub fn config(self) -> slam::vo::VslamConfig {
        match self {
            SlamPreset::Thesis => slam::vo::VslamConfig::thesis(),
        }
    }
}

/// The scenario's `slam` section as a typed configuration (defaults when absent), parsed from the
/// scenario's source so that errors name file, line and column.
pub fn slam_section(s: &Scenario) -> Result<slam::vo::VslamConfig> {
    slam_section_with(s, None)
}

/// As [`slam_section`], over `preset` when the section names none itself (a preset the section
/// names wins).
pub fn slam_section_with(
    s: &Scenario,
    preset: Option<SlamPreset>,
) -> Result<slam::vo::VslamConfig> {
    let Some(section) = parse_section(s)? else {
        return Ok(preset.map(SlamPreset::config).unwrap_or_default());
    };
    // The section's loop-closure settings (the rest at their defaults, which are in range) are
    // checked as written: the overlay on a preset, and a sweep's axes, go through JSON, where a
    // NaN becomes null, i.e. `None` for an optional bound (no check at all, silently).
    section
        .fields
        .loop_closure
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: slam section: {e}", s.origin))?;
    match section.preset.or(preset) {
        None => Ok(section.fields),
        Some(p) => preset::overlay(&p.config(), &section.fields, &s.slam)
            .map_err(|e| anyhow::anyhow!("{}: slam section over preset {p:?}: {e}", s.origin)),
    }
}

/// The preset the scenario's `slam` section names, if any.
pub fn slam_preset(s: &Scenario) -> Result<Option<SlamPreset>> {
    Ok(parse_section(s)?.and_then(|section| section.preset))
}

/// The typed `slam` section (`None` when absent).
fn parse_section(s: &Scenario) -> Result<Option<preset::Section>> {
    #[derive(serde::Deserialize)]
    struct SlamOnly {
        #[serde(default)]
        slam: Option<preset::Section>,
    }
    if matches!(s.slam, ron::Value::Unit) || s.source.is_empty() {
        return Ok(None);
    }
    let parsed: SlamOnly = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(&s.source)
        .map_err(|e| {
            anyhow::anyhow!(
                "{}:{}:{}: slam section: {}",
                s.origin,
                e.span.start.line,
                e.span.start.col,
                e.code
            )
        })?;
    Ok(parsed.slam)
}

/// The `preset` key of a `slam` section and the overlay of the section's explicit fields on a
/// preset.
mod preset {
    use std::fmt;

    use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, Visitor};
    use serde::Deserialize;
    use slam::vo::VslamConfig;

    use super::SlamPreset;

    /// A `slam` section: its `preset` (if any) and its other fields over the defaults.
    pub(super) struct Section {
        pub(super) preset: Option<SlamPreset>,
        pub(super) fields: VslamConfig,
    }

    impl<'de> Deserialize<'de> for Section {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            let mut preset = None;
            let fields = VslamConfig::deserialize(SkipPreset {
                inner: d,
                preset: &mut preset,
            })?;
            Ok(Section { preset, fields })
        }
    }

    /// Hands a struct to `VslamConfig`'s derived deserializer without its `preset` key, which it
    /// stores aside; everything else (positions in errors included) is the inner deserializer's.
    struct SkipPreset<'p, D> {
        inner: D,
        preset: &'p mut Option<SlamPreset>,
    }

    impl<'de, D: Deserializer<'de>> Deserializer<'de> for SkipPreset<'_, D> {
        type Error = D::Error;

        fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, D::Error> {
            let visitor = SkipVisitor {
                inner: v,
                preset: self.preset,
            };
            self.inner.deserialize_any(visitor)
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            name: &'static str,
            fields: &'static [&'static str],
            v: V,
        ) -> Result<V::Value, D::Error> {
            let visitor = SkipVisitor {
                inner: v,
                preset: self.preset,
            };
            self.inner.deserialize_struct(name, fields, visitor)
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }

    struct SkipVisitor<'p, V> {
        inner: V,
        preset: &'p mut Option<SlamPreset>,
    }

    impl<'de, V: Visitor<'de>> Visitor<'de> for SkipVisitor<'_, V> {
        type Value = V::Value;

        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            self.inner.expecting(f)
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<V::Value, A::Error> {
            self.inner.visit_map(SkipAccess {
                inner: map,
                preset: self.preset,
            })
        }
    }

    struct SkipAccess<'p, A> {
        inner: A,
        preset: &'p mut Option<SlamPreset>,
    }

    impl<'de, A: MapAccess<'de>> MapAccess<'de> for SkipAccess<'_, A> {
        type Error = A::Error;

        fn next_key_seed<K: DeserializeSeed<'de>>(
            &mut self,
            seed: K,
        ) -> Result<Option<K::Value>, A::Error> {
            loop {
                let Some(key) = self.inner.next_key::<String>()? else {
                    return Ok(None);
                };
                if key == "preset" {
                    if self.preset.is_some() {
                        return Err(de::Error::duplicate_field("preset"));
                    }
                    *self.preset = Some(self.inner.next_value()?);
                    continue;
                }
                return seed
                    .deserialize(de::value::StringDeserializer::<A::Error>::new(key))
                    .map(Some);
            }
        }

        fn next_value_seed<S: DeserializeSeed<'de>>(
            &mut self,
            seed: S,
        ) -> Result<S::Value, A::Error> {
            self.inner.next_value_seed(seed)
        }

        fn size_hint(&self) -> Option<usize> {
            self.inner.size_hint()
        }
    }

    /// `base` with every field that `set` (the section as written) names replaced by that field
    /// of `fields` (the section parsed over the defaults); a named struct is overlaid field by
    /// field, anything else (numbers, enums, options, lists) replaced whole.
    pub(super) fn overlay(
        base: &VslamConfig,
        fields: &VslamConfig,
        set: &ron::Value,
    ) -> Result<VslamConfig, serde_json::Error> {
        let mut merged = serde_json::to_value(base)?;
        let over = serde_json::to_value(fields)?;
        overlay_json(&mut merged, &over, set, true);
        serde_json::from_value(merged)
    }

    fn overlay_json(
        base: &mut serde_json::Value,
        over: &serde_json::Value,
        set: &ron::Value,
        top: bool,
    ) {
        let (Some(b), Some(o), ron::Value::Map(m)) = (base.as_object_mut(), over.as_object(), set)
        else {
            *base = over.clone();
            return;
        };
        let keys: Vec<&str> = m
            .iter()
            .filter_map(|(k, _)| match k {
                ron::Value::String(k) => Some(k.as_str()),
                _ => None,
            })
            .filter(|k| !(top && *k == "preset"))
            .collect();
        // A struct variant of an enum (`Gaussian(sigma_px: 2.0, radius: 3)`) reads as a map of
        // its fields, which are not the keys of the variant's JSON object: replace it whole.
        if !top
            && !keys
                .iter()
                .all(|k| b.contains_key(*k) && o.contains_key(*k))
        {
            *base = over.clone();
            return;
        }
        for (k, v) in m.iter() {
            let ron::Value::String(k) = k else { continue };
            if top && k == "preset" {
                continue;
            }
            if let (Some(bv), Some(ov)) = (b.get_mut(k), o.get(k)) {
                overlay_json(bv, ov, v, false);
            }
        }
    }
}

/// True when the scenario's `slam` section sets `key` explicitly.
pub fn slam_section_sets(s: &Scenario, key: &str) -> bool {
    match &s.slam {
        ron::Value::Map(m) => m
            .iter()
            .any(|(k, _)| matches!(k, ron::Value::String(name) if name == key)),
        _ => false,
    }
}

/// Wall polylines and box footprints as 2D segments in the world (for plots).
pub fn outline_segments(s: &Scenario) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    for w in &s.world.walls {
        for pair in w.points.windows(2) {
            out.push((pair[0], pair[1]));
        }
        if w.closed && w.points.len() > 2 {
            if let (Some(&a), Some(&b)) = (w.points.last(), w.points.first()) {
                out.push((a, b));
            }
        }
    }
    for b in &s.world.boxes {
        let (c, sn) = b.yaw_deg.to_radians().sin_cos();
        let (hx, hy) = (b.size.0 / 2.0, b.size.1 / 2.0);
        let corner = |sx: f64, sy: f64| {
            (
                b.center.0 + sn * sx * hx - c * sy * hy,
                b.center.1 + c * sx * hx + sn * sy * hy,
            )
        };
        let k = [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ];
        for i in 0..4 {
            out.push((k[i], k[(i + 1) % 4]));
        }
    }
    out
}

/// A copy of a scenario text with its `motion: [ … ]` list replaced by `motion` (for quick tests
/// and previews on a shorter path).
pub fn replace_motion(text: &str, motion: &str) -> anyhow::Result<String> {
    let start = text
        .find("motion:")
        .ok_or_else(|| anyhow::anyhow!("no motion: section"))?;
    let open = text[start..]
        .find('[')
        .ok_or_else(|| anyhow::anyhow!("motion: is not a list"))?
        + start;
    let mut depth = 0i32;
    for (i, ch) in text[open..].char_indices() {
        match ch {
            '[' | '(' | '{' => depth += 1,
            ']' | ')' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return Ok(format!(
                        "{}{motion}{}",
                        &text[..open],
                        &text[open + i + 1..]
                    ));
                }
            }
            _ => {}
        }
    }
    anyhow::bail!("unterminated motion list")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with_slam(section: &str) -> Scenario {
        let text = DEFAULT_SCENARIO.replacen(
            "    noise:",
            &format!("    slam: {section},\n    noise:"),
            1,
        );
        Scenario::from_str(&text, "t.ron", Path::new("scenarios")).expect("sim accepts the section")
    }

    fn json(c: &slam::vo::VslamConfig) -> serde_json::Value {
        serde_json::to_value(c).expect("serializes")
    }

    #[test]
    fn a_preset_section_is_the_preset_and_explicit_fields_override_it() {
        use slam::geometry::Solver;
        use slam::vo::loops::{GraphOdometry, LoopInformation};
        use slam::vo::VslamConfig;
        let thesis = VslamConfig::thesis();
        let s = with_slam("(preset: Thesis)");
        assert_eq!(slam_preset(&s).expect("parses"), Some(SlamPreset::Thesis));
        assert_eq!(json(&slam_section(&s).expect("parses")), json(&thesis));
        // Top-level, nested, option and enum fields (a struct variant too) override; the
        // preset's siblings of a nested field stay (solver, refine), and so does everything the
        // section does not name.
        let s = with_slam(
            "(preset: Thesis, stride: 5, \
             frontend: (two_view: (threshold_px: 1.0, plane_normal_prior: Some((0.0, 0.0, 1.0)))), \
             loop_closure: (information: Identity(unit_m: 1.0), odometry: Fused))",
        );
        let c = slam_section(&s).expect("parses");
        assert_eq!(c.stride, 5);
        assert_eq!(c.frontend.two_view.threshold_px, 1.0);
        assert_eq!(c.frontend.two_view.solver, Solver::EightPointF);
        assert!(!c.frontend.two_view.refine);
        assert_eq!(
            c.frontend.two_view.plane_normal_prior,
            Some([0.0, 0.0, 1.0])
        );
        assert_eq!(
            c.loop_closure.information,
            LoopInformation::Identity { unit_m: 1.0 }
        );
        assert_eq!(c.loop_closure.odometry, GraphOdometry::Fused);
        assert!(c.loop_closure.enabled && c.loop_closure.cauchy_width == 0.0);
        let mut expect = thesis.clone();
        expect.stride = 5;
        expect.frontend.two_view.threshold_px = 1.0;
        expect.frontend.two_view.plane_normal_prior = Some([0.0, 0.0, 1.0]);
        expect.loop_closure.information = LoopInformation::Identity { unit_m: 1.0 };
        expect.loop_closure.odometry = GraphOdometry::Fused;
        assert_eq!(json(&c), json(&expect));
        // The preset as a default (`--estimator thesis`): a section naming none gets it under its
        // fields, a scenario without a section is the preset.
        let s = with_slam("(stride: 7)");
        let c = slam_section_with(&s, Some(SlamPreset::Thesis)).expect("parses");
        let mut expect = thesis.clone();
        expect.stride = 7;
        assert_eq!(json(&c), json(&expect));
        assert_eq!(slam_section(&s).expect("parses").stride, 7);
        assert_eq!(slam_preset(&s).expect("parses"), None);
        let plain = load(None).expect("embedded");
        assert_eq!(
            json(&slam_section_with(&plain, Some(SlamPreset::Thesis)).expect("parses")),
            json(&thesis)
        );
        assert_eq!(
            json(&slam_section(&plain).expect("parses")),
            json(&VslamConfig::default())
        );
    }

    #[test]
    fn loop_closure_settings_are_checked_before_the_json_overlay() {
        // Over the thesis preset a NaN bound would cross JSON as null, i.e. `None`: no check.
        for (section, field) in [
            (
                "(preset: Thesis, loop_closure: (residual_chi2: Some(NaN)))",
                "residual_chi2",
            ),
            (
                "(loop_closure: (residual_chi2: Some(NaN)))",
                "residual_chi2",
            ),
            (
                "(preset: Thesis, loop_closure: (gate_chi2: NaN))",
                "gate_chi2",
            ),
            ("(loop_closure: (max_sigma_m: Some(-1.0)))", "max_sigma_m"),
        ] {
            for preset in [None, Some(SlamPreset::Thesis)] {
                let err = slam_section_with(&with_slam(section), preset)
                    .expect_err(section)
                    .to_string();
                assert!(
                    err.starts_with("t.ron: slam section: invalid parameter ")
                        && err.contains(&format!("loop_closure.{field}: must be finite and > 0")),
                    "{section}: {err}"
                );
            }
        }
        let ok = with_slam("(preset: Thesis, loop_closure: (residual_chi2: Some(16.27)))");
        let c = slam_section(&ok).expect("in range");
        assert_eq!(c.loop_closure.residual_chi2, Some(16.27));
    }

    #[test]
    fn preset_sections_keep_typed_errors_with_positions() {
        let line = DEFAULT_SCENARIO
            .lines()
            .position(|l| l.starts_with("    noise:"))
            .expect("noise line")
            + 1;
        for (section, word) in [
            ("(preset: Thesis, strid: 5)", "strid"),
            ("(preset: Thesis, loop_closure: (enabld: true))", "enabld"),
            (
                "(preset: Thesis, frontend: (two_view: (solver: Foo)))",
                "Foo",
            ),
            ("(preset: Thesis2)", "Thesis2"),
            ("(preset: Thesis, preset: Thesis)", "preset"),
        ] {
            let err = slam_section(&with_slam(section)).unwrap_err().to_string();
            assert!(
                err.starts_with(&format!("t.ron:{line}:")),
                "{section}: {err}"
            );
            assert!(err.contains(word), "{section}: {err}");
        }
    }

    #[test]
    fn slam_section_is_typed_and_errors_name_the_position() {
        let s = with_slam("(stride: 5, frontend: (two_view: (solver: EightPointF)))");
        let cfg = slam_section(&s).expect("parses");
        assert_eq!(cfg.stride, 5);
        assert_eq!(
            cfg.frontend.two_view.solver,
            slam::geometry::Solver::EightPointF
        );
        assert!(slam_section_sets(&s, "stride") && !slam_section_sets(&s, "mount"));
        let bad = with_slam("(strid: 5)");
        let err = slam_section(&bad).unwrap_err().to_string();
        let line = DEFAULT_SCENARIO
            .lines()
            .position(|l| l.starts_with("    noise:"))
            .expect("noise line")
            + 1;
        assert!(err.starts_with(&format!("t.ron:{line}:")), "{err}");
        assert!(err.contains("strid"), "{err}");
    }
}
