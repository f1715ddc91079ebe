//! Strict shapes: serde reads a struct from an array by position, so `rates = [1000, 2000]`
//! would silently mean `control_hz = 1000, physics_hz = 2000`. Comparing the parsed TOML with
//! the re-serialized scenario finds every place where the file wrote an array and the schema
//! has a table, whatever the section.

use toml::Value;

use crate::check::{Checked, Invalid};

fn join(key: &str, sub: &str) -> String {
    if key.is_empty() {
        sub.to_string()
    } else {
        format!("{key}.{sub}")
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Finds the first key where `input` (the file, after overrides) holds an array and `typed`
/// (the same data read into the schema and serialized back) a table. Keys absent from `typed`
/// (skipped or defaulted fields) are not compared.
pub fn same_shape(input: &Value, typed: &Value, key: &str) -> Checked {
    match (input, typed) {
        (Value::Table(a), Value::Table(b)) => a
            .iter()
            .filter_map(|(k, v)| b.get(k).map(|w| (k, v, w)))
            .try_for_each(|(k, v, w)| same_shape(v, w, &join(key, k))),
        (Value::Array(a), Value::Array(b)) => a
            .iter()
            .zip(b)
            .enumerate()
            .try_for_each(|(i, (v, w))| same_shape(v, w, &format!("{key}[{i}]"))),
        (Value::Array(_), Value::Table(_)) => Err(Invalid::new(
            if key.is_empty() { "(top level)" } else { key },
            format!(
                "expected a table (`{{ key = value, ... }}` or a [section]), got {}",
                kind(input)
            ),
        )),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(text: &str) -> Value {
        Value::Table(toml::from_str(text).unwrap())
    }

    #[test]
    fn an_array_where_a_table_belongs_is_named() {
        let typed = v("[rates]\ncontrol_hz = 1000.0\nphysics_hz = 2000.0\n[[w]]\na = { b = 1 }\n");
        assert!(same_shape(&typed, &typed, "").is_ok());
        let e = same_shape(&v("rates = [1000, 2000]"), &typed, "").unwrap_err();
        assert_eq!(e.key, "rates");
        assert!(e.reason.contains("expected a table"), "{e}");
        let e = same_shape(&v("[[w]]\na = [1]"), &typed, "").unwrap_err();
        assert_eq!(e.key, "w[0].a");
        // Keys the schema does not serialize are not compared.
        assert!(same_shape(&v("other = [1]"), &typed, "").is_ok());
    }
}
