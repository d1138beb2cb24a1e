//! `exoglove profiles`: the calibration profiles on this machine. Without a
//! user: one line per user with the latest wearing, and one per hand of a
//! user with two gloves (`ada (left)`). With `--user`: that user's wearings,
//! oldest first, and the latest one joint by joint (with `--hand`: that
//! hand's).

use crate::out;
use anyhow::Result;
use clap::Args;
use exoglove_runtime::{ProfileStore, profiles};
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
    let users = profiles::users(store)?;
    if json {
        return out::json(&users);
    }
    render_list(store, &users)
}

fn render_list(store: &ProfileStore, users: &[profiles::UserRow]) -> Result<()> {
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
    let d = profiles::user(store, user)?;
    if json {
        return out::json(&d);
    }
    let (wearings, latest) = (&d.wearings, &d.latest);
    let who = match store.hand() {
        Some(h) => format!("{user} ({h})"),
        None => user.to_owned(),
    };
    let mut t = format!(
        "{who}: {} wearing(s); latest {} ({}), device {}, glove {}",
        wearings.len(),
        latest.created,
        d.latest_path,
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
        for w in wearings {
            t += &match (&w.created, w.worst_e_max_deg, &w.error) {
                (Some(c), Some(e), _) => format!("\n  {c}  worst E_max {e:.3} deg  {}", w.path),
                (_, _, Some(err)) => format!("\n  unreadable: {err}"),
                _ => String::new(),
            };
        }
    }
    out::line(&t)
}
