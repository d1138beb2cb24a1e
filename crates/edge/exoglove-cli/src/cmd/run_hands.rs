//! Two gloves in one `exoglove run` (`--hands FILE`, `demo --hands 2`):
//! each hand runs the whole single-glove path (its own device, glove
//! description, calibration, pipeline) on its own thread; its streams name
//! every joint with the hand first (`left.index.pip`), its recording is
//! `FILE.<hand>.csv`, and its profiles are keyed by user and hand.
//!
//! todo: the dashboard serves the first hand only (the second runs with
//! `--no-web`); `exoglove calibrate --device` has no hand yet (a two-glove
//! user's profiles are saved from the dashboard's wizard of the first hand,
//! or placed in `profiles/USER/hands/HAND/`).

use super::run::RunArgs;
use anyhow::{Context, Result, bail};
use clap::Args;
use exoglove_glove::{GloveDescription, Handedness};
use exoglove_live::ProfileStore;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Options of `exoglove run` for two gloves.
#[derive(Debug, Args, Clone, Default)]
pub struct HandsArgs {
    /// Two gloves in one run: a TOML file with one `[[hand]]` table per glove,
    /// each with `hand` ("left" or "right": the glove's handedness, the
    /// streams' prefix, the profile's key), `device` and optionally `glove`
    /// (its description). Replaces --device and --glove.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["device", "glove", "profile"])]
    pub hands: Option<PathBuf>,
    /// The hands to run, when given in code (`demo --hands 2`).
    #[arg(skip)]
    pub entries: Vec<HandEntry>,
    /// Set on each hand's own run: which hand it is.
    #[arg(skip)]
    pub this_hand: Option<Handedness>,
}

/// One glove of a two-glove run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandEntry {
    /// `left` or `right`.
    pub hand: Handedness,
    /// The glove (as `--device`).
    pub device: String,
    /// Its description (as `--glove`); default: the shipped one.
    #[serde(default)]
    pub glove: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandsFile {
    hand: Vec<HandEntry>,
}

/// `left` or `right`.
pub fn hand_name(h: Handedness) -> &'static str {
    match h {
        Handedness::Left => "left",
        Handedness::Right => "right",
    }
}

/// The hands of `path`: two, one of each.
pub fn read_hands(path: &Path) -> Result<Vec<HandEntry>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--hands: cannot read {}", path.display()))?;
    let file: HandsFile =
        toml::from_str(&text).with_context(|| format!("--hands {}", path.display()))?;
    check_hands(&file.hand).with_context(|| format!("--hands {}", path.display()))?;
    Ok(file.hand)
}

fn check_hands(hands: &[HandEntry]) -> Result<()> {
    if hands.len() != 2 || hands[0].hand == hands[1].hand {
        bail!(
            "needs two [[hand]] tables, one with hand = \"left\" and one with hand = \"right\" (got {})",
            hands
                .iter()
                .map(|h| hand_name(h.hand))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// `path` with the hand before its extension: `s.csv` -> `s.left.csv`.
fn per_hand(path: &Path, hand: &str) -> PathBuf {
    match (path.file_stem(), path.extension()) {
        (Some(stem), Some(ext)) => path.with_file_name(format!(
            "{}.{hand}.{}",
            stem.to_string_lossy(),
            ext.to_string_lossy()
        )),
        _ => PathBuf::from(format!("{}.{hand}", path.display())),
    }
}

/// With `--hands` (or hands given in code): runs both and returns `Some`
/// with how it went; `None` for a one-glove run.
pub fn dispatch(args: &RunArgs) -> Option<Result<()>> {
    if args.hands.this_hand.is_some() {
        return None;
    }
    let hands = match (&args.hands.hands, args.hands.entries.is_empty()) {
        (Some(p), _) => match read_hands(p) {
            Ok(h) => h,
            Err(e) => return Some(Err(e)),
        },
        (None, false) => args.hands.entries.clone(),
        (None, true) => {
            if args.device.is_empty() {
                return Some(Err(anyhow::anyhow!(
                    "--device is required (or --hands FILE for two gloves)"
                )));
            }
            return None;
        }
    };
    if let Err(e) = check_hands(&hands) {
        return Some(Err(e));
    }
    Some(run_both(args, &hands))
}

fn run_both(args: &RunArgs, hands: &[HandEntry]) -> Result<()> {
    // todo: route application commands to either hand (`left.index.pip`).
    // Until then both hands would bind the one command port: refused here,
    // naming the flag, rather than half-started.
    if args.haptics.haptics_in.is_some() || args.haptics.osc_in.is_some() {
        bail!("--haptics-in and --osc-in take one glove; with --hands they are not supported yet");
    }
    let subs: Vec<RunArgs> = hands
        .iter()
        .enumerate()
        .map(|(i, h)| {
            let name = hand_name(h.hand);
            let mut a = args.clone();
            a.device = h.device.clone();
            a.glove = h.glove.clone();
            a.hands = HandsArgs {
                this_hand: Some(h.hand),
                ..HandsArgs::default()
            };
            a.record = args.record.as_deref().map(|p| per_hand(p, name));
            a.seed = args.seed.wrapping_add(i as u64);
            // todo: both hands on one dashboard.
            a.no_web = args.no_web || i > 0;
            a
        })
        .collect();
    let results: Vec<(Handedness, Result<()>)> = std::thread::scope(|s| {
        let running: Vec<_> = subs
            .iter()
            .map(|a| (a.hands.this_hand, s.spawn(|| super::run::run(a))))
            .collect();
        running
            .into_iter()
            .map(|(h, t)| {
                let r = t
                    .join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("the hand's thread panicked")));
                (h.unwrap_or(Handedness::Right), r)
            })
            .collect()
    });
    let mut first_err = None;
    for (h, r) in results {
        if let Err(e) = r {
            eprintln!("error: {} hand: {e:#}", hand_name(h));
            first_err.get_or_insert(e.context(format!("{} hand", hand_name(h))));
        }
    }
    first_err.map_or(Ok(()), Err)
}

/// The glove description of this run, with the hand of a two-glove run.
pub fn glove_for(args: &RunArgs, mut desc: GloveDescription) -> GloveDescription {
    if let Some(h) = args.hands.this_hand {
        desc.handedness = h;
    }
    desc
}

/// The profile store of this run: keyed by hand in a two-glove run.
pub fn store(args: &RunArgs) -> Result<ProfileStore> {
    let store = ProfileStore::new(args.profile_dir.clone());
    Ok(match args.hands.this_hand {
        Some(h) => store.with_hand(hand_name(h))?,
        None => store,
    })
}

/// The streams' joint-name prefix: the hand, in a two-glove run.
pub fn prefix(args: &RunArgs) -> Option<&'static str> {
    args.hands.this_hand.map(hand_name)
}
