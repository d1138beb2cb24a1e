//! Counter-based noise: every draw is a pure function of (seed, stream,
//! device time or event number, channel), so the same seed gives the same
//! noise whatever order or chunking the samples are produced in (a host that
//! reads late, a runner that emits in bursts). SplitMix64's finaliser
//! (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014) hashes the key; Box-Muller turns two uniforms into a normal.

/// Noise of the angle sensors, keyed by sample time and angle channel.
pub(crate) const ANGLE_STREAM: u64 = 0xA461_E5E5;
/// Placement error of the simulated user, keyed by placement number and joint.
pub(crate) const PLACE_STREAM: u64 = 0x91AC_E000;
/// Angle noise of a braked joint, keyed by sample time and angle channel.
pub(crate) const STOP_STREAM: u64 = 0x5709_0000;
/// Force-sensor noise, keyed by sample time and joint.
pub(crate) const FORCE_STREAM: u64 = 0xF04C_E000;

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit hash of the key.
pub(crate) fn hash(seed: u64, stream: u64, counter: u64, channel: u64) -> u64 {
    mix(mix(mix(seed ^ mix(stream)) ^ counter) ^ channel)
}

/// A uniform number in (0, 1], 53 bits.
fn unit(h: u64) -> f64 {
    ((h >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal draw for the key.
pub(crate) fn normal(seed: u64, stream: u64, counter: u64, channel: u64) -> f64 {
    let h = hash(seed, stream, counter, channel);
    let u1 = unit(h);
    let u2 = unit(mix(h ^ 0xD1B5_4A32_D192_ED03));
    (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_draws_have_zero_mean_and_unit_variance() {
        let n = 200_000u64;
        let (mut s, mut s2) = (0.0, 0.0);
        for t in 0..n {
            let z = normal(7, ANGLE_STREAM, t, 3);
            s += z;
            s2 += z * z;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
    }

    #[test]
    fn keys_that_differ_in_any_part_give_different_draws() {
        let base = hash(1, ANGLE_STREAM, 1000, 2);
        assert_ne!(base, hash(2, ANGLE_STREAM, 1000, 2));
        assert_ne!(base, hash(1, FORCE_STREAM, 1000, 2));
        assert_ne!(base, hash(1, ANGLE_STREAM, 1001, 2));
        assert_ne!(base, hash(1, ANGLE_STREAM, 1000, 3));
    }
}
