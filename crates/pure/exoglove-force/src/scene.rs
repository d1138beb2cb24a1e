//! The virtual scene: rigid convex objects (spheres, boxes, cylinders) placed
//! in the hand frame (see [`crate::layout`]), each with a penalty stiffness and
//! damping; parsed from TOML text.
//!
//! ```toml
//! [[object]]
//! name = "ball"
//! shape = "sphere"            # sphere | box | cylinder
//! center_mm = [30.0, 65.0, -10.0]
//! radius_mm = 30.0
//! stiffness_n_per_mm = 1.5
//! damping_n_s_per_mm = 0.002
//!
//! [[object]]
//! name = "block"
//! shape = "box"               # axis-aligned in the hand frame
//! center_mm = [60.0, 60.0, 0.0]
//! half_extents_mm = [20.0, 10.0, 30.0]
//! stiffness_n_per_mm = 3.0
//!
//! [[object]]
//! name = "handle"
//! shape = "cylinder"
//! center_mm = [50.0, 35.0, -20.0]
//! axis = [0.0, 0.0, 1.0]      # any non-zero vector; normalised
//! radius_mm = 15.0
//! half_length_mm = 60.0
//! stiffness_n_per_mm = 2.0
//!
//! [hand.index]                # optional: override a finger of the default layout
//! phalanx_mm = [42.96, 24.2, 16.72]
//! ```
//!
//! Physical plausibility is checked on load, each failure an error naming
//! the object and the key: stiffness in (0, 1000] N/mm, damping in
//! [0, 1] N s/mm, every size in (0, 1000] mm, every coordinate of a centre
//! within +-1000 mm ([`MAX_STIFFNESS_N_PER_MM`], [`MAX_DAMPING_N_S_PER_MM`],
//! [`MAX_OBJECT_SIZE_MM`], [`MAX_OBJECT_DISTANCE_MM`]).

use crate::error::{ForceError, invalid};
use crate::layout::{FingerLayout, HandLayout};
use crate::vec3::{Vec3, any_perpendicular, dot, lerp, norm, scale, sub};
use serde::Deserialize;
use std::collections::{BTreeMap, HashSet};

/// Most objects a scene may hold. The force loop tests every phalanx against
/// every object on each sample (1 kHz), so its step grows linearly with the
/// objects: about 1.5 us per object measured (10 000 objects took the step
/// to 15 ms), and 256 keep it well inside the 1 ms sample period. A scene
/// for a glove is a handful of objects; more is a mistake or an attack.
pub const MAX_SCENE_OBJECTS: usize = 256;

/// Largest penalty stiffness a scene object may have, N/mm: 1 N per
/// micrometre of penetration, far stiffer than a fingertip's pad (a few N/mm)
/// and than anything the muscles can render; a larger value is a typing
/// mistake or a unit error.
pub const MAX_STIFFNESS_N_PER_MM: f64 = 1000.0;

/// Largest penalty damping a scene object may have, N s/mm: at a finger's
/// 100 mm/s it asks 100 N, beyond any muscle of the glove.
pub const MAX_DAMPING_N_S_PER_MM: f64 = 1.0;

/// Largest size (radius, half edge length, half length) of a scene object,
/// mm: a metre, larger than anything a hand in the glove reaches round.
pub const MAX_OBJECT_SIZE_MM: f64 = 1000.0;

/// Farthest a scene object's centre may lie from the hand frame's origin
/// along each axis, mm: a metre, beyond the reach of the fingers of the
/// glove (whose index MP joint is the origin) by far.
pub const MAX_OBJECT_DISTANCE_MM: f64 = 1000.0;

/// The shape of a rigid object, in the hand frame (mm).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Centre, mm.
        center_mm: Vec3,
        /// Radius, mm.
        radius_mm: f64,
    },
    /// A box aligned with the hand frame's axes.
    Box {
        /// Centre, mm.
        center_mm: Vec3,
        /// Half the edge lengths along x, y, z, mm.
        half_extents_mm: Vec3,
    },
    /// A solid cylinder with flat ends.
    Cylinder {
        /// Centre (midway between the ends), mm.
        center_mm: Vec3,
        /// Unit axis.
        axis: Vec3,
        /// Radius, mm.
        radius_mm: f64,
        /// Half the length along the axis, mm.
        half_length_mm: f64,
    },
}

#[inline]
fn sign(x: f64) -> f64 {
    if x < 0.0 { -1.0 } else { 1.0 }
}

impl Shape {
    /// Centre, mm.
    pub fn center_mm(&self) -> Vec3 {
        match self {
            Shape::Sphere { center_mm, .. }
            | Shape::Box { center_mm, .. }
            | Shape::Cylinder { center_mm, .. } => *center_mm,
        }
    }

    /// Moves the object: its centre becomes `c`, mm.
    pub fn set_center_mm(&mut self, c: Vec3) {
        match self {
            Shape::Sphere { center_mm, .. }
            | Shape::Box { center_mm, .. }
            | Shape::Cylinder { center_mm, .. } => *center_mm = c,
        }
    }

    /// Radius of a ball around the centre that holds the whole object, mm.
    pub fn bounding_radius_mm(&self) -> f64 {
        match self {
            Shape::Sphere { radius_mm, .. } => *radius_mm,
            Shape::Box {
                half_extents_mm, ..
            } => norm(*half_extents_mm),
            Shape::Cylinder {
                radius_mm,
                half_length_mm,
                ..
            } => radius_mm.hypot(*half_length_mm),
        }
    }

    /// Signed distance from `p` to the surface, mm: positive outside, negative inside.
    /// Convex in `p` (every shape is convex), which the segment search relies on.
    pub fn signed_distance_mm(&self, p: Vec3) -> f64 {
        match self {
            Shape::Sphere {
                center_mm,
                radius_mm,
            } => norm(sub(p, *center_mm)) - radius_mm,
            Shape::Box {
                center_mm,
                half_extents_mm,
            } => {
                let d = sub(p, *center_mm);
                let q = [
                    d[0].abs() - half_extents_mm[0],
                    d[1].abs() - half_extents_mm[1],
                    d[2].abs() - half_extents_mm[2],
                ];
                let outside = norm([q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)]);
                let inside = q[0].max(q[1]).max(q[2]).min(0.0);
                outside + inside
            }
            Shape::Cylinder {
                center_mm,
                axis,
                radius_mm,
                half_length_mm,
            } => {
                let d = sub(p, *center_mm);
                let s = dot(d, *axis);
                let rho = norm(sub(d, scale(*axis, s)));
                let q = [rho - radius_mm, s.abs() - half_length_mm];
                q[0].max(0.0).hypot(q[1].max(0.0)) + q[0].max(q[1]).min(0.0)
            }
        }
    }

    /// The outward unit normal at `p`: the gradient of the signed distance
    /// (where it has several, on an edge inside a box, one of them).
    pub fn normal(&self, p: Vec3) -> Vec3 {
        match self {
            Shape::Sphere { center_mm, .. } => {
                let d = sub(p, *center_mm);
                let n = norm(d);
                if n > 0.0 {
                    scale(d, 1.0 / n)
                } else {
                    [0.0, 0.0, 1.0]
                }
            }
            Shape::Box {
                center_mm,
                half_extents_mm,
            } => {
                let d = sub(p, *center_mm);
                let q = [
                    d[0].abs() - half_extents_mm[0],
                    d[1].abs() - half_extents_mm[1],
                    d[2].abs() - half_extents_mm[2],
                ];
                let o = [q[0].max(0.0), q[1].max(0.0), q[2].max(0.0)];
                let no = norm(o);
                if no > 0.0 {
                    [
                        sign(d[0]) * o[0] / no,
                        sign(d[1]) * o[1] / no,
                        sign(d[2]) * o[2] / no,
                    ]
                } else {
                    let i = if q[0] >= q[1] && q[0] >= q[2] {
                        0
                    } else if q[1] >= q[2] {
                        1
                    } else {
                        2
                    };
                    let mut n = [0.0; 3];
                    n[i] = sign(d[i]);
                    n
                }
            }
            Shape::Cylinder {
                center_mm,
                axis,
                radius_mm,
                half_length_mm,
            } => {
                let d = sub(p, *center_mm);
                let s = dot(d, *axis);
                let w = sub(d, scale(*axis, s));
                let rho = norm(w);
                let radial = if rho > 0.0 {
                    scale(w, 1.0 / rho)
                } else {
                    any_perpendicular(*axis)
                };
                let along = scale(*axis, sign(s));
                let q = [rho - radius_mm, s.abs() - half_length_mm];
                let (qr, qa) = (q[0].max(0.0), q[1].max(0.0));
                let h = qr.hypot(qa);
                if h > 0.0 {
                    [
                        (qr * radial[0] + qa * along[0]) / h,
                        (qr * radial[1] + qa * along[1]) / h,
                        (qr * radial[2] + qa * along[2]) / h,
                    ]
                } else if q[0] >= q[1] {
                    radial
                } else {
                    along
                }
            }
        }
    }

    /// The point of segment `p0`-`p1` nearest the object (smallest signed
    /// distance) as `(t, distance_mm)` with the point at `p0 + t (p1 - p0)`.
    ///
    /// Closed form for a sphere; for a box or cylinder a golden-section search,
    /// exact to ~1e-13 in t because the signed distance of a convex object is
    /// convex along any line.
    pub fn nearest_on_segment(&self, p0: Vec3, p1: Vec3) -> (f64, f64) {
        if let Shape::Sphere { center_mm, .. } = self {
            let d = sub(p1, p0);
            let dd = dot(d, d);
            let t = if dd > 0.0 {
                (dot(sub(*center_mm, p0), d) / dd).clamp(0.0, 1.0)
            } else {
                0.0
            };
            return (t, self.signed_distance_mm(lerp(p0, p1, t)));
        }
        const INV_PHI: f64 = 0.618_033_988_749_894_8;
        let f = |t: f64| self.signed_distance_mm(lerp(p0, p1, t));
        let (mut a, mut b) = (0.0_f64, 1.0_f64);
        let mut c = b - INV_PHI * (b - a);
        let mut d = a + INV_PHI * (b - a);
        let (mut fc, mut fd) = (f(c), f(d));
        for _ in 0..64 {
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - INV_PHI * (b - a);
                fc = f(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + INV_PHI * (b - a);
                fd = f(d);
            }
        }
        let t = 0.5 * (a + b);
        let mut best = (t, f(t));
        for end in [0.0, 1.0] {
            let fe = f(end);
            if fe < best.1 {
                best = (end, fe);
            }
        }
        best
    }
}

/// One rigid object of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    /// Name (for messages and the dashboard).
    pub name: String,
    /// Shape and placement.
    pub shape: Shape,
    /// Penalty stiffness: contact force per mm of penetration, N/mm.
    pub stiffness_n_per_mm: f64,
    /// Penalty damping: contact force per mm/s of penetration speed, N s/mm.
    pub damping_n_s_per_mm: f64,
}

/// The virtual scene: objects and the hand layout they are placed against.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The objects.
    pub objects: Vec<SceneObject>,
    /// The hand layout (the default one unless the file overrides fingers).
    pub hand: HandLayout,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneDto {
    #[serde(default)]
    object: Vec<ObjectSpec>,
    #[serde(default)]
    hand: BTreeMap<String, FingerDto>,
}

/// The fields of one `[[object]]` of a scene file (also taken as JSON by
/// the haptics command channel): see the module docs.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Name (default `#N`).
    pub name: Option<String>,
    /// `sphere`, `box` or `cylinder`.
    pub shape: String,
    /// Centre in the hand frame, mm.
    pub center_mm: [f64; 3],
    /// Sphere and cylinder radius, mm.
    pub radius_mm: Option<f64>,
    /// Box half edge lengths, mm.
    pub half_extents_mm: Option<[f64; 3]>,
    /// Cylinder axis (normalised here).
    pub axis: Option<[f64; 3]>,
    /// Cylinder half length, mm.
    pub half_length_mm: Option<f64>,
    /// Penalty stiffness, N/mm.
    pub stiffness_n_per_mm: f64,
    /// Penalty damping, N s/mm (default 0).
    #[serde(default)]
    pub damping_n_s_per_mm: f64,
}

impl SceneObject {
    /// One object from its fields as a scene file writes them (an
    /// `[[object]]` table, or the same keys as JSON), checked like a scene's
    /// object. `index` (from 1) names an object without a name (`#index`).
    pub fn from_spec(o: ObjectSpec, index: usize) -> Result<SceneObject, ForceError> {
        let name = o.name.unwrap_or_else(|| format!("#{index}"));
        let loc = format!("object {name}");
        let shape = match o.shape.as_str() {
            "sphere" => {
                refuse(&loc, "half_extents_mm", o.half_extents_mm)?;
                refuse(&loc, "axis", o.axis)?;
                refuse(&loc, "half_length_mm", o.half_length_mm)?;
                Shape::Sphere {
                    center_mm: o.center_mm,
                    radius_mm: need(&loc, "radius_mm", "sphere", o.radius_mm)?,
                }
            }
            "box" => {
                refuse(&loc, "radius_mm", o.radius_mm)?;
                refuse(&loc, "axis", o.axis)?;
                refuse(&loc, "half_length_mm", o.half_length_mm)?;
                Shape::Box {
                    center_mm: o.center_mm,
                    half_extents_mm: need(&loc, "half_extents_mm", "box", o.half_extents_mm)?,
                }
            }
            "cylinder" => {
                refuse(&loc, "half_extents_mm", o.half_extents_mm)?;
                let axis = need(&loc, "axis", "cylinder", o.axis)?;
                let n = norm(axis);
                if !(n.is_finite() && n > 1e-9) {
                    return Err(invalid(
                        &loc,
                        "axis",
                        format!("{axis:?}"),
                        "must be finite and non-zero",
                    ));
                }
                Shape::Cylinder {
                    center_mm: o.center_mm,
                    axis: scale(axis, 1.0 / n),
                    radius_mm: need(&loc, "radius_mm", "cylinder", o.radius_mm)?,
                    half_length_mm: need(&loc, "half_length_mm", "cylinder", o.half_length_mm)?,
                }
            }
            other => {
                return Err(invalid(
                    &loc,
                    "shape",
                    other,
                    "must be sphere, box or cylinder",
                ));
            }
        };
        let object = SceneObject {
            name,
            shape,
            stiffness_n_per_mm: o.stiffness_n_per_mm,
            damping_n_s_per_mm: o.damping_n_s_per_mm,
        };
        Scene::new(vec![object.clone()])?;
        Ok(object)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FingerDto {
    base_mm: Option<[f64; 3]>,
    direction: Option<[f64; 3]>,
    palmar: Option<[f64; 3]>,
    phalanx_mm: Option<[f64; 3]>,
    radius_mm: Option<f64>,
}

fn positive(loc: &str, field: &'static str, v: f64) -> Result<f64, ForceError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(loc, field, v, "must be finite and > 0"))
    }
}

/// A size of an object: finite, > 0 and at most [`MAX_OBJECT_SIZE_MM`].
fn size(loc: &str, field: &'static str, v: f64) -> Result<f64, ForceError> {
    positive(loc, field, v)?;
    if v > MAX_OBJECT_SIZE_MM {
        return Err(invalid(
            loc,
            field,
            format!("{v:?}"),
            "must be at most 1000 mm (a scene object is within a metre's size)",
        ));
    }
    Ok(v)
}

fn need<T>(loc: &str, field: &'static str, shape: &str, v: Option<T>) -> Result<T, ForceError> {
    v.ok_or_else(|| {
        invalid(
            loc,
            field,
            "(missing)",
            match shape {
                "sphere" => "a sphere needs center_mm and radius_mm",
                "box" => "a box needs center_mm and half_extents_mm",
                _ => "a cylinder needs center_mm, axis, radius_mm and half_length_mm",
            },
        )
    })
}

fn refuse<T>(loc: &str, field: &'static str, v: Option<T>) -> Result<(), ForceError> {
    match v {
        Some(_) => Err(invalid(
            loc,
            field,
            "(given)",
            "does not apply to this shape",
        )),
        None => Ok(()),
    }
}

/// Refuses a scene of more than [`MAX_SCENE_OBJECTS`] objects.
fn too_many(count: usize) -> Result<(), ForceError> {
    if count > MAX_SCENE_OBJECTS {
        return Err(ForceError::TooMany {
            what: "scene objects",
            count,
            max: MAX_SCENE_OBJECTS,
        });
    }
    Ok(())
}

impl Scene {
    /// A scene of `objects` against the default hand layout.
    pub fn new(objects: Vec<SceneObject>) -> Result<Scene, ForceError> {
        let s = Scene {
            objects,
            hand: HandLayout::default(),
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks every object (at most [`MAX_SCENE_OBJECTS`], unique names, a
    /// unit axis, and values a physical object near the hand can have:
    /// stiffness in (0, [`MAX_STIFFNESS_N_PER_MM`]], damping in
    /// [0, [`MAX_DAMPING_N_S_PER_MM`]], sizes in (0,
    /// [`MAX_OBJECT_SIZE_MM`]], every coordinate of the centre within
    /// [`MAX_OBJECT_DISTANCE_MM`] of the origin), in time linear in the
    /// objects. An error names the object and the key.
    pub fn validate(&self) -> Result<(), ForceError> {
        too_many(self.objects.len())?;
        let mut names = HashSet::with_capacity(self.objects.len());
        for o in &self.objects {
            let loc = format!("object {}", o.name);
            if !names.insert(o.name.as_str()) {
                return Err(ForceError::Duplicate {
                    what: "object name",
                    value: o.name.clone(),
                });
            }
            positive(&loc, "stiffness_n_per_mm", o.stiffness_n_per_mm)?;
            if o.stiffness_n_per_mm > MAX_STIFFNESS_N_PER_MM {
                return Err(invalid(
                    &loc,
                    "stiffness_n_per_mm",
                    format!("{:?}", o.stiffness_n_per_mm),
                    "must be at most 1000 N/mm (1 N per micrometre of penetration)",
                ));
            }
            if !(o.damping_n_s_per_mm.is_finite() && o.damping_n_s_per_mm >= 0.0) {
                return Err(invalid(
                    &loc,
                    "damping_n_s_per_mm",
                    o.damping_n_s_per_mm,
                    "must be finite and >= 0",
                ));
            }
            if o.damping_n_s_per_mm > MAX_DAMPING_N_S_PER_MM {
                return Err(invalid(
                    &loc,
                    "damping_n_s_per_mm",
                    format!("{:?}", o.damping_n_s_per_mm),
                    "must be at most 1 N s/mm (100 N at a finger's 100 mm/s)",
                ));
            }
            let c = o.shape.center_mm();
            if c.iter().any(|x| !x.is_finite()) {
                return Err(invalid(
                    &loc,
                    "center_mm",
                    format!("{c:?}"),
                    "must be finite",
                ));
            }
            if c.iter().any(|x| x.abs() > MAX_OBJECT_DISTANCE_MM) {
                return Err(invalid(
                    &loc,
                    "center_mm",
                    format!("{c:?}"),
                    "must be within 1000 mm of the hand frame's origin along each axis",
                ));
            }
            match &o.shape {
                Shape::Sphere { radius_mm, .. } => {
                    size(&loc, "radius_mm", *radius_mm)?;
                }
                Shape::Box {
                    half_extents_mm, ..
                } => {
                    for h in half_extents_mm {
                        size(&loc, "half_extents_mm", *h)?;
                    }
                }
                Shape::Cylinder {
                    axis,
                    radius_mm,
                    half_length_mm,
                    ..
                } => {
                    size(&loc, "radius_mm", *radius_mm)?;
                    size(&loc, "half_length_mm", *half_length_mm)?;
                    let unit = (norm(*axis) - 1.0).abs() < 1e-9;
                    if !unit {
                        return Err(invalid(
                            &loc,
                            "axis",
                            format!("{axis:?}"),
                            "must be a unit vector",
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Parses and validates a scene from TOML text (see the module docs).
    pub fn from_toml_str(text: &str) -> Result<Scene, ForceError> {
        // Refused before the TOML parser builds a table per object: a scene
        // of 100 000 objects is an error at once. The count after parsing
        // (in `validate`) is the exact one; this one counts the `[[object]]`
        // headers, which may only overestimate it through a header-like line
        // inside a multi-line string.
        too_many(
            text.lines()
                .filter(|l| l.trim_start().starts_with("[[object]]"))
                .count(),
        )?;
        let dto: SceneDto = toml::from_str(text).map_err(|e| ForceError::Parse {
            what: "scene",
            message: e.to_string().replace('\n', " "),
        })?;
        let mut objects = Vec::with_capacity(dto.object.len());
        for (i, o) in dto.object.into_iter().enumerate() {
            objects.push(SceneObject::from_spec(o, i + 1)?);
        }
        let mut hand = HandLayout::default();
        for (finger, f) in dto.hand {
            if exoglove_core::Finger::parse(&finger).is_none() {
                return Err(ForceError::Unknown {
                    what: "finger",
                    name: finger,
                });
            }
            let base = hand.finger(&finger).cloned().unwrap_or(FingerLayout {
                base_mm: [0.0; 3],
                direction: [1.0, 0.0, 0.0],
                palmar: [0.0, 1.0, 0.0],
                phalanx_mm: [40.0, 25.0, 17.0],
                radius_mm: 8.0,
            });
            let layout = FingerLayout {
                base_mm: f.base_mm.unwrap_or(base.base_mm),
                direction: f.direction.unwrap_or(base.direction),
                palmar: f.palmar.unwrap_or(base.palmar),
                phalanx_mm: f.phalanx_mm.unwrap_or(base.phalanx_mm),
                radius_mm: f.radius_mm.unwrap_or(base.radius_mm),
            };
            hand.set_finger(&finger, layout)?;
        }
        let scene = Scene { objects, hand };
        scene.validate()?;
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: &str = r#"
[[object]]
name = "ball"
shape = "sphere"
center_mm = [55.0, 40.0, -10.0]
radius_mm = 30.0
stiffness_n_per_mm = 1.5
damping_n_s_per_mm = 0.002

[[object]]
name = "block"
shape = "box"
center_mm = [60.0, 60.0, 0.0]
half_extents_mm = [20.0, 10.0, 30.0]
stiffness_n_per_mm = 3.0

[[object]]
shape = "cylinder"
center_mm = [50.0, 35.0, -20.0]
axis = [0.0, 0.0, 2.0]
radius_mm = 15.0
half_length_mm = 60.0
stiffness_n_per_mm = 2.0

[hand.index]
phalanx_mm = [40.0, 25.0, 18.0]
"#;

    #[test]
    fn parses_every_shape_and_a_hand_override() {
        let s = Scene::from_toml_str(ALL).unwrap();
        assert_eq!(s.objects.len(), 3);
        assert_eq!(s.objects[2].name, "#3");
        let Shape::Cylinder { axis, .. } = s.objects[2].shape else {
            panic!()
        };
        assert!((axis[2] - 1.0).abs() < 1e-15);
        assert!((s.hand.finger("index").unwrap().phalanx_mm[0] - 40.0).abs() < 1e-15);
    }

    #[test]
    fn bad_scenes_are_errors_naming_the_field() {
        for (text, needle) in [
            (
                "[[object]]\nshape = \"cone\"\ncenter_mm = [0.0,0.0,0.0]\nstiffness_n_per_mm = 1.0",
                "shape",
            ),
            (
                "[[object]]\nshape = \"sphere\"\ncenter_mm = [0.0,0.0,0.0]\nstiffness_n_per_mm = 1.0",
                "radius_mm",
            ),
            (
                "[[object]]\nshape = \"sphere\"\ncenter_mm = [0.0,0.0,0.0]\nradius_mm = -1.0\nstiffness_n_per_mm = 1.0",
                "radius_mm",
            ),
            (
                "[[object]]\nshape = \"sphere\"\ncenter_mm = [0.0,0.0,0.0]\nradius_mm = 1.0\nstiffness_n_per_mm = nan",
                "stiffness",
            ),
            (
                "[[object]]\nshape = \"sphere\"\ncenter_mm = [0.0,0.0,0.0]\nradius_mm = 1.0\naxis = [1.0,0.0,0.0]\nstiffness_n_per_mm = 1.0",
                "axis",
            ),
            (
                "[[object]]\nshape = \"sphere\"\ncenter_mm = [0.0,0.0,0.0]\nradius_mm = 1.0\nstiffness_n_per_mm = 1.0\ncolour = 3",
                "colour",
            ),
            ("[hand.toe]\nradius_mm = 3.0", "toe"),
            ("[hand.index]\npalmar = [1.0, 0.0, 0.0]", "palmar"),
        ] {
            let e = Scene::from_toml_str(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
        }
    }

    #[test]
    fn signed_distances_and_normals() {
        let b = Shape::Box {
            center_mm: [0.0; 3],
            half_extents_mm: [1.0, 2.0, 3.0],
        };
        assert!((b.signed_distance_mm([3.0, 0.0, 0.0]) - 2.0).abs() < 1e-12);
        assert!((b.signed_distance_mm([0.0, 0.0, 0.0]) + 1.0).abs() < 1e-12);
        assert!((b.signed_distance_mm([2.0, 3.0, 0.0]) - 2f64.sqrt()).abs() < 1e-12);
        let n = b.normal([0.5, -1.9, 0.0]);
        assert!(n[0].abs() < 1e-15 && (n[1] + 1.0).abs() < 1e-15 && n[2].abs() < 1e-15);
        let c = Shape::Cylinder {
            center_mm: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            radius_mm: 2.0,
            half_length_mm: 5.0,
        };
        assert!((c.signed_distance_mm([3.0, 0.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((c.signed_distance_mm([0.0, 0.0, 7.0]) - 2.0).abs() < 1e-12);
        assert!((c.signed_distance_mm([0.0, 0.0, 0.0]) + 2.0).abs() < 1e-12);
        let n = c.normal([0.0, 3.0, 1.0]);
        assert!((n[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn segment_search_finds_the_nearest_point() {
        let b = Shape::Box {
            center_mm: [0.0; 3],
            half_extents_mm: [1.0, 1.0, 1.0],
        };
        // A segment passing 2 mm above the box's top face, nearest over its middle.
        let (t, d) = b.nearest_on_segment([-10.0, 3.0, 0.0], [10.0, 3.0, 0.5]);
        assert!((d - 2.0).abs() < 1e-9, "{d}");
        assert!((0.45 - 1e-6..=0.55 + 1e-6).contains(&t), "{t}");
        // A segment crossing a cylinder.
        let c = Shape::Cylinder {
            center_mm: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            radius_mm: 2.0,
            half_length_mm: 5.0,
        };
        let (t, d) = c.nearest_on_segment([-4.0, 1.0, 0.0], [8.0, 1.0, 0.0]);
        assert!((d + 1.0).abs() < 1e-9, "{d}");
        assert!((t - 1.0 / 3.0).abs() < 1e-6, "{t}");
    }
}
