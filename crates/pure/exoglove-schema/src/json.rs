//! Checks of JSON text that a typed parse does not make.
//!
//! [`reject_duplicate_keys`]: serde_json, like most JSON parsers, keeps the
//! last of two members with the same name (`{"for_s":0,"for_s":30}` reads
//! as `for_s` 30), so a request that one reader takes one way can mean
//! another to the next. Every decoder of outside JSON (the dashboard's
//! requests, haptics commands, profiles) refuses such a document with this
//! check before parsing it into its types.

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt::{self, Write};

/// Deepest nesting of arrays and objects the check walks: as deep as
/// serde_json's own recursion limit lets it read, so a document the check
/// cannot walk is one the caller's serde_json parse refuses too.
pub const MAX_DEPTH: usize = 127;

/// An object of the document names the same key twice.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("duplicate key {key:?}{}", in_path(path))]
pub struct DuplicateKey {
    /// The repeated key, unescaped (`"\u0061"` is `a`).
    pub key: String,
    /// Where the object holding it is, as a JSON Pointer (RFC 6901):
    /// empty for the top-level value, `/joints/index.pip/0` for the first
    /// element of the array at `joints` -> `index.pip`.
    pub path: String,
}

fn in_path(path: &str) -> String {
    if path.is_empty() {
        String::new()
    } else {
        format!(" in the object at {path}")
    }
}

/// `Err` naming the first key an object of `text` repeats (at any depth:
/// two members whose names unescape to the same string), `Ok` otherwise.
///
/// Only keys are checked: text that is not one JSON document (a syntax
/// error, nesting deeper than [`MAX_DEPTH`]) passes, for the caller's own
/// parse to refuse with its message; a repeated key found before such an
/// error is still reported. Work is linear in the text, memory is the
/// keys of the objects open at once.
pub fn reject_duplicate_keys(text: &str) -> Result<(), DuplicateKey> {
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let seed = Walk {
        at: &Segment::Root,
        depth: 0,
        found: &found,
    };
    // A parse error, ours (a duplicate, stored in `found`) or serde_json's.
    let _ = seed.deserialize(&mut de).and_then(|()| de.end());
    match found.into_inner() {
        Some(dup) => Err(dup),
        None => Ok(()),
    }
}

/// The place of a value in the document, as a list linked through the
/// walk's stack frames (nothing is allocated until a duplicate is found).
enum Segment<'a> {
    Root,
    Key(&'a str, &'a Segment<'a>),
    Index(usize, &'a Segment<'a>),
}

impl Segment<'_> {
    /// The JSON Pointer of this place (`~` and `/` escaped as `~0`, `~1`).
    fn pointer(&self) -> String {
        let mut parts = Vec::new();
        let mut at = self;
        loop {
            match at {
                Segment::Root => break,
                Segment::Key(k, up) => {
                    parts.push(k.replace('~', "~0").replace('/', "~1"));
                    at = up;
                }
                Segment::Index(i, up) => {
                    parts.push(i.to_string());
                    at = up;
                }
            }
        }
        let mut out = String::new();
        for p in parts.iter().rev() {
            let _ = write!(out, "/{p}");
        }
        out
    }
}

/// One value of the document, walked at `at`, `depth` arrays and objects in.
#[derive(Clone, Copy)]
struct Walk<'a> {
    at: &'a Segment<'a>,
    depth: usize,
    found: &'a RefCell<Option<DuplicateKey>>,
}

impl Walk<'_> {
    fn nested<E: de::Error>(&self) -> Result<usize, E> {
        if self.depth >= MAX_DEPTH {
            return Err(E::custom(format_args!(
                "nested deeper than {MAX_DEPTH} arrays and objects"
            )));
        }
        Ok(self.depth + 1)
    }
}

impl<'de> DeserializeSeed<'de> for Walk<'_> {
    type Value = ();

    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Walk<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_i128<E: de::Error>(self, _: i128) -> Result<(), E> {
        Ok(())
    }
    fn visit_u128<E: de::Error>(self, _: u128) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        Ok(())
    }
    fn visit_none<E: de::Error>(self) -> Result<(), E> {
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let depth = self.nested()?;
        let mut i = 0usize;
        loop {
            let at = Segment::Index(i, self.at);
            let walk = Walk {
                at: &at,
                depth,
                found: self.found,
            };
            if seq.next_element_seed(walk)?.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let depth = self.nested()?;
        let mut seen: HashSet<String> = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            if seen.contains(&key) {
                let path = self.at.pointer();
                let message = format!("duplicate key {key:?}");
                *self.found.borrow_mut() = Some(DuplicateKey { key, path });
                return Err(de::Error::custom(message));
            }
            {
                let at = Segment::Key(&key, self.at);
                map.next_value_seed(Walk {
                    at: &at,
                    depth,
                    found: self.found,
                })?;
            }
            seen.insert(key);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dup(text: &str) -> DuplicateKey {
        reject_duplicate_keys(text).expect_err(text)
    }

    #[test]
    fn documents_without_a_repeated_key_pass() {
        for ok in [
            "{}",
            "[]",
            "null",
            "3.5",
            r#""for_s""#,
            r#"{"for_s":30}"#,
            r#"{"a":{"a":{"a":1}},"b":[{"a":1},{"a":2}]}"#,
            r#"{"a":1,"A":2,"a ":3}"#,
            r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[34.4]}]}}"#,
            " [1, -2, 3e400, true, false, null, \"x\", {}] ",
        ] {
            assert_eq!(reject_duplicate_keys(ok), Ok(()), "{ok}");
        }
    }

    #[test]
    fn a_repeated_key_is_named_with_the_place_of_its_object() {
        let d = dup(r#"{"for_s":0,"for_s":30}"#);
        assert_eq!(d.key, "for_s");
        assert_eq!(d.path, "");
        assert_eq!(d.to_string(), r#"duplicate key "for_s""#);
        let d = dup(r#"{"joints":{"index.pip":[{"theta_deg":0,"alpha_deg":[1],"theta_deg":5}]}}"#);
        assert_eq!(
            (d.key.as_str(), d.path.as_str()),
            ("theta_deg", "/joints/index.pip/0")
        );
        assert_eq!(
            d.to_string(),
            r#"duplicate key "theta_deg" in the object at /joints/index.pip/0"#
        );
        let d = dup(r#"{"joints":{"index.pip":[],"index.dip":[],"index.pip":[]}}"#);
        assert_eq!((d.key.as_str(), d.path.as_str()), ("index.pip", "/joints"));
        let d = dup(r#"[0,[1,{"a/b~":{"x":1,"x":2}}]]"#);
        assert_eq!((d.key.as_str(), d.path.as_str()), ("x", "/1/1/a~1b~0"));
    }

    #[test]
    fn keys_compare_unescaped() {
        let d = dup(r#"{"a":1,"\u0061":2}"#);
        assert_eq!(d.key, "a");
        assert_eq!(dup(r#"{"\n":1,"\u000a":2}"#).key, "\n");
    }

    #[test]
    fn text_that_is_not_json_is_left_to_the_parser() {
        for not_json in ["", "{", r#"{"a":}"#, "[1,]", "{} {}", "\u{feff}{}", "nul"] {
            assert_eq!(reject_duplicate_keys(not_json), Ok(()), "{not_json:?}");
        }
        // A repeat before the syntax error is still found.
        assert_eq!(dup(r#"{"a":1,"a":2,"#).key, "a");
        // Too deep for serde_json: the parse refuses it, the check does not panic.
        let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        assert_eq!(reject_duplicate_keys(&deep), Ok(()));
        assert!(serde_json::from_str::<serde_json::Value>(&deep).is_err());
        // As deep as serde_json reads, still walked to the bottom; one more
        // is too deep for both.
        let d = MAX_DEPTH - 1;
        let nested = format!(r#"{}{{"k":1,"k":2}}{}"#, "[".repeat(d), "]".repeat(d));
        assert!(serde_json::from_str::<serde_json::Value>(&nested).is_ok());
        assert_eq!(dup(&nested).path, "/0".repeat(d));
        let deeper = format!("[{nested}]");
        assert!(serde_json::from_str::<serde_json::Value>(&deeper).is_err());
        assert_eq!(reject_duplicate_keys(&deeper), Ok(()));
    }

    /// A JSON value whose objects keep their members in order, with
    /// unique keys, so that a repeated one can be put anywhere.
    #[derive(Debug, Clone)]
    enum Doc {
        Leaf(serde_json::Value),
        Array(Vec<Doc>),
        Object(Vec<(String, Doc)>),
    }

    impl Doc {
        fn render(&self, out: &mut String) {
            match self {
                Doc::Leaf(v) => out.push_str(&v.to_string()),
                Doc::Array(items) => {
                    out.push('[');
                    for (i, d) in items.iter().enumerate() {
                        if i > 0 {
                            out.push(',');
                        }
                        d.render(out);
                    }
                    out.push(']');
                }
                Doc::Object(members) => {
                    out.push('{');
                    for (i, (k, d)) in members.iter().enumerate() {
                        if i > 0 {
                            out.push(',');
                        }
                        out.push_str(&serde_json::Value::from(k.as_str()).to_string());
                        out.push(':');
                        d.render(out);
                    }
                    out.push('}');
                }
            }
        }

        fn text(&self) -> String {
            let mut s = String::new();
            self.render(&mut s);
            s
        }

        /// How many objects the document has.
        fn objects(&self) -> usize {
            match self {
                Doc::Leaf(_) => 0,
                Doc::Array(items) => items.iter().map(Doc::objects).sum(),
                Doc::Object(members) => 1 + members.iter().map(|(_, d)| d.objects()).sum::<usize>(),
            }
        }

        /// The members of the `n`th object, in document order.
        fn object_mut(&mut self, n: &mut usize) -> Option<&mut Vec<(String, Doc)>> {
            match self {
                Doc::Leaf(_) => None,
                Doc::Array(items) => items.iter_mut().find_map(|d| d.object_mut(n)),
                Doc::Object(members) => {
                    if *n == 0 {
                        return Some(members);
                    }
                    *n -= 1;
                    members.iter_mut().find_map(|(_, d)| d.object_mut(n))
                }
            }
        }
    }

    fn key() -> impl Strategy<Value = String> {
        prop_oneof!["[a-z]{1,3}", "[a-z.\"\\\\/~\\n\u{e9}\u{1f600}]{0,4}",]
    }

    fn doc() -> impl Strategy<Value = Doc> {
        let leaf = prop_oneof![
            Just(serde_json::Value::Null),
            any::<bool>().prop_map(serde_json::Value::from),
            any::<i64>().prop_map(serde_json::Value::from),
            (-1e6..1e6f64).prop_map(serde_json::Value::from),
            key().prop_map(serde_json::Value::from),
        ]
        .prop_map(Doc::Leaf);
        leaf.prop_recursive(5, 64, 6, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..6).prop_map(Doc::Array),
                prop::collection::vec((key(), inner), 0..6).prop_map(|members| {
                    let mut seen = HashSet::new();
                    Doc::Object(
                        members
                            .into_iter()
                            .filter(|(k, _)| seen.insert(k.clone()))
                            .collect(),
                    )
                }),
            ]
        })
    }

    proptest! {
        #[test]
        fn a_document_without_a_repeated_key_always_passes(d in doc()) {
            let text = d.text();
            prop_assert!(serde_json::from_str::<serde_json::Value>(&text).is_ok(), "{}", text);
            prop_assert_eq!(reject_duplicate_keys(&text), Ok(()), "{}", text);
        }

        #[test]
        fn a_key_repeated_anywhere_always_fails(
            mut d in doc(),
            which in any::<prop::sample::Index>(),
            at in any::<prop::sample::Index>(),
            fresh in key(),
            value in doc(),
        ) {
            if d.objects() == 0 {
                d = Doc::Object(vec![("k".into(), d)]);
            }
            let mut n = which.index(d.objects());
            let members = d.object_mut(&mut n).expect("the nth object exists");
            // Repeat one of its keys, or put a new one in twice.
            let name = if members.is_empty() {
                members.push((fresh.clone(), value.clone()));
                fresh
            } else {
                at.get(members).0.clone()
            };
            let place = at.index(members.len() + 1);
            members.insert(place, (name.clone(), value));
            let text = d.text();
            let err = reject_duplicate_keys(&text);
            prop_assert!(err.is_err(), "{}", text);
            prop_assert_eq!(err.unwrap_err().key, name, "{}", text);
        }
    }
}
