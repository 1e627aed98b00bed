//! Reading submissions: JSON or TOML text into a [`serde_json::Value`], rejecting non-finite
//! numbers and naming the field where the text is malformed.
//!
//! JSON has no NaN or infinity, so a client that sends `NaN`, `Infinity` or `1e999` gets a
//! syntax error from the parser; we locate the error and report the path of the value it
//! sits in (`grid.v0[2]`), not a bare line and column. TOML has `nan` and `inf` literals;
//! they are rejected with their path while converting.
use serde_json::{Map, Value};

use crate::model::FieldError;

/// The start of the message of a number that is not finite.
pub const NON_FINITE: &str = "not a finite number";

/// Whether a parse error is a non-finite number (a bad value, not malformed text).
pub fn is_non_finite(e: &FieldError) -> bool {
    e.message.starts_with(NON_FINITE)
}

/// A JSON value read with every object's keys checked for duplicates (serde_json's own
/// `Value` keeps the last of two equal keys silently).
struct Strict(Value);

impl<'de> serde::Deserialize<'de> for Strict {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Strict, D::Error> {
        d.deserialize_any(StrictVisitor).map(Strict)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom(NON_FINITE))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        while let Some(Strict(v)) = seq.next_element()? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(k) = map.next_key::<String>()? {
            if out.contains_key(&k) {
                return Err(serde::de::Error::custom(format!("duplicate key {k:?}")));
            }
            let Strict(v) = map.next_value()?;
            out.insert(k, v);
        }
        Ok(Value::Object(out))
    }
}

/// Parses JSON text. Errors name the field at the failure (`""` for the top level); a key
/// given twice in one object is an error naming it.
pub fn parse_json(text: &str) -> Result<Value, FieldError> {
    serde_json::from_str::<Strict>(text).map(|s| s.0).map_err(|e| {
        if let Some(dup) = e.to_string().strip_prefix("duplicate key ") {
            let key = dup.split(" at line").next().unwrap_or(dup).to_owned();
            let offset = offset_of(text, e.line(), e.column());
            let mut path = json_path_at(text, offset.saturating_sub(1));
            let name: String = serde_json::from_str(&key).unwrap_or_else(|_| key.clone());
            // The scan stops inside the second occurrence's value or at the key itself.
            if !(path == name || path.ends_with(&format!(".{name}"))) {
                path = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                };
            }
            return FieldError::new(path, format!("duplicate key {key}: each key may appear once"));
        }
        let offset = offset_of(text, e.line(), e.column());
        // `offset` is one past the offending character; scan the text before it.
        let path = json_path_at(text, offset.saturating_sub(1));
        let rest = text.get(offset.saturating_sub(1)..).unwrap_or("");
        let rest = rest.trim_start_matches([':', ',', '[', ' ', '\n', '\t', '\r']);
        let non_finite = ["NaN", "nan", "Infinity", "-Infinity", "inf", "-inf", "+inf"]
            .iter()
            .any(|w| rest.starts_with(w));
        let message =
            if non_finite || e.to_string().contains("number out of range") || e.to_string().starts_with(NON_FINITE) {
                format!("{NON_FINITE} (NaN, infinities and numbers beyond 1.8e308 are rejected)")
            } else {
                format!("malformed JSON: {e}")
            };
        FieldError::new(path, message)
    })
}

/// Parses TOML text into JSON values; `nan` and `inf` are rejected with their path.
pub fn parse_toml(text: &str) -> Result<Value, FieldError> {
    let value: toml::Value =
        toml::from_str(text).map_err(|e| FieldError::new("", format!("malformed TOML: {}", e.message())))?;
    toml_to_json(value, "")
}

fn toml_to_json(v: toml::Value, path: &str) -> Result<Value, FieldError> {
    Ok(match v {
        toml::Value::String(s) => Value::String(s),
        toml::Value::Integer(i) => Value::from(i),
        toml::Value::Float(f) => match serde_json::Number::from_f64(f) {
            Some(n) => Value::Number(n),
            None => {
                return Err(FieldError::new(
                    path,
                    format!("{NON_FINITE} (nan and inf are rejected)"),
                ));
            }
        },
        toml::Value::Boolean(b) => Value::Bool(b),
        toml::Value::Datetime(d) => Value::String(d.to_string()),
        toml::Value::Array(a) => Value::Array(
            a.into_iter()
                .enumerate()
                .map(|(i, x)| toml_to_json(x, &format!("{path}[{i}]")))
                .collect::<Result<_, _>>()?,
        ),
        toml::Value::Table(t) => {
            let mut m = Map::new();
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                m.insert(k, toml_to_json(x, &p)?);
            }
            Value::Object(m)
        }
    })
}

/// Byte offset of a 1-based line and column (serde_json's convention: the column of the
/// character where the error was detected).
fn offset_of(text: &str, line: usize, column: usize) -> usize {
    let mut offset = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (offset + column).min(text.len());
        }
        offset += l.len();
    }
    text.len()
}

enum Frame {
    Object { key: Option<String>, expect_key: bool },
    Array { index: usize },
}

/// The dotted path (`grid.v0[2]`) of the value being read at byte `offset` of a JSON text,
/// found by a tolerant scan of the text before it.
pub fn json_path_at(text: &str, offset: usize) -> String {
    let bytes = text.as_bytes();
    let end = offset.min(bytes.len());
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < end {
        match bytes[i] {
            b'{' => stack.push(Frame::Object {
                key: None,
                expect_key: true,
            }),
            b'[' => stack.push(Frame::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Array { index }) => *index += 1,
                Some(Frame::Object { key, expect_key }) => {
                    *key = None;
                    *expect_key = true;
                }
                None => {}
            },
            b':' => {
                if let Some(Frame::Object { expect_key, .. }) = stack.last_mut() {
                    *expect_key = false;
                }
            }
            b'"' => {
                let start = i + 1;
                let mut j = start;
                while j < bytes.len() && bytes[j] != b'"' {
                    j += if bytes[j] == b'\\' { 2 } else { 1 };
                }
                let s = text.get(start..j.min(bytes.len())).unwrap_or("");
                if let Some(Frame::Object { key, expect_key: true }) = stack.last_mut() {
                    *key = Some(serde_json::from_str::<String>(&format!("\"{s}\"")).unwrap_or_else(|_| s.to_owned()));
                }
                i = j;
            }
            _ => {}
        }
        i += 1;
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object { key: Some(k), .. } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None, .. } => {}
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_and_overflow_are_named_by_path() {
        let e = parse_json(r#"{"name": "x", "grid": {"v0": [10.0, NaN], "beta": [20]}}"#).unwrap_err();
        assert_eq!(e.field, "grid.v0[1]");
        assert!(e.message.contains("finite"), "{}", e.message);
        let e = parse_json("{\"cases\": [{\"v0\": 1, \"beta\": 1e999}]}").unwrap_err();
        assert_eq!(e.field, "cases[0].beta");
        assert!(e.message.contains("finite"), "{}", e.message);
        let e = parse_json("{\"name\": \"x\", \"scenario\": {\"model\": }}").unwrap_err();
        assert_eq!(e.field, "scenario.model");
    }

    #[test]
    fn duplicate_keys_are_named() {
        let e = parse_json(r#"{"name": "a", "grid": {"v0": [1], "beta": [2]}, "name": "b"}"#).unwrap_err();
        assert_eq!(e.field, "name", "{e}");
        assert!(e.message.contains("duplicate key"), "{e}");
        let e = parse_json(r#"{"name": "a", "grid": {"v0": [1], "v0": [2]}}"#).unwrap_err();
        assert_eq!(e.field, "grid.v0", "{e}");
        assert!(!is_non_finite(&e));
        assert!(is_non_finite(&parse_json(r#"{"v": NaN}"#).unwrap_err()));
        assert_eq!(parse_json(r#"{"a": [1, 2.5, "x", null, true]}"#).unwrap()["a"][1], 2.5);
    }

    #[test]
    fn toml_nan_is_named() {
        let e = parse_toml("name = 'x'\n[grid]\nv0 = [1.0, nan]\n").unwrap_err();
        assert_eq!(e.field, "grid.v0[1]");
        let v = parse_toml("name = 'x'\n[grid]\nv0 = [1.0, 2]\n").unwrap();
        assert_eq!(v["grid"]["v0"][1], Value::from(2));
    }
}
