//! A family of linkages given as lists: every l1 with every h1..h4 set.
//!
//! With several l1 *and* several h sets there is no single swept parameter,
//! so the family also holds its groups: the curves of each fixed h (l1
//! growing) and of each fixed l1 (h in the order given), each with its own
//! [`Trend`].

use exoglove_core::Geometry;

use crate::error::DesignError;
use crate::preset::Preset;
use crate::sweep::Curve;
use crate::trend::{Trend, trend};

/// Which parameter varies within a [`Group`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Swept {
    /// The link length l1.
    L1,
    /// The set h1..h4.
    H,
}

impl Swept {
    /// `l1` or `h`.
    pub fn id(self) -> &'static str {
        match self {
            Swept::L1 => "l1",
            Swept::H => "h",
        }
    }
}

/// Curves of a cross sweep that share all but one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// What is fixed, e.g. `h = 15/10/15/10 mm`.
    pub fixed: String,
    /// What varies.
    pub swept: Swept,
    /// Indices into the family's members, in the order of the varying parameter.
    pub members: Vec<usize>,
}

/// Every l1 with every h set, labelled, with a title and its groups.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossFamily {
    /// A title naming what varies.
    pub title: String,
    /// `(label, geometry)`, h-major: index = ih * (number of l1) + il.
    pub members: Vec<(String, Geometry)>,
    /// Whether the members are ordered by one growing parameter (one
    /// trend over all of them makes sense).
    pub ordered: bool,
    /// With several l1 and several h sets: the groups; otherwise empty.
    pub groups: Vec<Group>,
}

/// The curves of a sweep, named and titled: what a sweep's report
/// describes, whether from a preset, a [`CrossFamily`] or a caller's list.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// The sweep's name (the file stem of its outputs).
    pub name: String,
    /// The figure's title.
    pub title: String,
    /// `(label, geometry)` per curve.
    pub members: Vec<(String, Geometry)>,
    /// Whether the curves are ordered by one growing parameter (one trend
    /// over all of them makes sense).
    pub ordered: bool,
    /// The paper's figure, if the family is one.
    pub preset: Option<Preset>,
    /// For a sweep over l1 x h: the groups of curves that differ in one
    /// parameter, each with its own trend.
    pub groups: Vec<Group>,
}

impl Family {
    /// One of the paper's figures, named by its id and titled as the paper.
    pub fn preset(p: Preset) -> Family {
        Family {
            name: p.id().to_owned(),
            title: p.title().to_owned(),
            members: p.members(),
            ordered: true,
            preset: Some(p),
            groups: Vec::new(),
        }
    }

    /// Curves in the order given (one trend over them), named `sweep`.
    pub fn listed(title: String, members: Vec<(String, Geometry)>) -> Family {
        Family {
            name: "sweep".to_owned(),
            title,
            members,
            ordered: true,
            preset: None,
            groups: Vec::new(),
        }
    }
}

impl From<CrossFamily> for Family {
    /// Every l1 with every h set, named `sweep`.
    fn from(f: CrossFamily) -> Family {
        Family {
            name: "sweep".to_owned(),
            title: f.title,
            members: f.members,
            ordered: f.ordered,
            preset: None,
            groups: f.groups,
        }
    }
}

/// Shortest round-trip form of a length: 25 rather than 25.0, 22.4364 as given.
fn mm(v: f64) -> String {
    format!("{v}")
}

fn h_text(h: &[f64; 4], sep: &str) -> String {
    h.map(mm).join(sep)
}

/// The family of every `l1_mm` with every `h_mm`.
pub fn cross(l1_mm: &[f64], h_mm: &[[f64; 4]]) -> CrossFamily {
    let (many_l1, many_h) = (l1_mm.len() > 1, h_mm.len() > 1);
    let mut members = Vec::new();
    for h in h_mm {
        for &l1 in l1_mm {
            let hl = h_text(h, "/");
            let label = match (many_l1, many_h) {
                (true, false) => format!("l1 = {} mm", mm(l1)),
                (false, true) => format!("h = {hl} mm"),
                _ => format!("l1 = {} mm, h = {hl} mm", mm(l1)),
            };
            members.push((label, Geometry::new(l1, *h)));
        }
    }
    let title = match (many_l1, many_h) {
        (true, false) => format!("Effect of l1 (h = {} mm)", h_text(&h_mm[0], ", ")),
        (false, true) => format!("Effect of h (l1 = {} mm)", mm(l1_mm[0])),
        (false, false) => "Sensitivity and torque of one linkage".to_owned(),
        (true, true) => "Sweep of l1 and h".to_owned(),
    };
    let groups = if many_l1 && many_h {
        groups(l1_mm, h_mm)
    } else {
        Vec::new()
    };
    CrossFamily {
        title,
        members,
        ordered: !(many_l1 && many_h),
        groups,
    }
}

fn groups(l1_mm: &[f64], h_mm: &[[f64; 4]]) -> Vec<Group> {
    let n_l1 = l1_mm.len();
    let by_h = h_mm.iter().enumerate().map(|(ih, h)| Group {
        fixed: format!("h = {} mm", h_text(h, "/")),
        swept: Swept::L1,
        members: (0..n_l1).map(|il| ih * n_l1 + il).collect(),
    });
    let by_l1 = l1_mm.iter().enumerate().map(|(il, l1)| Group {
        fixed: format!("l1 = {} mm", mm(*l1)),
        swept: Swept::H,
        members: (0..h_mm.len()).map(|ih| ih * n_l1 + il).collect(),
    });
    by_h.chain(by_l1).collect()
}

/// The trend of each group over `curves` (the family's members, swept).
pub fn group_trends(curves: &[Curve], groups: &[Group]) -> Result<Vec<Trend>, DesignError> {
    groups
        .iter()
        .map(|g| {
            let members: Vec<Curve> = g.members.iter().map(|&i| curves[i].clone()).collect();
            trend(&members)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cross_sweep_has_a_group_per_fixed_value() {
        let f = cross(
            &[25.0, 30.0],
            &[[15.0, 10.0, 15.0, 10.0], [12.0, 8.0, 12.0, 8.0]],
        );
        assert_eq!(f.members.len(), 4);
        assert!(!f.ordered);
        assert_eq!(f.members[1].0, "l1 = 30 mm, h = 15/10/15/10 mm");
        assert_eq!(f.groups.len(), 4);
        assert_eq!(f.groups[0].fixed, "h = 15/10/15/10 mm");
        assert_eq!(f.groups[0].members, vec![0, 1]);
        assert_eq!(f.groups[3].swept, Swept::H);
        assert_eq!(f.groups[3].members, vec![1, 3]);
    }

    #[test]
    fn one_list_is_ordered_and_has_no_groups() {
        let f = cross(&[25.0, 30.0, 35.0], &[[15.0, 10.0, 15.0, 10.0]]);
        assert!(f.ordered && f.groups.is_empty());
        assert_eq!(f.title, "Effect of l1 (h = 15, 10, 15, 10 mm)");
        assert_eq!(f.members[2].0, "l1 = 35 mm");
    }
}
