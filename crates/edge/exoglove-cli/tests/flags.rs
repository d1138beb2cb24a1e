//! Flag spellings across subcommands: the canonical names carry their unit
//! (`--placement-sd-deg`, `--theta-deg`, `--l1-mm`, ...); the old spellings
//! still work as hidden aliases and give the same result.

mod support;

use support::{bad_input, ok};

#[test]
fn sim_noise_flags_old_and_new_give_the_same_result() {
    // sim runs until stopped, so compare what it says about a bad value:
    // the same one-line error, naming the canonical flag, for both spellings.
    for (new, old) in [
        ("--placement-sd-deg", "--placement"),
        ("--sensor-sd-deg", "--sensor-noise"),
    ] {
        let e_new = bad_input(&["sim", new, "-1"]);
        let e_old = bad_input(&["sim", old, "-1"]);
        assert_eq!(e_new, e_old);
        assert!(e_new.contains(new), "{e_new}");
    }
    let help = ok(&["sim", "--help"]);
    for flag in [
        "--placement-sd-deg",
        "--sensor-sd-deg",
        "--theta-deg",
        "--period-s",
        "--duration-s",
    ] {
        assert!(help.contains(flag), "{flag}: {help}");
    }
    assert!(!help.contains("--sensor-noise"), "{help}");
}

#[test]
fn model_flags_old_and_new_give_the_same_result() {
    let h = "22.4364,7.0564,24.9915,10.5156";
    let new = ok(&[
        "model",
        "--l1-mm",
        "30",
        "--h-mm",
        h,
        "--alpha-deg",
        "60",
        "--json",
    ]);
    let old = ok(&["model", "--l1", "30", "--h", h, "--alpha", "60", "--json"]);
    assert_eq!(new, old);
    let new = ok(&[
        "model",
        "--l1-mm",
        "30",
        "--h-mm",
        h,
        "--table",
        "--step-deg",
        "15",
        "--json",
    ]);
    let old = ok(&[
        "model", "--l1", "30", "--h", h, "--table", "--step", "15", "--json",
    ]);
    assert_eq!(new, old);
    let new = ok(&["model", "--l1-mm", "30", "--h-mm", h, "--theta-deg", "40"]);
    let old = ok(&["model", "--l1", "30", "--h", h, "--theta", "40"]);
    assert_eq!(new, old);
}
