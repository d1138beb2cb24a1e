//! `exoglove profiles`: the calibration profiles on this machine. Without a
//! user: one line per user with the latest wearing, and one per hand of a
//! user with two gloves (`ada (left)`). With `--user`: that user's wearings,
//! oldest first, and the latest one joint by joint (with `--hand`: that
//! hand's).

use crate::out;
use anyhow::Result;
use clap::Args;
use exoglove_runtime::{Profile, ProfileStore};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `exoglove profiles`.
#[derive(Debug, Args)]
pub struct ProfilesArgs {
    /// Show this user's wearings and latest profile.
    #[arg(long, value_name = "NAME")]
    pub user: Option<String>,
    /// With --user: the profiles of this hand of the user's two gloves.
    #[arg(long, value_name = "HAND", requires = "user")]
    pub hand: Option<String>,
    /// Where profiles live (default: $EXOGLOVE_DATA_DIR or the platform data directory).
    #[arg(long, value_name = "DIR")]
    pub profile_dir: Option<PathBuf>,
    /// Machine-readable output (unit-suffixed keys).
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct UserOut {
    user: String,
    /// The hand, for one of two gloves (absent for a one-glove profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    hand: Option<String>,
    wearings: usize,
    latest: Option<LatestOut>,
    /// Why the latest profile could not be read, if it could not.
    error: Option<String>,
}

#[derive(Serialize)]
struct LatestOut {
    path: String,
    created: String,
    device_id: String,
    glove: String,
    joints: usize,
    /// The largest E_max over the joints, deg.
    worst_e_max_deg: f64,
}

#[derive(Serialize)]
struct WearingOut {
    path: String,
    created: Option<String>,
    worst_e_max_deg: Option<f64>,
    error: Option<String>,
}

#[derive(Serialize)]
struct UserDetailOut {
    user: String,
    /// The hand, for one of two gloves (absent for a one-glove profile).
    #[serde(skip_serializing_if = "Option::is_none")]
    hand: Option<String>,
    root: String,
    wearings: Vec<WearingOut>,
    latest: Profile,
}

fn worst(p: &Profile) -> f64 {
    p.joints.iter().map(|j| j.e_max_deg).fold(0.0, f64::max)
}

/// Runs `exoglove profiles`.
pub fn run(args: &ProfilesArgs) -> Result<()> {
    let store = ProfileStore::new(args.profile_dir.clone());
    match (&args.user, &args.hand) {
        (None, _) => list(&store, args.json),
        (Some(user), None) => show(&store, user, args.json),
        (Some(user), Some(hand)) => show(&store.with_hand(hand)?, user, args.json),
    }
}

fn list(store: &ProfileStore, json: bool) -> Result<()> {
    let mut users = Vec::new();
    for user in store.users()? {
        let hands = store.hands(&user)?;
        // A user with two gloves' profiles only has no one-glove row.
        let hands_only = !hands.is_empty() && store.history(&user).is_ok_and(|h| h.is_empty());
        if !hands_only {
            users.push(row(store, &user, None)?);
        }
        for h in hands {
            users.push(row(&store.clone().with_hand(&h)?, &user, Some(h))?);
        }
    }
    if json {
        return out::json(&users);
    }
    render_list(store, &users)
}

/// One row of the list: `user`'s profiles in `store` (`hand`: its hand).
fn row(store: &ProfileStore, user: &str, hand: Option<String>) -> Result<UserOut> {
    let user = user.to_owned();
    let wearings = store.history(&user)?.len();
    let (latest, error) = match store.latest(&user) {
        Ok((path, p)) => (
            Some(LatestOut {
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
    Ok(UserOut {
        user,
        hand,
        wearings,
        latest,
        error,
    })
}

fn render_list(store: &ProfileStore, users: &[UserOut]) -> Result<()> {
    if users.is_empty() {
        return out::line(&format!(
            "no profiles in {} (make one: exoglove calibrate --device DEVICE --user NAME)",
            store.root().display()
        ));
    }
    let mut t = format!(
        "profiles in {}\n{:<20} {:>8}  {:<20} {:<16} {:>6} {:>14}",
        store.root().display(),
        "user",
        "wearings",
        "latest",
        "device",
        "joints",
        "worst E_max"
    );
    for u in users {
        let name = match &u.hand {
            Some(h) => format!("{} ({h})", u.user),
            None => u.user.clone(),
        };
        match &u.latest {
            Some(l) => {
                t += &format!(
                    "\n{:<20} {:>8}  {:<20} {:<16} {:>6} {:>12.3} deg",
                    name, u.wearings, l.created, l.device_id, l.joints, l.worst_e_max_deg
                );
            }
            None => {
                t += &format!(
                    "\n{:<20} {:>8}  unreadable: {}",
                    name,
                    u.wearings,
                    u.error.as_deref().unwrap_or("?")
                );
            }
        }
    }
    out::line(&t)
}

fn show(store: &ProfileStore, user: &str, json: bool) -> Result<()> {
    let (path, latest) = store.latest(user)?;
    let wearings: Vec<WearingOut> = store
        .history(user)?
        .into_iter()
        .map(|p| match Profile::load(&p) {
            Ok(w) => WearingOut {
                path: p.display().to_string(),
                worst_e_max_deg: Some(worst(&w)),
                created: Some(w.created),
                error: None,
            },
            Err(e) => WearingOut {
                path: p.display().to_string(),
                created: None,
                worst_e_max_deg: None,
                error: Some(e.to_string()),
            },
        })
        .collect();
    if json {
        return out::json(&UserDetailOut {
            user: user.to_owned(),
            hand: store.hand().map(str::to_owned),
            root: store.root().display().to_string(),
            wearings,
            latest,
        });
    }
    let who = match store.hand() {
        Some(h) => format!("{user} ({h})"),
        None => user.to_owned(),
    };
    let mut t = format!(
        "{who}: {} wearing(s); latest {} ({}), device {}, glove {}",
        wearings.len(),
        latest.created,
        path.display(),
        latest.device_id,
        latest.glove
    );
    t += &format!(
        "\n{:<11} {:<11} {:>8} {:>8} {:>8} {:>8} {:>9} {:>9}",
        "joint", "method", "h1_mm", "h2_mm", "h3_mm", "h4_mm", "E_max_deg", "rms_deg"
    );
    for j in &latest.joints {
        t += &format!(
            "\n{:<11} {:<11} {:>8.4} {:>8.4} {:>8.4} {:>8.4} {:>9.3} {:>9.3}",
            j.name, j.method, j.h_mm[0], j.h_mm[1], j.h_mm[2], j.h_mm[3], j.e_max_deg, j.e_rms_deg
        );
    }
    for (finger, m) in &latest.phalanx_mm {
        let parts: Vec<String> = m.iter().map(|(k, v)| format!("{k} {v:.2}")).collect();
        t += &format!("\nphalanges {finger}: {} mm", parts.join(", "));
    }
    if wearings.len() > 1 {
        t += "\nwearings (oldest first):";
        for w in &wearings {
            t += &match (&w.created, w.worst_e_max_deg, &w.error) {
                (Some(c), Some(e), _) => format!("\n  {c}  worst E_max {e:.3} deg  {}", w.path),
                (_, _, Some(err)) => format!("\n  unreadable: {err}"),
                _ => String::new(),
            };
        }
    }
    out::line(&t)
}
