//! Sweep axis values as read from a spec: any serde value, as JSON, with every number finite.
//! JSON has no NaN or infinity; `serde_json::Value` would read them as `null`, which an optional
//! setting takes for `None`, so a `NaN` bound would silently become "no bound".

use serde::Deserialize;
use serde_json::Value;

/// Reads a list of axis values, refusing non-finite numbers at any depth.
pub(super) fn finite_values<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Vec<Value>, D::Error> {
    Vec::<FiniteValue>::deserialize(d).map(|v| v.into_iter().map(|f| f.0).collect())
}

/// A JSON value read from any serde format, with every number finite.
struct FiniteValue(Value);

impl<'de> Deserialize<'de> for FiniteValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(FiniteVisitor).map(FiniteValue)
    }
}

struct FiniteVisitor;

impl<'de> serde::de::Visitor<'de> for FiniteVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a number, string, boolean, option, list or map with finite numbers")
    }
    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom(format!("axis value {v} is not a finite number")))
    }
    fn visit_char<E>(self, v: char) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_str<E>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> std::result::Result<Value, D::Error> {
        FiniteValue::deserialize(d).map(|f| f.0)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(
        self,
        mut a: A,
    ) -> std::result::Result<Value, A::Error> {
        let mut v = Vec::new();
        while let Some(FiniteValue(x)) = a.next_element()? {
            v.push(x);
        }
        Ok(Value::Array(v))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(
        self,
        mut a: A,
    ) -> std::result::Result<Value, A::Error> {
        let mut m = serde_json::Map::new();
        while let Some((k, FiniteValue(x))) = a.next_entry::<String, FiniteValue>()? {
            m.insert(k, x);
        }
        Ok(Value::Object(m))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct L(#[serde(deserialize_with = "finite_values")] Vec<Value>);

    #[test]
    fn finite_values_read_as_json_and_non_finite_ones_are_refused() {
        let ok: L = ron::from_str(
            r#"([1, -2.5, "fused", 'c', true, None, Some(16.27), [0.5, 1], {"a": 3}])"#,
        )
        .expect("finite values");
        assert_eq!(
            serde_json::Value::Array(ok.0),
            serde_json::json!([1, -2.5, "fused", "c", true, null, 16.27, [0.5, 1], {"a": 3}])
        );
        for bad in [
            "([NaN])",
            "([1.0, inf])",
            "([Some(NaN)])",
            "([[0.5, -inf]])",
        ] {
            let e = ron::from_str::<L>(bad)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains("is not a finite number"), "{bad}: {e}");
        }
    }
}
