//! A whole-file calibration as a face asks for it: the options of
//! `exoglove calibrate` (and of Python's `calibrate`), with degrees as the
//! caller gave them, checked and turned into the [`FileRun`] the engine
//! takes. Each face names the options its own way; the request is one.

use super::calibrate::FileRun;
use super::report::PriorReport;
use crate::{GaOptions, MapOptions, Method, Objective, Options};
use exoglove_core::Angle;

/// Which method calibrates every joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MethodName {
    /// The certified optimum.
    Optimal,
    /// The paper's genetic algorithm.
    Ga,
    /// The earlier two-posture method.
    TwoPosture,
    /// Least squares with the ruler values as a prior.
    Map,
}

impl MethodName {
    /// Every method, in the order faces list them.
    pub const ALL: [MethodName; 4] = [
        MethodName::Optimal,
        MethodName::Ga,
        MethodName::TwoPosture,
        MethodName::Map,
    ];

    /// `optimal`, `ga`, `two-posture` or `map`.
    pub fn as_str(self) -> &'static str {
        match self {
            MethodName::Optimal => "optimal",
            MethodName::Ga => "ga",
            MethodName::TwoPosture => "two-posture",
            MethodName::Map => "map",
        }
    }

    /// The method named `s` (as [`MethodName::as_str`] writes it).
    pub fn parse(s: &str) -> Option<MethodName> {
        MethodName::ALL.into_iter().find(|m| m.as_str() == s)
    }
}

/// An option of a [`FileRequest`] out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value} must be finite and > 0")]
pub struct BadRequest {
    /// The option, as the request names it (`gap_tol_deg`).
    pub field: &'static str,
    /// Its value.
    pub value: f64,
}

/// The options of a whole-file calibration, as given.
#[derive(Debug, Clone, PartialEq)]
pub struct FileRequest {
    /// The method.
    pub method: MethodName,
    /// The objective of `optimal` and `ga`.
    pub objective: Objective,
    /// The GA's seed (and the report's).
    pub seed: u64,
    /// GA generations.
    pub generations: usize,
    /// GA population.
    pub population: usize,
    /// Largest spread of a posture's samples kept, deg.
    pub max_spread_deg: f64,
    /// The certificate's gap tolerance, deg (finite, > 0).
    pub gap_tol_deg: f64,
    /// The branch and bound's box budget (at least 1).
    pub max_boxes: usize,
    /// `map`'s placement sd, deg.
    pub placement_sd_deg: f64,
    /// `map`'s sensor sd, deg.
    pub sensor_sd_deg: f64,
    /// `map`'s ruler sd, mm.
    pub ruler_sd_mm: f64,
}

impl Default for FileRequest {
    fn default() -> Self {
        let ga = GaOptions::default();
        let options = Options::default();
        FileRequest {
            method: MethodName::Optimal,
            objective: Objective::Minimax,
            seed: GaOptions::DEFAULT_SEED,
            generations: ga.generations,
            population: ga.population,
            max_spread_deg: 1.0,
            gap_tol_deg: options.gap_tol.deg(),
            max_boxes: options.max_boxes,
            placement_sd_deg: MapOptions::REFERENCE.placement_sd.deg(),
            sensor_sd_deg: MapOptions::REFERENCE.sensor_sd.deg(),
            ruler_sd_mm: MapOptions::REFERENCE.ruler_sd_mm,
        }
    }
}

impl FileRequest {
    /// The noise model of `map` (and of the expected error).
    pub fn noise(&self) -> MapOptions {
        MapOptions {
            placement_sd: Angle::from_deg(self.placement_sd_deg),
            sensor_sd: Angle::from_deg(self.sensor_sd_deg),
            ruler_sd_mm: self.ruler_sd_mm,
        }
    }

    /// The run the engine takes; an option out of range is an error naming it.
    pub fn run(&self) -> Result<FileRun, BadRequest> {
        if !(self.gap_tol_deg.is_finite() && self.gap_tol_deg > 0.0) {
            return Err(BadRequest {
                field: "gap_tol_deg",
                value: self.gap_tol_deg,
            });
        }
        let options = Options {
            objective: self.objective,
            max_spread: Angle::from_deg(self.max_spread_deg),
            gap_tol: Angle::from_deg(self.gap_tol_deg),
            max_boxes: self.max_boxes.max(1),
            ..Options::default()
        };
        let method = match self.method {
            MethodName::Optimal => Method::Optimal,
            MethodName::Ga => Method::Ga(GaOptions {
                seed: self.seed,
                generations: self.generations,
                population: self.population,
                ..GaOptions::default()
            }),
            MethodName::TwoPosture => Method::TwoPosture,
            MethodName::Map => Method::Map(self.noise()),
        };
        Ok(FileRun {
            method,
            options,
            seed: self.seed,
            prior: PriorReport {
                placement_sd_deg: self.placement_sd_deg,
                sensor_sd_deg: self.sensor_sd_deg,
                ruler_sd_mm: self.ruler_sd_mm,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_a_bad_gap_is_named() {
        for m in MethodName::ALL {
            assert_eq!(MethodName::parse(m.as_str()), Some(m));
        }
        assert_eq!(MethodName::parse("GA"), None);
        let r = FileRequest::default().run().unwrap();
        assert_eq!(r.method, Method::Optimal);
        assert_eq!(r.options.max_boxes, Options::default().max_boxes);
        for gap in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = FileRequest {
                gap_tol_deg: gap,
                ..FileRequest::default()
            }
            .run()
            .unwrap_err();
            assert_eq!(e.field, "gap_tol_deg");
            assert!(e.to_string().contains("must be finite and > 0"));
        }
        let map = FileRequest {
            method: MethodName::Map,
            placement_sd_deg: 2.0,
            ..FileRequest::default()
        }
        .run()
        .unwrap();
        assert_eq!(map.method, Method::Map(map_noise(2.0)));
        assert!((map.prior.placement_sd_deg - 2.0).abs() < 1e-15);
    }

    fn map_noise(placement_sd_deg: f64) -> MapOptions {
        MapOptions {
            placement_sd: Angle::from_deg(placement_sd_deg),
            ..MapOptions::REFERENCE
        }
    }
}
