//! One device sample frame into a [`SampleMsg`]: what the live pipeline
//! publishes for every frame, as a function of the frame, the glove's
//! [`HandModel`] and the smoothing state, with no clock and no I/O.
//!
//! Per joint (description order), the frame's raw angle counts on the
//! joint's channel give the link angle alpha and, through the joint's
//! measurement model, the flexion theta ([`HandModel::evaluate`], an exact
//! per-count table). Each becomes a [`JointValue`] under the joint's name:
//!
//! * a valid reading: `ok: true`, `theta_rad` (smoothed by the One Euro
//!   filter when smoothing is on), `alpha_rad`;
//! * an invalid one, `ok: false`, `theta_rad: 0.0`, never a NaN: counts
//!   beyond the sensor's range (a wire or sensor fault) also give
//!   `alpha_rad: 0.0`; an alpha outside the linkage's reach (a slipped
//!   linkage, a calibration that does not fit this wearing) keeps the
//!   sensor's `alpha_rad`. An invalid reading never enters the filter.
//!
//! `forces_n` holds, per joint, its force sensor's reading in newtons
//! (0 when the frame lacks that channel).

use crate::{JointValue, SampleMsg};
use exoglove_core::Angle;
use exoglove_glove::{GloveError, HandModel, JointReading, OneEuro, ReadingStatus};
use exoglove_protocol::Sample;
use std::collections::BTreeMap;

/// Turns device sample frames into [`SampleMsg`]s, keeping the smoothing
/// filters' state (one per joint) and the scratch buffers between frames.
#[derive(Debug, Clone)]
pub struct SampleConverter {
    /// The filter every joint starts from; `None`: no smoothing.
    smoothing: Option<OneEuro>,
    filters: Vec<OneEuro>,
    counts: Vec<u32>,
    readings: Vec<JointReading>,
}

impl SampleConverter {
    /// A converter that smooths each joint's valid theta with a copy of
    /// `smoothing` (`None`: no smoothing).
    pub fn new(smoothing: Option<OneEuro>) -> SampleConverter {
        SampleConverter {
            smoothing,
            filters: Vec::new(),
            counts: Vec::with_capacity(32),
            readings: Vec::with_capacity(32),
        }
    }

    /// The sample message of `frame`, measured with `model`: `session` and
    /// `capture_ns` (when the host received the frame) are the host's;
    /// `publish_ns` is 0 and `force` is `None` (the publisher stamps the
    /// one, the force loop adds the other). A frame with fewer angle
    /// channels than the model reads is an error
    /// ([`GloveError::MissingChannels`]) and leaves the filters as they were.
    ///
    /// The filters follow the model's joints: a model with another number
    /// of joints starts them afresh; a recalibrated one (same joints)
    /// keeps them.
    pub fn convert(
        &mut self,
        model: &HandModel,
        frame: &Sample,
        session: u32,
        capture_ns: u64,
    ) -> Result<SampleMsg, GloveError> {
        self.counts.clear();
        self.counts
            .extend(frame.angle_counts.iter().map(|&c| u32::from(c)));
        model.evaluate(&self.counts, &mut self.readings)?;
        if let Some(proto) = self.smoothing
            && self.filters.len() != model.len()
        {
            self.filters = vec![proto; model.len()];
        }
        let t_s = frame.device_time_us as f64 * 1e-6;
        let mut joints = BTreeMap::new();
        for (i, ((spec, _), r)) in model.joints().zip(&self.readings).enumerate() {
            let ok = r.status == ReadingStatus::Ok;
            let theta = match self.filters.get_mut(i) {
                Some(f) if ok => Angle::from_rad(f.filter(r.theta.rad(), t_s)),
                _ => r.theta,
            };
            joints.insert(
                spec.name.to_string(),
                JointValue {
                    theta_rad: theta.rad(),
                    alpha_rad: r.alpha.rad(),
                    ok,
                },
            );
        }
        let forces_n = model
            .joints()
            .map(|(spec, _)| {
                frame
                    .force_counts
                    .get(spec.force.channel)
                    .map_or(0.0, |&f| spec.force.force_n(f))
            })
            .collect();
        Ok(SampleMsg {
            seq: frame.seq,
            session,
            device_time_us: frame.device_time_us,
            capture_ns,
            publish_ns: 0,
            joints,
            forces_n,
            force: None,
        })
    }

    /// The readings of the last frame converted (one per joint, description
    /// order, before smoothing): what the force loop acts on.
    pub fn readings(&self) -> &[JointReading] {
        &self.readings
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::{Geometry, JointModel};
    use exoglove_glove::GloveDescription;

    /// The default glove, its index PIP on the paper's geometry (Table 1).
    fn model() -> (GloveDescription, HandModel) {
        let desc = GloveDescription::default_glove();
        let m = HandModel::with_geometry(&desc, |n| {
            (n == "index.pip").then_some(Geometry::PAPER_INDEX_PIP)
        })
        .unwrap();
        (desc, m)
    }

    /// A frame of the default glove's channels: every joint at `counts`,
    /// force channels at `force`.
    fn frame(desc: &GloveDescription, counts: u16, force: i32) -> Sample {
        let mut s = Sample {
            seq: 41,
            device_time_us: 2_500_000,
            ..Sample::default()
        };
        for _ in 0..desc.angle_channels() {
            s.angle_counts.push(counts);
        }
        for _ in 0..desc.joints.len() {
            s.force_counts.push(force);
        }
        s
    }

    #[test]
    fn a_known_frame_gives_the_models_theta_and_alpha_per_joint() {
        let (desc, m) = model();
        // 664 counts of 360/4096 deg: alpha = 58.359375 deg, near the
        // paper's 58.34 deg (theta 29.8698 deg on this geometry).
        let f = frame(&desc, 664, 150);
        let mut c = SampleConverter::new(None);
        let s = c.convert(&m, &f, 3, 123_456).unwrap();
        assert_eq!((s.seq, s.session, s.device_time_us), (41, 3, 2_500_000));
        assert_eq!((s.capture_ns, s.publish_ns), (123_456, 0));
        assert_eq!(s.force, None);
        assert_eq!(s.joints.len(), desc.joints.len());
        let pip = s.joints["index.pip"];
        let alpha = Angle::from_deg(664.0 * 360.0 / 4096.0);
        let theta = JointModel::new("index.pip", &Geometry::PAPER_INDEX_PIP)
            .unwrap()
            .theta(alpha)
            .unwrap();
        assert!(pip.ok);
        assert!((pip.alpha_rad - alpha.rad()).abs() < 1e-12, "{pip:?}");
        assert!((pip.theta_rad - theta.rad()).abs() < 1e-12, "{pip:?}");
        assert!((theta.deg() - 29.8698).abs() < 0.05, "{}", theta.deg());
        // 150 counts at 0.01 N per count, for every joint.
        assert_eq!(s.forces_n.len(), desc.joints.len());
        assert!(
            s.forces_n.iter().all(|f| (f - 1.5).abs() < 1e-12),
            "{:?}",
            s.forces_n
        );
        assert_eq!(c.readings().len(), desc.joints.len());
    }

    #[test]
    fn an_out_of_reach_count_is_not_ok_with_theta_zero_never_nan() {
        let (desc, m) = model();
        // 0 counts: alpha 0, outside every joint's reach.
        let s = SampleConverter::new(None)
            .convert(&m, &frame(&desc, 0, 0), 1, 0)
            .unwrap();
        for (name, v) in &s.joints {
            assert!(!v.ok, "{name}: {v:?}");
            assert_eq!(v.theta_rad.to_bits(), 0.0f64.to_bits(), "{name}");
            assert!(v.alpha_rad.is_finite(), "{name}");
        }
        // Beyond the 12-bit sensor's range: alpha 0 too.
        let s = SampleConverter::new(None)
            .convert(&m, &frame(&desc, 5000, 0), 1, 0)
            .unwrap();
        let pip = s.joints["index.pip"];
        assert!(!pip.ok);
        assert_eq!(
            (pip.theta_rad.to_bits(), pip.alpha_rad.to_bits()),
            (0, 0),
            "{pip:?}"
        );
        // Serialised, no NaN or null reaches the wire.
        let json = crate::sample_json(&s);
        assert!(!json.contains("null") && !json.contains("NaN"), "{json}");
    }

    #[test]
    fn a_frame_short_of_channels_is_an_error() {
        let (desc, m) = model();
        let mut f = frame(&desc, 664, 0);
        f.angle_counts.truncate(2);
        let e = SampleConverter::new(None)
            .convert(&m, &f, 1, 0)
            .unwrap_err();
        assert!(
            matches!(e, GloveError::MissingChannels { got: 2, .. }),
            "{e}"
        );
    }

    #[test]
    fn smoothing_filters_valid_readings_only() {
        let (desc, m) = model();
        let mut c = SampleConverter::new(Some(OneEuro::new(1.0, 0.0, 1.0)));
        let first = c.convert(&m, &frame(&desc, 664, 0), 1, 0).unwrap();
        let mut f = frame(&desc, 700, 0);
        f.device_time_us += 1000;
        let second = c.convert(&m, &f, 1, 0).unwrap();
        let raw = SampleConverter::new(None).convert(&m, &f, 1, 0).unwrap();
        let (a, b, r) = (
            first.joints["index.pip"].theta_rad,
            second.joints["index.pip"].theta_rad,
            raw.joints["index.pip"].theta_rad,
        );
        // The filter lags: between the previous value and the new one.
        assert!(a < b && b < r, "{a} {b} {r}");
        // alpha is never filtered.
        assert_eq!(
            second.joints["index.pip"].alpha_rad.to_bits(),
            raw.joints["index.pip"].alpha_rad.to_bits()
        );
    }
}
