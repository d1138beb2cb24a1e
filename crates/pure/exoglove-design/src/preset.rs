//! The parameter sweeps of the paper's Figs 4-6 (index finger PIP joint).

use crate::trend::Direction;
use exoglove_core::Geometry;

/// One of the paper's three structure-parameter figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Preset {
    /// Fig 4: l1 = 25, 30, 35 mm with h1..h4 = 15, 10, 15, 10 mm.
    Fig4,
    /// Fig 5: h1 = h3 = 12, 15, 20 mm with h2 = h4 = 10 mm, l1 = 30 mm.
    Fig5,
    /// Fig 6: h2 = h4 = 8, 10, 12 mm with h1 = h3 = 15 mm, l1 = 30 mm.
    Fig6,
}

/// What the paper says a figure shows, as directions of change with the
/// swept parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PaperClaim {
    /// How k changes as the parameter grows.
    pub k: Direction,
    /// How the torque per unit force changes as the parameter grows.
    pub torque: Direction,
    /// The paper's sentence.
    pub text: &'static str,
}

impl Preset {
    /// All three, in order.
    pub const ALL: [Preset; 3] = [Preset::Fig4, Preset::Fig5, Preset::Fig6];

    /// `fig4`, `fig5` or `fig6`.
    pub fn id(self) -> &'static str {
        match self {
            Preset::Fig4 => "fig4",
            Preset::Fig5 => "fig5",
            Preset::Fig6 => "fig6",
        }
    }

    /// The preset with identifier `id` (`fig4`, `fig5`, `fig6`).
    pub fn from_id(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.id() == id)
    }

    /// A title for plots, e.g. `Fig 4: effect of l1 (h1..h4 = 15, 10, 15, 10 mm)`.
    pub fn title(self) -> &'static str {
        match self {
            Preset::Fig4 => "Fig 4: effect of l1 (h1, h2, h3, h4 = 15, 10, 15, 10 mm)",
            Preset::Fig5 => "Fig 5: effect of h1, h3 (h2 = h4 = 10 mm, l1 = 30 mm)",
            Preset::Fig6 => "Fig 6: effect of h2, h4 (h1 = h3 = 15 mm, l1 = 30 mm)",
        }
    }

    /// The swept parameter, e.g. `h1 = h3`.
    pub fn parameter(self) -> &'static str {
        match self {
            Preset::Fig4 => "l1",
            Preset::Fig5 => "h1 = h3",
            Preset::Fig6 => "h2 = h4",
        }
    }

    /// The swept values, mm, increasing.
    pub fn values_mm(self) -> [f64; 3] {
        match self {
            Preset::Fig4 => [25.0, 30.0, 35.0],
            Preset::Fig5 => [12.0, 15.0, 20.0],
            Preset::Fig6 => [8.0, 10.0, 12.0],
        }
    }

    /// `(label, geometry)` per curve, in increasing order of the parameter.
    pub fn members(self) -> Vec<(String, Geometry)> {
        self.values_mm()
            .into_iter()
            .map(|v| {
                let g = match self {
                    Preset::Fig4 => Geometry::new(v, [15.0, 10.0, 15.0, 10.0]),
                    Preset::Fig5 => Geometry::new(30.0, [v, 10.0, v, 10.0]),
                    Preset::Fig6 => Geometry::new(30.0, [15.0, v, 15.0, v]),
                };
                (format!("{} = {v} mm", self.parameter()), g)
            })
            .collect()
    }

    /// What the paper says the figure shows.
    pub fn paper_claim(self) -> PaperClaim {
        match self {
            Preset::Fig4 => PaperClaim {
                k: Direction::Decreasing,
                torque: Direction::Unchanged,
                text: "k is decreased with the increase of l1; the variation of l1 has no effect on the torque",
            },
            Preset::Fig5 => PaperClaim {
                k: Direction::Increasing,
                torque: Direction::Increasing,
                text: "k is increased with the increase of h1, h3; the torque is increased with the increase of h1, h3",
            },
            Preset::Fig6 => PaperClaim {
                k: Direction::Increasing,
                torque: Direction::Decreasing,
                text: "k is increased with the increase of h2, h4; the torque is decreased with the increase of h2, h4",
            },
        }
    }
}
