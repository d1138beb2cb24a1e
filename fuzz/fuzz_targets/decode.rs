//! Arbitrary bytes into the wire-protocol decoder.
//!
//! Two views of each input, both must never panic:
//!
//! 1. **As a line**: the first byte picks a chunk size, the rest is pushed in
//!    chunks of that size (frames split across pushes). The decoder never
//!    holds more than one frame's bytes, its counters add up, and every frame
//!    it accepts re-encodes to bytes that decode to the same frame.
//! 2. **As a frame's content** (version, kind, body) with the *correct*
//!    CRC-32C appended and COBS applied: random bytes almost never pass a CRC,
//!    so this is what drives the fuzzer into the field parser. Any frame it
//!    accepts must re-encode to exactly these bytes (the layout is canonical).
#![no_main]

use exoglove_protocol::{Decoder, MAX_COBS_LEN, crc32c, encode};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&first, bytes)) = data.split_first() else {
        return;
    };

    // 1. The bytes as they might arrive on the line.
    let chunk = usize::from(first).max(1);
    let mut dec = Decoder::new();
    let mut frames = Vec::new();
    let mut errors = 0u64;
    for c in bytes.chunks(chunk) {
        for event in dec.push(c) {
            match event {
                Ok(f) => frames.push(f),
                Err(_) => errors += 1,
            }
        }
        assert!(dec.pending_len() <= MAX_COBS_LEN);
    }
    let s = dec.stats();
    assert_eq!(s.bytes_in, bytes.len() as u64);
    assert!(s.bytes_skipped <= s.bytes_in);
    assert_eq!(s.frames_ok, frames.len() as u64);
    assert_eq!(s.frames_corrupt + s.frames_rejected, errors);
    for f in frames {
        let mut again = Vec::new();
        encode(&f, &mut again);
        let back: Vec<_> = Decoder::new().push(&again).collect();
        assert_eq!(back, vec![Ok(f)]);
    }

    // 2. The bytes as an intact frame: force version 1 when the first byte is
    // even, so most inputs reach the body parser.
    let mut raw = bytes.to_vec();
    if first % 2 == 0 {
        if let Some(v) = raw.first_mut() {
            *v = exoglove_protocol::PROTOCOL_VERSION;
        }
    }
    raw.extend(crc32c(&raw).to_le_bytes());
    let mut line = vec![0u8; cobs::max_encoding_length(raw.len()) + 2];
    let n = cobs::encode(&raw, &mut line[1..]);
    line.truncate(n + 2);
    let n_last = line.len() - 1;
    line[n_last] = 0;
    let events: Vec<_> = Decoder::new().push(&line).collect();
    assert!(events.len() <= 1);
    if let Some(Ok(f)) = events.into_iter().next() {
        let mut again = Vec::new();
        encode(&f, &mut again);
        assert_eq!(again, line, "decoded {f:?} does not re-encode to its bytes");
    }
});
