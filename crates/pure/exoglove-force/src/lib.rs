//! # exoglove-force
//!
//! The force-feedback chain of the exoskeleton glove (Sun, Bao et al., "Force
//! feedback dataglove", Eq 5): when the virtual hand grasps an object, brake
//! chambers lock and pneumatic artificial muscles pull through tendon sheaths;
//! a force sensor on each tendon closes the loop.
//!
//! * [`Scene`]: rigid spheres, boxes and cylinders placed in the hand frame,
//!   with penalty stiffness (N/mm) and damping (N s/mm), from TOML text.
//! * [`HandLayout`] and [`FingerChain`]: planar finger chains from live theta and
//!   phalanx lengths ([`phalanx_lengths_mm`] is the paper's rule); capsule
//!   contact of every phalanx and fingertip ([`Contact`]); Jacobian-transpose
//!   joint torques.
//! * Eq 5 of each calibrated joint ([`exoglove_core::JointModel::force_for_torque_n`])
//!   turns a joint torque into a muscle force, and the Chou-Hannaford model
//!   ([`Pam`], of the muscle the glove description gives the joint,
//!   [`exoglove_glove::MuscleSpec`]) a muscle force into a pressure.
//! * [`ForceChannel`]: PI on the measured force with anti-windup, set-point
//!   slew limit, force and pressure limits. [`ForceLoop`]: the whole chain per
//!   sample, off unless enabled, venting on stale or invalid input.
//!
//! **Pure: no I/O, no clock, no randomness.** Time and measurements are
//! arguments; files are parsed from `&str`.
//!
//! ```
//! use exoglove_core::Angle;
//! use exoglove_force::{ForceLoop, ForceSettings, Scene};
//! use exoglove_glove::{GloveDescription, HandModel, JointReading, ReadingStatus};
//!
//! let desc = GloveDescription::default_glove();
//! let hand = HandModel::nominal(&desc)?;
//! let scene = Scene::from_toml_str(exoglove_force::SPHERE_SCENE_TOML)?;
//! let mut lp = ForceLoop::new(&hand, &scene, &ForceSettings::default())?;
//! lp.set_enabled(true);
//! // Every joint flexed 40 deg: the index and middle fingers touch the ball.
//! let readings: Vec<JointReading> = hand.joints().map(|(_, m)| {
//!     let theta = Angle::from_deg(40.0);
//!     JointReading { alpha: m.alpha(theta).unwrap(), theta, status: ReadingStatus::Ok }
//! }).collect();
//! let forces_n = vec![0.0; hand.len()];
//! let sp = lp.step(0, 0, &readings, &forces_n)?.expect("first step sends");
//! assert!(!sp.brakes.is_empty());
//! let actuate = sp.to_actuate()?; // -> CommandBody::Actuate(actuate)
//! # let _ = actuate;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod client;
pub mod controller;
pub mod error;
pub mod force_loop;
pub mod kinematics;
pub mod layout;
pub mod pam;
pub mod scene;
pub mod settings;
mod vec3;

pub use client::{ClientForce, JointOverride};
pub use controller::{ChannelOutput, ForceChannel, INTEGRAL_HOLD_S};
pub use error::ForceError;
pub use force_loop::{ForceLoop, JointForce, LoopMode, SetPoints, StepFault};
pub use kinematics::{Contact, FingerChain, Pose};
pub use layout::{FingerLayout, HandLayout, phalanx_lengths_mm};
pub use pam::Pam;
pub use scene::{MAX_SCENE_OBJECTS, ObjectSpec, Scene, SceneObject, Shape};
pub use settings::{ControllerSettings, ForceSettings, MuscleLimits};
pub use vec3::Vec3;

/// The example scene shipped with exoglove (`examples/scenes/sphere.toml`):
/// a 60 mm ball in the palm of the default hand layout.
pub const SPHERE_SCENE_TOML: &str = include_str!("../../../../examples/scenes/sphere.toml");
