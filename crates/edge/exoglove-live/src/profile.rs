//! Calibration profiles: one JSON file per user and wearing.
//!
//! A profile holds the device id and firmware it was made on, the software
//! version, the date, and the full per-joint calibration with its fit
//! report. Files are written atomically (temporary file in the same
//! directory, fsync, rename), so a crash never leaves half a profile.

use exoglove_calib::JointCalibration;
use exoglove_core::Geometry;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The profile format version this build reads and writes.
pub const PROFILE_VERSION: u32 = 1;

/// Profile errors: each names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProfileError {
    /// Reading or writing failed.
    #[error("profile {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What failed.
        #[source]
        source: std::io::Error,
    },
    /// Not valid profile JSON.
    #[error("profile {path}: not a valid profile: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said.
        message: String,
    },
    /// A key twice in one object (a reader could take either value).
    #[error("profile {path}: duplicate key `{key}` in {at} (line {line}, column {column})")]
    DuplicateKey {
        /// The file.
        path: PathBuf,
        /// The repeated key.
        key: String,
        /// The object it is repeated in (`the top-level object`, `` `joints[2]` ``).
        at: String,
        /// Line just after the repeated key, 1-based.
        line: usize,
        /// Column just after the repeated key, 1-based.
        column: usize,
    },
    /// Written by a format version this build does not know.
    #[error(
        "profile {path}: format version {found} is not supported (this build reads version {supported})"
    )]
    Version {
        /// The file.
        path: PathBuf,
        /// Its version.
        found: u32,
        /// Ours.
        supported: u32,
    },
    /// Made on another device.
    #[error(
        "profile {path} was made on device {profile_device}, but the connected device is {device}"
    )]
    WrongDevice {
        /// The file.
        path: PathBuf,
        /// Device in the profile.
        profile_device: String,
        /// Connected device.
        device: String,
    },
    /// No profile for this user.
    #[error("no profile for user {user:?} in {dir}")]
    NotFound {
        /// The user.
        user: String,
        /// Where we looked.
        dir: PathBuf,
    },
    /// A joint's entry is unusable: its geometry is not a linkage or breaks
    /// Eqs 7-10, it repeats a joint, or it does not fit the glove.
    #[error("profile {path}: joint {joint}: {key}: {reason}")]
    Joint {
        /// The file.
        path: PathBuf,
        /// The joint, as named in the file.
        joint: String,
        /// The key (or keys) at fault (`l1_mm`, `h_mm`, `name`).
        key: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The profile calibrates no joint.
    #[error("profile {path}: joints: the list is empty (a profile calibrates at least one joint)")]
    NoJoints {
        /// The file.
        path: PathBuf,
    },
    /// A user name that cannot be a file name.
    #[error("user name {0:?} must be 1-64 characters of letters, digits, space, '-', '_' or '.'")]
    BadUser(String),
}

/// One joint's calibration as stored (degrees and millimetres: a file is an edge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointProfile {
    /// `finger.joint`.
    pub name: String,
    /// Method used (`optimal`, `ga`, `two-posture`).
    pub method: String,
    /// Link length, mm.
    pub l1_mm: f64,
    /// h1..h4, mm.
    pub h_mm: [f64; 4],
    /// r1, mm.
    pub r1_mm: f64,
    /// r2, mm.
    pub r2_mm: f64,
    /// phi, degrees.
    pub phi_deg: f64,
    /// E_max over the postures, degrees.
    pub e_max_deg: f64,
    /// RMS over the postures, degrees.
    pub e_rms_deg: f64,
    /// One residual per posture, degrees.
    pub residuals_deg: Vec<f64>,
    /// Block angles of the postures, degrees.
    pub postures_theta_deg: Vec<f64>,
    /// Combined alpha of each posture, degrees.
    pub postures_alpha_deg: Vec<f64>,
    /// Range of each h that fits equally well, mm.
    pub h_range_mm: [(f64, f64); 4],
    /// Certified optimality gap, degrees (`optimal` only).
    pub certified_gap_deg: Option<f64>,
}

impl JointProfile {
    /// From the calibration engine's report.
    pub fn from_calibration(c: &JointCalibration) -> JointProfile {
        JointProfile {
            name: c.name.clone(),
            method: c.method.to_owned(),
            l1_mm: c.geometry.l1_mm,
            h_mm: c.geometry.h_mm,
            r1_mm: c.identifiable.r1_mm,
            r2_mm: c.identifiable.r2_mm,
            phi_deg: c.identifiable.phi.deg(),
            e_max_deg: c.e_max.deg(),
            e_rms_deg: c.e_rms.deg(),
            residuals_deg: c.residuals.iter().map(|r| r.deg()).collect(),
            postures_theta_deg: c.postures.iter().map(|p| p.theta.deg()).collect(),
            postures_alpha_deg: c.postures.iter().map(|p| p.alpha.deg()).collect(),
            h_range_mm: c.h_range_mm,
            certified_gap_deg: c.certificate.map(|k| k.gap.deg()),
        }
    }

    /// The geometry to measure with.
    pub fn geometry(&self) -> Geometry {
        Geometry::new(self.l1_mm, self.h_mm)
    }
}

/// A calibration profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// [`PROFILE_VERSION`].
    pub profile_version: u32,
    /// Who wore the glove.
    pub user: String,
    /// Device id (hex) from the handshake.
    pub device_id: String,
    /// Device firmware `major.minor.patch`.
    pub firmware: String,
    /// exoglove version that made the profile.
    pub software_version: String,
    /// When, RFC 3339 UTC.
    pub created: String,
    /// The glove description's name.
    pub glove: String,
    /// Per-joint calibrations, in description order.
    pub joints: Vec<JointProfile>,
    /// Phalanx lengths by finger and phalanx, mm, where a finger is complete.
    pub phalanx_mm: exoglove_publish::PhalanxMmJson,
}

/// How far a profile's `l1_mm` may differ from the glove description's
/// (rounding in the JSON text only), mm.
pub const L1_TOLERANCE_MM: f64 = 1e-6;

/// A model error's message without its leading `joint: `, which the
/// profile error already names.
fn model_reason(e: &exoglove_core::ModelError, joint: &str) -> String {
    let text = e.to_string();
    text.strip_prefix(&format!("{joint}: "))
        .map_or_else(|| text.clone(), str::to_owned)
}

/// Formats a device id as in profiles and messages.
pub fn device_id_hex(id: u64) -> String {
    format!("{id:016x}")
}

impl Profile {
    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&JointProfile> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Reads and checks a profile file (version).
    pub fn load(path: &Path) -> Result<Profile, ProfileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ProfileError::Io {
            path: path.to_owned(),
            source,
        })?;
        Profile::from_json_str(&text, path)
    }

    /// Parses profile JSON; `path` only names the source in errors. A key
    /// twice in one object is an error ([`ProfileError::DuplicateKey`]),
    /// not the last one silently taken.
    pub fn from_json_str(text: &str, path: &Path) -> Result<Profile, ProfileError> {
        use exoglove_haptics::json::{JsonError, parse_unique_str};
        // Check the version before the shape, so a future format says so.
        let v = parse_unique_str(text).map_err(|e| match e {
            JsonError::DuplicateKey {
                key,
                at,
                line,
                column,
            } => ProfileError::DuplicateKey {
                path: path.to_owned(),
                key,
                at,
                line,
                column,
            },
            e => ProfileError::Parse {
                path: path.to_owned(),
                message: e.to_string(),
            },
        })?;
        let found = v
            .get("profile_version")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| ProfileError::Parse {
                path: path.to_owned(),
                message: "missing profile_version".into(),
            })?;
        if found != u64::from(PROFILE_VERSION) {
            return Err(ProfileError::Version {
                path: path.to_owned(),
                found: u32::try_from(found).unwrap_or(u32::MAX),
                supported: PROFILE_VERSION,
            });
        }
        let p: Profile = serde_json::from_value(v).map_err(|e| ProfileError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        p.check_joints(path)?;
        Ok(p)
    }

    /// Checks what a profile must be to measure with: at least one joint,
    /// no joint twice, and every joint's geometry a linkage that satisfies
    /// the paper's Eqs 7-10 (a calibration never returns one that does not;
    /// a joint that breaks them would publish `ok: false` on every sample).
    pub fn check_joints(&self, path: &Path) -> Result<(), ProfileError> {
        if self.joints.is_empty() {
            return Err(ProfileError::NoJoints {
                path: path.to_owned(),
            });
        }
        let bad = |joint: &JointProfile, key, reason: String| ProfileError::Joint {
            path: path.to_owned(),
            joint: joint.name.clone(),
            key,
            reason,
        };
        for (i, j) in self.joints.iter().enumerate() {
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                return Err(bad(j, "name", "appears twice in joints".into()));
            }
            let g = j.geometry();
            if let Err(e) = g.validate(&j.name) {
                let key = match &e {
                    exoglove_core::ModelError::InvalidLength { quantity: "l1", .. } => "l1_mm",
                    _ => "h_mm",
                };
                return Err(bad(j, key, model_reason(&e, &j.name)));
            }
            if let Err(e) = exoglove_core::JointModel::new(j.name.clone(), &g) {
                return Err(bad(j, "l1_mm, h_mm", model_reason(&e, &j.name)));
            }
            let report = exoglove_core::ConstraintReport::of(&g);
            if let Some((c, margin_mm)) = report.violations().next() {
                let key = match c {
                    exoglove_core::Constraint::Eq7 | exoglove_core::Constraint::Eq8 => {
                        "l1_mm, h_mm"
                    }
                    _ => "h_mm",
                };
                return Err(bad(
                    j,
                    key,
                    format!(
                        "l1 = {} mm, h = {:?} mm breaks {c} by {:.4} mm",
                        j.l1_mm, j.h_mm, -margin_mm
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Errors unless the profile fits the glove description `desc`: every
    /// joint is one of the glove's, with the glove's link length `l1`
    /// (calibration solves h for the glove's l1; a profile with another l1
    /// would measure another linkage).
    pub fn check_glove(
        &self,
        path: &Path,
        desc: &exoglove_glove::GloveDescription,
    ) -> Result<(), ProfileError> {
        for j in &self.joints {
            let Some(spec) = desc.joint(&j.name) else {
                return Err(ProfileError::Joint {
                    path: path.to_owned(),
                    joint: j.name.clone(),
                    key: "name",
                    reason: format!("is not a joint of the glove description {:?}", desc.name),
                });
            };
            let glove_l1_mm = spec.nominal.l1_mm;
            if (j.l1_mm - glove_l1_mm).abs() > L1_TOLERANCE_MM {
                return Err(ProfileError::Joint {
                    path: path.to_owned(),
                    joint: j.name.clone(),
                    key: "l1_mm",
                    reason: format!(
                        "{} mm, but the glove description's link is {glove_l1_mm} mm (a profile of another glove?)",
                        j.l1_mm
                    ),
                });
            }
        }
        Ok(())
    }

    /// Errors unless the profile was made on `device_id`.
    pub fn check_device(&self, path: &Path, device_id: u64) -> Result<(), ProfileError> {
        let device = device_id_hex(device_id);
        if self.device_id != device {
            return Err(ProfileError::WrongDevice {
                path: path.to_owned(),
                profile_device: self.device_id.clone(),
                device,
            });
        }
        Ok(())
    }

    /// Writes the profile to `path` atomically (replacing a file there).
    pub fn save(&self, path: &Path) -> Result<(), ProfileError> {
        let tmp = self.write_temp(path)?;
        tmp.persist(path).map_err(|e| ProfileError::Io {
            path: path.to_owned(),
            source: e.error,
        })?;
        Ok(())
    }

    /// Writes the profile to `path` atomically and only if no file is there:
    /// `Ok(false)` (nothing written) when one is.
    pub fn save_new(&self, path: &Path) -> Result<bool, ProfileError> {
        let tmp = self.write_temp(path)?;
        match tmp.persist_noclobber(path) {
            Ok(_) => Ok(true),
            Err(e) if e.error.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
            Err(e) => Err(ProfileError::Io {
                path: path.to_owned(),
                source: e.error,
            }),
        }
    }

    /// The profile's text in a synced temporary file beside `path`.
    fn write_temp(&self, path: &Path) -> Result<tempfile::NamedTempFile, ProfileError> {
        let io = |source| ProfileError::Io {
            path: path.to_owned(),
            source,
        };
        let dir = path.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(io)?;
        let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(io)?;
        let text = serde_json::to_string_pretty(self).map_err(|e| ProfileError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        tmp.write_all(text.as_bytes()).map_err(io)?;
        tmp.write_all(b"\n").map_err(io)?;
        tmp.as_file().sync_all().map_err(io)?;
        Ok(tmp)
    }
}

/// Where profiles live: `<data dir>/profiles/<user>/`, one file per wearing
/// (named by the time it was saved, to the nanosecond) plus `latest.json`.
#[derive(Debug, Clone)]
pub struct ProfileStore {
    root: PathBuf,
    /// One of two gloves of each user ([`ProfileStore::with_hand`]).
    hand: Option<String>,
}

/// Checks that `user` can name a profile directory.
pub fn valid_user(user: &str) -> Result<(), ProfileError> {
    let ok = !user.is_empty()
        && user.len() <= 64
        && user != "."
        && user != ".."
        && user
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | ' '));
    if ok {
        Ok(())
    } else {
        Err(ProfileError::BadUser(user.to_owned()))
    }
}

impl ProfileStore {
    /// The store at `root` (a `--profile-dir`), or else `$EXOGLOVE_DATA_DIR`,
    /// or else the platform data directory (`~/.local/share/exoglove` on Linux).
    pub fn new(root: Option<PathBuf>) -> ProfileStore {
        let root = root
            .or_else(|| std::env::var_os("EXOGLOVE_DATA_DIR").map(PathBuf::from))
            .or_else(|| {
                directories::ProjectDirs::from("org", "exoglove", "exoglove")
                    .map(|d| d.data_dir().to_owned())
            })
            .unwrap_or_else(|| PathBuf::from(".exoglove"));
        ProfileStore { root, hand: None }
    }

    /// This store for one of two gloves of a user (`left`, `right` or a
    /// device's name): its profiles live in `profiles/USER/hands/HAND/`, so
    /// two gloves of one user never overwrite each other's profile.
    /// [`ProfileStore::hands`] lists a user's hands.
    pub fn with_hand(mut self, hand: &str) -> Result<ProfileStore, ProfileError> {
        valid_user(hand)?;
        self.hand = Some(hand.to_owned());
        Ok(self)
    }

    /// This store for the glove of `hand` of a two-glove user
    /// (`profiles/USER/hands/left/`), as [`ProfileStore::with_hand`] names it.
    pub fn for_hand(mut self, hand: exoglove_core::Hand) -> ProfileStore {
        self.hand = Some(hand.as_str().to_owned());
        self
    }

    /// The hand of this store ([`ProfileStore::with_hand`]).
    pub fn hand(&self) -> Option<&str> {
        self.hand.as_deref()
    }

    /// The hands with profiles of `user` (`profiles/USER/hands/HAND/`),
    /// sorted; none when the user has only one-glove profiles.
    pub fn hands(&self, user: &str) -> Result<Vec<String>, ProfileError> {
        valid_user(user)?;
        let dir = self.root.join("profiles").join(user).join("hands");
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => return Err(ProfileError::Io { path: dir, source }),
        };
        let mut hands = Vec::new();
        for e in entries {
            let e = e.map_err(|source| ProfileError::Io {
                path: dir.clone(),
                source,
            })?;
            let name = e.file_name().to_string_lossy().into_owned();
            if e.path().is_dir() && valid_user(&name).is_ok() {
                hands.push(name);
            }
        }
        hands.sort();
        Ok(hands)
    }

    /// The root directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Saves `profile` for its user; returns the path of the wearing's file.
    ///
    /// The file is named by the time of saving to the nanosecond
    /// (`2025-11-20T10-00-00.123456789Z.json`) and created exclusively:
    /// should another save have taken the name (two calibrations at once),
    /// a counter is appended (`...Z-1.json`, `...Z-2.json`) until a name is
    /// free, so no wearing ever replaces another. `latest.json` is then
    /// replaced atomically (the last save wins).
    pub fn save(&self, profile: &Profile) -> Result<PathBuf, ProfileError> {
        valid_user(&profile.user)?;
        let dir = self.user_dir(&profile.user);
        let stamp: String = humantime::format_rfc3339_nanos(std::time::SystemTime::now())
            .to_string()
            .chars()
            .map(|c| if c == ':' { '-' } else { c })
            .collect();
        let mut n = 0u32;
        let path = loop {
            let name = if n == 0 {
                format!("{stamp}.json")
            } else {
                format!("{stamp}-{n}.json")
            };
            let path = dir.join(name);
            if profile.save_new(&path)? {
                break path;
            }
            n = n.checked_add(1).ok_or_else(|| ProfileError::Io {
                path: path.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "no free file name for this wearing",
                ),
            })?;
        };
        profile.save(&dir.join("latest.json"))?;
        Ok(path)
    }

    /// The directory of `user`'s profiles (not checked).
    fn user_dir(&self, user: &str) -> PathBuf {
        let dir = self.root.join("profiles").join(user);
        match &self.hand {
            Some(h) => dir.join("hands").join(h),
            None => dir,
        }
    }

    /// Checks, before any work, that profiles of `user` can be saved here:
    /// the user name is valid and the directory can be created and written
    /// (a file is created and removed in it). Errors name the directory.
    pub fn check_writable(&self, user: &str) -> Result<(), ProfileError> {
        valid_user(user)?;
        let dir = self.user_dir(user);
        let io = |source| ProfileError::Io {
            path: dir.clone(),
            source,
        };
        std::fs::create_dir_all(&dir).map_err(io)?;
        let probe = tempfile::NamedTempFile::new_in(&dir).map_err(io)?;
        let mut f = probe.as_file();
        f.write_all(&[0u8; 4096]).map_err(io)?;
        f.sync_all().map_err(io)?;
        probe.close().map_err(io)?;
        Ok(())
    }

    /// The latest profile of `user`.
    pub fn latest(&self, user: &str) -> Result<(PathBuf, Profile), ProfileError> {
        valid_user(user)?;
        let dir = self.user_dir(user);
        let path = dir.join("latest.json");
        if !path.exists() {
            return Err(ProfileError::NotFound {
                user: user.to_owned(),
                dir,
            });
        }
        let p = Profile::load(&path)?;
        Ok((path, p))
    }

    /// The users with a profile directory, sorted (an absent store has none).
    pub fn users(&self) -> Result<Vec<String>, ProfileError> {
        let dir = self.root.join("profiles");
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
            Err(source) => return Err(ProfileError::Io { path: dir, source }),
        };
        let mut users = Vec::new();
        for e in entries {
            let e = e.map_err(|source| ProfileError::Io {
                path: dir.clone(),
                source,
            })?;
            let name = e.file_name().to_string_lossy().into_owned();
            if e.path().is_dir() && valid_user(&name).is_ok() {
                users.push(name);
            }
        }
        users.sort();
        Ok(users)
    }

    /// Every wearing of `user` (the timestamped files, oldest first; not
    /// `latest.json`, which repeats the newest).
    pub fn history(&self, user: &str) -> Result<Vec<PathBuf>, ProfileError> {
        valid_user(user)?;
        let dir = self.user_dir(user);
        let entries = std::fs::read_dir(&dir).map_err(|source| match source.kind() {
            std::io::ErrorKind::NotFound => ProfileError::NotFound {
                user: user.to_owned(),
                dir: dir.clone(),
            },
            _ => ProfileError::Io {
                path: dir.clone(),
                source,
            },
        })?;
        let mut files = Vec::new();
        for e in entries {
            let path = e
                .map_err(|source| ProfileError::Io {
                    path: dir.clone(),
                    source,
                })?
                .path();
            let is_json = path.extension().is_some_and(|x| x == "json");
            let is_latest = path.file_name().is_some_and(|n| n == "latest.json");
            if is_json && !is_latest {
                files.push(path);
            }
        }
        // The names are RFC 3339 stamps: lexical order is time order.
        files.sort();
        Ok(files)
    }
}

/// Now, RFC 3339 UTC to the second.
pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use exoglove_core::Hand;

    #[test]
    fn a_hand_keys_the_store_as_its_name_does() {
        let root = PathBuf::from("/profiles-root");
        for hand in Hand::ALL {
            let typed = ProfileStore::new(Some(root.clone())).for_hand(hand);
            let named = ProfileStore::new(Some(root.clone()))
                .with_hand(hand.as_str())
                .unwrap();
            assert_eq!(typed.hand(), named.hand());
            assert_eq!(typed.hand(), Some(hand.as_str()));
        }
    }
}
