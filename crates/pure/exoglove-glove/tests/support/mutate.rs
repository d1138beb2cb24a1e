//! Structured mutations of a valid decoder input, shared by the decoders'
//! never-panic property tests (`exoglove-glove/tests/description_decoder.rs`,
//! `exoglove-live/tests/profile_decoder.rs`,
//! `exoglove-publish/tests/decoders_never_panic.rs`,
//! `exoglove-force/tests/scene_decoder.rs`, each includes this file
//! with `#[path]`).
//!
//! Random bytes almost never get past a decoder's first syntax check; these
//! mutations start from an input the decoder accepts and break it the way
//! hand edits, broken writers and cut-short files do, so the tests reach the
//! checks behind the syntax. Format-agnostic: they see the input as bytes,
//! lines, number tokens and word tokens (keys, names, the parts of
//! `finger.joint`), which covers the TOML, JSON and CSV decoders alike.
//!
//! Hand-written: the fuzz targets (`fuzz/`) do this by coverage guidance,
//! which needs cargo-fuzz; no crate offers format-agnostic structured
//! mutation for proptest.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::sample::Index;

/// `default` cases, or `$EXOGLOVE_DECODER_CASES` when set: the tests run
/// in CI every time and stay small; for a longer hunt,
/// `EXOGLOVE_DECODER_CASES=20000 cargo test -p ... --test ...`.
pub fn config(default: u32) -> ProptestConfig {
    let cases = std::env::var("EXOGLOVE_DECODER_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(cases)
}

/// What a number is replaced by: non-finite values in the spellings the
/// parsers know, overflowing and huge ones, the integer types' edges,
/// negatives and zeros, subnormals, and things that are not numbers.
pub const NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "-NaN",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "1e309",
    "-1e309",
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e300",
    "1e-300",
    "5e-324",
    "0",
    "-0",
    "0.0",
    "-0.0",
    "-1",
    "-1.5",
    "1",
    "2",
    "16",
    "17",
    "24",
    "25",
    "54.74",
    "89.9",
    "90",
    "180",
    "255",
    "256",
    "65535",
    "65536",
    "2147483647",
    "2147483648",
    "4294967295",
    "4294967296",
    "9007199254740993",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775808",
    "-9223372036854775809",
    "18446744073709551615",
    "18446744073709551616",
    "340282366920938463463374607431768211456",
    "1e",
    "1.2.3",
    "0x10",
    "1_000",
    "+5",
    ".5",
    "5.",
    "",
    "null",
    "true",
    "\"1\"",
    "[]",
    "{}",
];

/// How a word (key, name) is renamed.
#[derive(Debug, Clone)]
pub enum Rename {
    /// To another word of the same text (a duplicated key, a joint's name
    /// given to another joint).
    Other(Index),
    /// A character appended.
    Append(char),
    /// The last character dropped.
    DropLast,
    /// First letter upper-cased.
    Upper,
    /// Removed.
    Empty,
}

/// One structured change to an input.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// XOR one byte with a non-zero mask.
    FlipByte(Index, u8),
    /// Delete up to `usize` bytes from a position.
    DeleteBytes(Index, usize),
    /// Insert bytes at a position.
    InsertBytes(Index, Vec<u8>),
    /// Cut the input at a position (a write cut short).
    Truncate(Index),
    /// Repeat a line.
    DuplicateLine(Index),
    /// Remove a line.
    DeleteLine(Index),
    /// Exchange two lines.
    SwapLines(Index, Index),
    /// Replace one number token by one of [`NUMBERS`].
    ReplaceNumber(Index, Index),
    /// Rename one occurrence of a word.
    RenameOne(Index, Rename),
    /// Rename every occurrence of a word.
    RenameAll(Index, Rename),
}

fn rename() -> impl Strategy<Value = Rename> {
    prop_oneof![
        3 => any::<Index>().prop_map(Rename::Other),
        1 => prop::sample::select(vec!['x', '_', '.', ' ', '"', ',', '=', '\n', 'é'])
            .prop_map(Rename::Append),
        1 => Just(Rename::DropLast),
        1 => Just(Rename::Upper),
        1 => Just(Rename::Empty),
    ]
}

/// One mutation, weighted towards the structured ones.
pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => (any::<Index>(), 1u8..=255).prop_map(|(i, m)| Mutation::FlipByte(i, m)),
        1 => (any::<Index>(), 1usize..16).prop_map(|(i, n)| Mutation::DeleteBytes(i, n)),
        1 => (
            any::<Index>(),
            prop::collection::vec(
                prop_oneof![
                    Just(b'\n'), Just(b','), Just(b'"'), Just(b'{'), Just(b'}'), Just(b'['),
                    Just(b']'), Just(b'='), Just(b'.'), Just(b'-'), Just(b'\\'), Just(0xff),
                    any::<u8>()
                ],
                1..4
            )
        )
            .prop_map(|(i, b)| Mutation::InsertBytes(i, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        2 => any::<Index>().prop_map(Mutation::DuplicateLine),
        2 => any::<Index>().prop_map(Mutation::DeleteLine),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        6 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::ReplaceNumber(a, b)),
        2 => (any::<Index>(), rename()).prop_map(|(i, r)| Mutation::RenameOne(i, r)),
        2 => (any::<Index>(), rename()).prop_map(|(i, r)| Mutation::RenameAll(i, r)),
    ]
}

/// One to three mutations, applied in order.
pub fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 1..=3)
}

/// `input` with `muts` applied in order.
pub fn apply_all(input: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = input.to_vec();
    for m in muts {
        b = apply(&b, m);
    }
    b
}

fn is_word_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_word(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// A token's byte range, `start..end`.
type Span = (usize, usize);

/// Byte ranges of the number tokens and of the word tokens of `b`. A number
/// starts with a digit (or a sign before one) not inside a word (`h1`,
/// `force0_n` are words); a word is `[A-Za-z_][A-Za-z0-9_]*` (so
/// `index.pip.theta_rad` is three words).
fn tokens(b: &[u8]) -> (Vec<Span>, Vec<Span>) {
    let (mut numbers, mut words) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let signed = (c == b'-' || c == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit);
        if c.is_ascii_digit() || signed {
            let start = i;
            i += 1;
            while i < b.len() {
                let d = b[i];
                let exp_sign = (d == b'-' || d == b'+') && matches!(b[i - 1], b'e' | b'E');
                if d.is_ascii_digit() || d == b'.' || d == b'e' || d == b'E' || exp_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            numbers.push((start, i));
        } else if is_word_start(c) {
            let start = i;
            while i < b.len() && is_word(b[i]) {
                i += 1;
            }
            words.push((start, i));
        } else {
            i += 1;
        }
    }
    (numbers, words)
}

/// Lines with their terminators, so that joining them gives the input back.
fn lines(b: &[u8]) -> Vec<&[u8]> {
    b.split_inclusive(|&c| c == b'\n').collect()
}

fn renamed(b: &[u8], words: &[Span], word: &[u8], how: &Rename) -> Vec<u8> {
    match how {
        Rename::Other(i) => {
            let (s, e) = words[i.index(words.len())];
            b[s..e].to_vec()
        }
        Rename::Append(c) => {
            let mut w = word.to_vec();
            let mut buf = [0u8; 4];
            w.extend(c.encode_utf8(&mut buf).as_bytes());
            w
        }
        Rename::DropLast => word[..word.len().saturating_sub(1)].to_vec(),
        Rename::Upper => {
            let mut w = word.to_vec();
            if let Some(c) = w.first_mut() {
                *c = c.to_ascii_uppercase();
            }
            w
        }
        Rename::Empty => Vec::new(),
    }
}

/// `b` with one mutation applied (unchanged when it has nothing to act on,
/// e.g. no number to replace).
pub fn apply(b: &[u8], m: &Mutation) -> Vec<u8> {
    let mut out = b.to_vec();
    match m {
        Mutation::FlipByte(at, mask) => {
            if !out.is_empty() {
                let i = at.index(out.len());
                out[i] ^= mask;
            }
        }
        Mutation::DeleteBytes(at, n) => {
            if !out.is_empty() {
                let i = at.index(out.len());
                let end = (i + n).min(out.len());
                out.drain(i..end);
            }
        }
        Mutation::InsertBytes(at, bytes) => {
            let i = at.index(out.len() + 1);
            out.splice(i..i, bytes.iter().copied());
        }
        Mutation::Truncate(at) => {
            out.truncate(at.index(out.len() + 1));
        }
        Mutation::DuplicateLine(at) => {
            let ls = lines(b);
            if !ls.is_empty() {
                let i = at.index(ls.len());
                let mut line = ls[i].to_vec();
                if !line.ends_with(b"\n") {
                    line.push(b'\n');
                }
                out = ls[..i].concat();
                out.extend(&line);
                out.extend(ls[i..].concat());
            }
        }
        Mutation::DeleteLine(at) => {
            let mut ls = lines(b);
            if !ls.is_empty() {
                ls.remove(at.index(ls.len()));
                out = ls.concat();
            }
        }
        Mutation::SwapLines(x, y) => {
            let mut ls = lines(b);
            if !ls.is_empty() {
                let (i, j) = (x.index(ls.len()), y.index(ls.len()));
                ls.swap(i, j);
                out = ls.concat();
            }
        }
        Mutation::ReplaceNumber(which, with) => {
            let (numbers, _) = tokens(b);
            if !numbers.is_empty() {
                let (s, e) = numbers[which.index(numbers.len())];
                let new = NUMBERS[with.index(NUMBERS.len())].as_bytes();
                out.splice(s..e, new.iter().copied());
            }
        }
        Mutation::RenameOne(which, how) => {
            let (_, words) = tokens(b);
            if !words.is_empty() {
                let (s, e) = words[which.index(words.len())];
                let new = renamed(b, &words, &b[s..e], how);
                out.splice(s..e, new);
            }
        }
        Mutation::RenameAll(which, how) => {
            let (_, words) = tokens(b);
            if !words.is_empty() {
                out = rename_all(b, &words, which.index(words.len()), how);
            }
        }
    }
    out
}

/// `b` with every occurrence of its `i`-th word renamed.
fn rename_all(b: &[u8], words: &[Span], i: usize, how: &Rename) -> Vec<u8> {
    let (s, e) = words[i];
    let word = &b[s..e];
    let new = renamed(b, words, word, how);
    let mut out = Vec::with_capacity(b.len());
    let mut last = 0;
    for &(ws, we) in words {
        if &b[ws..we] == word {
            out.extend(&b[last..ws]);
            out.extend(&new);
            last = we;
        }
    }
    out.extend(&b[last..]);
    out
}

/// Every prefix of `b`, shortest first (a file cut at every length).
pub fn prefixes(b: &[u8]) -> impl Iterator<Item = &[u8]> {
    (0..=b.len()).map(move |n| &b[..n])
}

/// Self-check of the mutator, run by each including test file.
pub fn self_check() {
    let text = b"a_mm = 1.5e-3\nname = \"index.pip\"\nh1 = -2\n";
    let (numbers, words) = tokens(text);
    let nums: Vec<&[u8]> = numbers.iter().map(|&(s, e)| &text[s..e]).collect();
    assert_eq!(nums, [&b"1.5e-3"[..], b"-2"]);
    let ws: Vec<&[u8]> = words.iter().map(|&(s, e)| &text[s..e]).collect();
    assert_eq!(ws, [&b"a_mm"[..], b"name", b"index", b"pip", b"h1"]);
    let csv = b"index.pip,index.mp,thumb.dip";
    let (_, words) = tokens(csv);
    assert_eq!(
        rename_all(csv, &words, 0, &Rename::Empty),
        b".pip,.mp,thumb.dip"
    );
    assert_eq!(
        rename_all(csv, &words, 4, &Rename::Upper),
        b"index.pip,index.mp,Thumb.dip"
    );
    assert_eq!(lines(text).concat(), text);
}
