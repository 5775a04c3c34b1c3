//! Canonical JSON (spec §9): object keys sorted by their UTF-8 bytes, no whitespace.
//!
//! Written by hand rather than relying on `serde_json::Map` being a `BTreeMap`: another crate in a
//! build may enable serde_json's `preserve_order` feature, which would silently change the order.

use serde_json::Value;

/// `value` as canonical JSON text.
pub(crate) fn canonical_json(value: &Value) -> String {
    let mut out = String::new();
    write_value(value, &mut out);
    out
}

fn write_value(value: &Value, out: &mut String) {
    match value {
        Value::Null | Value::Bool(_) | Value::Number(_) | Value::String(_) => {
            out.push_str(&value.to_string());
        }
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_value(item, out);
            }
            out.push(']');
        }
        Value::Object(map) => {
            let mut entries: Vec<(&String, &Value)> = map.iter().collect();
            entries.sort_by(|a, b| a.0.as_bytes().cmp(b.0.as_bytes()));
            out.push('{');
            for (i, (key, item)) in entries.into_iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&Value::String(key.clone()).to_string());
                out.push(':');
                write_value(item, out);
            }
            out.push('}');
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_sorted_at_every_depth_and_whitespace_dropped() {
        let v: Value = serde_json::from_str(
            r#"{ "b": [ {"z": 1, "a": 2.5} ], "a": "x\"y", "B": null, "é": true }"#,
        )
        .unwrap();
        assert_eq!(
            canonical_json(&v),
            r#"{"B":null,"a":"x\"y","b":[{"a":2.5,"z":1}],"é":true}"#
        );
    }

    #[test]
    fn integers_and_floats_stay_distinct() {
        let a: Value = serde_json::from_str(r#"{"tol": 5}"#).unwrap();
        let b: Value = serde_json::from_str(r#"{"tol": 5.0}"#).unwrap();
        assert_ne!(canonical_json(&a), canonical_json(&b));
        assert_eq!(canonical_json(&b), r#"{"tol":5.0}"#);
    }
}
