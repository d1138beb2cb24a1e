//! What the profile store holds, as documents (`exoglove profiles`): one row
//! per user with the latest wearing (and one per hand of a user with two
//! gloves), or one user's wearings and latest profile.

use crate::error::Result;
use exoglove_live::profile::{Profile, ProfileStore};
use serde::Serialize;

/// One user's (or one hand's) profiles.
#[derive(Debug, Clone, Serialize)]
pub struct UserRow {
    /// The user.
    pub user: String,
    /// The hand, for one of two gloves (absent for a one-glove profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand: Option<String>,
    /// How many wearings.
    pub wearings: usize,
    /// The latest wearing, when it could be read.
    pub latest: Option<Latest>,
    /// Why the latest profile could not be read, if it could not.
    pub error: Option<String>,
}

/// The latest wearing of a row.
#[derive(Debug, Clone, Serialize)]
pub struct Latest {
    /// Its file.
    pub path: String,
    /// When it was made.
    pub created: String,
    /// The device it was made on.
    pub device_id: String,
    /// The glove description's name.
    pub glove: String,
    /// Joints calibrated.
    pub joints: usize,
    /// The largest E_max over the joints, deg.
    pub worst_e_max_deg: f64,
}

/// One wearing of a user.
#[derive(Debug, Clone, Serialize)]
pub struct Wearing {
    /// Its file.
    pub path: String,
    /// When it was made (`None`: unreadable).
    pub created: Option<String>,
    /// The largest E_max over its joints, deg.
    pub worst_e_max_deg: Option<f64>,
    /// Why it could not be read.
    pub error: Option<String>,
}

/// One user's wearings and latest profile.
#[derive(Debug, Clone, Serialize)]
pub struct UserDetail {
    /// The user.
    pub user: String,
    /// The hand, for one of two gloves (absent for a one-glove profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand: Option<String>,
    /// The store's root.
    pub root: String,
    /// Every wearing, oldest first.
    pub wearings: Vec<Wearing>,
    /// The latest profile.
    pub latest: Profile,
    /// Its file.
    #[serde(skip)]
    pub latest_path: String,
}

fn worst(p: &Profile) -> f64 {
    p.joints.iter().map(|j| j.e_max_deg).fold(0.0, f64::max)
}

/// Every user of `store`: a row per user, and one per hand of a user with
/// two gloves (a user with two gloves' profiles only has no one-glove row).
pub fn users(store: &ProfileStore) -> Result<Vec<UserRow>> {
    let mut users = Vec::new();
    for user in store.users()? {
        let hands = store.hands(&user)?;
        let hands_only = !hands.is_empty() && store.history(&user).is_ok_and(|h| h.is_empty());
        if !hands_only {
            users.push(row(store, &user, None)?);
        }
        for h in hands {
            users.push(row(&store.clone().with_hand(&h)?, &user, Some(h))?);
        }
    }
    Ok(users)
}

/// One row: `user`'s profiles in `store` (`hand`: its hand).
fn row(store: &ProfileStore, user: &str, hand: Option<String>) -> Result<UserRow> {
    let user = user.to_owned();
    let wearings = store.history(&user)?.len();
    let (latest, error) = match store.latest(&user) {
        Ok((path, p)) => (
            Some(Latest {
                path: path.display().to_string(),
                worst_e_max_deg: worst(&p),
                created: p.created,
                device_id: p.device_id,
                glove: p.glove,
                joints: p.joints.len(),
            }),
            None,
        ),
        Err(e) => (None, Some(e.to_string())),
    };
    Ok(UserRow {
        user,
        hand,
        wearings,
        latest,
        error,
    })
}

/// `user`'s wearings (each read, or why not) and latest profile in `store`.
pub fn user(store: &ProfileStore, user: &str) -> Result<UserDetail> {
    let (path, latest) = store.latest(user)?;
    let wearings = store
        .history(user)?
        .into_iter()
        .map(|p| match Profile::load(&p) {
            Ok(w) => Wearing {
                path: p.display().to_string(),
                worst_e_max_deg: Some(worst(&w)),
                created: Some(w.created),
                error: None,
            },
            Err(e) => Wearing {
                path: p.display().to_string(),
                created: None,
                worst_e_max_deg: None,
                error: Some(e.to_string()),
            },
        })
        .collect();
    Ok(UserDetail {
        user: user.to_owned(),
        hand: store.hand().map(str::to_owned),
        root: store.root().display().to_string(),
        wearings,
        latest,
        latest_path: path.display().to_string(),
    })
}
