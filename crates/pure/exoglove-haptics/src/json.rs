//! JSON parsing that refuses a repeated key.
//!
//! `serde_json` keeps the last of two equal keys (`{"force_n":3,"force_n":14}`
//! is 14 N), so a message could say one thing to a reader who looks at the
//! first key and another to the glove. [`parse_unique`] parses into the same
//! [`Value`] but fails on a key repeated in any object, at any depth, naming
//! the key and where it is. The work is one pass over the text; the nesting
//! is bounded by [`MAX_DEPTH`] (below `serde_json`'s own limit of 128).

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};
use std::fmt;

/// Deepest nesting of arrays and objects [`parse_unique`] accepts.
pub const MAX_DEPTH: usize = 64;

/// Why [`parse_unique`] failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JsonError {
    /// A key appears twice in one object.
    #[error("duplicate key `{key}` in {at} (line {line}, column {column})")]
    DuplicateKey {
        /// The key (at most 40 characters of it, control characters replaced).
        key: String,
        /// Where: `the top-level object` or the path of the object, `object` or `a[2].b`.
        at: String,
        /// Line just after the repeated key, 1-based.
        line: usize,
        /// Column just after the repeated key, 1-based.
        column: usize,
    },
    /// Nested deeper than [`MAX_DEPTH`].
    #[error("nested deeper than {max} arrays and objects (line {line}, column {column})")]
    TooDeep {
        /// [`MAX_DEPTH`].
        max: usize,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        column: usize,
    },
    /// Not JSON at all (the parser's own words).
    #[error("{0}")]
    Syntax(String),
}

impl JsonError {
    /// The repeated key, for a [`JsonError::DuplicateKey`].
    pub fn duplicate_key(&self) -> Option<&str> {
        match self {
            JsonError::DuplicateKey { key, .. } => Some(key),
            _ => None,
        }
    }
}

/// Parses `bytes` as one JSON value, refusing a key repeated in any object.
pub fn parse_unique(bytes: &[u8]) -> Result<Value, JsonError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let v = Unique {
        depth: 0,
        path: &Path::Root,
    }
    .deserialize(&mut de)
    .map_err(|e| classify(&e))?;
    de.end().map_err(|e| classify(&e))?;
    Ok(v)
}

/// Parses `text` as one JSON value, refusing a key repeated in any object.
pub fn parse_unique_str(text: &str) -> Result<Value, JsonError> {
    parse_unique(text.as_bytes())
}

// The visitor reports its own failures through `serde_json::Error::custom`
// (the only way out of a `Deserialize`); the message is tagged so that
// `classify` can turn it back into a structured error with its position.
const DUP: &str = "\u{1}dup\u{1}";
const DEEP: &str = "\u{1}deep\u{1}";

fn classify(e: &serde_json::Error) -> JsonError {
    let text = e.to_string();
    let (line, column) = (e.line(), e.column());
    if let Some(rest) = text.strip_prefix(DUP)
        && let Some((key, rest)) = rest.split_once(DUP)
    {
        // serde_json appends " at line L column C" to a custom message.
        let at = rest
            .rsplit_once(" at line ")
            .map_or(rest, |(at, _)| at)
            .to_owned();
        return JsonError::DuplicateKey {
            key: key.to_owned(),
            at,
            line,
            column,
        };
    }
    if text.starts_with(DEEP) {
        return JsonError::TooDeep {
            max: MAX_DEPTH,
            line,
            column,
        };
    }
    JsonError::Syntax(text)
}

/// Where an object is, for the message (a linked list up to the root, so
/// that no path is built unless a key repeats).
enum Path<'a> {
    Root,
    Key(&'a Path<'a>, &'a str),
    Index(&'a Path<'a>, usize),
}

impl fmt::Display for Path<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Path::Root => Ok(()),
            Path::Key(Path::Root, k) => write!(f, "{}", crate::command::clip(k)),
            Path::Key(p, k) => write!(f, "{p}.{}", crate::command::clip(k)),
            Path::Index(p, i) => write!(f, "{p}[{i}]"),
        }
    }
}

struct Unique<'a> {
    depth: usize,
    path: &'a Path<'a>,
}

impl<'de> DeserializeSeed<'de> for Unique<'_> {
    type Value = Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Unique<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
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

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        // serde_json yields only finite numbers; `from_f64` says so again.
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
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

    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        self.deserialize(d)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        if self.depth >= MAX_DEPTH {
            return Err(de::Error::custom(DEEP));
        }
        let mut out = Vec::new();
        while let Some(v) = seq.next_element_seed(Unique {
            depth: self.depth + 1,
            path: &Path::Index(self.path, out.len()),
        })? {
            out.push(v);
        }
        Ok(Value::Array(out))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        if self.depth >= MAX_DEPTH {
            return Err(de::Error::custom(DEEP));
        }
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                let at = match self.path {
                    Path::Root => "the top-level object".to_owned(),
                    p => format!("`{p}`"),
                };
                return Err(de::Error::custom(format!(
                    "{DUP}{}{DUP}{at}",
                    crate::command::clip(&key)
                )));
            }
            let v = map.next_value_seed(Unique {
                depth: self.depth + 1,
                path: &Path::Key(self.path, &key),
            })?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_key_is_refused_naming_it_and_where() {
        let e = parse_unique(br#"{"force_n":3,"force_n":14}"#).unwrap_err();
        assert_eq!(e.duplicate_key(), Some("force_n"));
        let JsonError::DuplicateKey { at, line, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(at, "the top-level object");
        assert_eq!(*line, 1);
        assert!(e.to_string().contains("`force_n`"), "{e}");
        let e = parse_unique(br#"{"op":"scene_add","object":{"a":[{"name":"x","name":"y"}]}}"#)
            .unwrap_err();
        assert_eq!(e.duplicate_key(), Some("name"));
        assert!(e.to_string().contains("`object.a[0]`"), "{e}");
    }

    #[test]
    fn equal_keys_in_different_objects_are_fine() {
        let v = parse_unique(br#"{"a":{"k":1},"b":{"k":2},"k":[{"k":3},{"k":4}]}"#).unwrap();
        assert_eq!(v["k"][1]["k"], 4);
        let same: Value = serde_json::from_str(r#"{"x":[1,2.5,-3,null,true,"s"]}"#).unwrap();
        assert_eq!(
            parse_unique(br#"{"x":[1,2.5,-3,null,true,"s"]}"#).unwrap(),
            same
        );
    }

    #[test]
    fn an_escaped_spelling_of_the_same_key_is_a_repeat() {
        let e = parse_unique(br#"{"force_n":3,"force\u005fn":14}"#).unwrap_err();
        assert_eq!(e.duplicate_key(), Some("force_n"));
    }

    #[test]
    fn nesting_is_bounded_and_syntax_errors_keep_their_words() {
        let deep = "[".repeat(MAX_DEPTH + 1) + &"]".repeat(MAX_DEPTH + 1);
        assert!(matches!(
            parse_unique(deep.as_bytes()),
            Err(JsonError::TooDeep { .. })
        ));
        let ok = "[".repeat(MAX_DEPTH) + &"]".repeat(MAX_DEPTH);
        assert!(parse_unique(ok.as_bytes()).is_ok());
        let e = parse_unique(b"{\"a\":").unwrap_err();
        assert!(matches!(e, JsonError::Syntax(_)), "{e:?}");
        assert!(parse_unique(b"{} {}").is_err(), "trailing text");
    }
}
