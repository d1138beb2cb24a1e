//! Any text fed to the glove-description parser gives a description or an
//! error, never a panic; a description it accepts builds a hand model, and
//! every muscle it accepts is one that can pull (finite, positive sizes and
//! limits, contraction below the largest).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data)
        && let Ok(desc) = exoglove_glove::GloveDescription::from_toml_str(text)
    {
        let hand = exoglove_glove::HandModel::nominal(&desc).expect("validated description builds");
        let counts = vec![2048u32; desc.angle_channels()];
        let mut out = Vec::new();
        hand.evaluate(&counts, &mut out).expect("enough channels");
        for j in &desc.joints {
            let m = j.muscle;
            m.validate("fuzz").expect("an accepted muscle validates");
            assert!(m.operating_contraction < m.max_contraction());
        }
    }
});
