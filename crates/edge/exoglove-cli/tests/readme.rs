//! The outputs the documentation quotes, checked against the binary.
//!
//! Two conventions, in `README.md` and `docs/guide/*.md`:
//!
//! 1. **Commands in `sh` code blocks.** Every line of a ```` ```sh ```` block
//!    that starts with `exoglove model ` or `exoglove calibrate ` (not
//!    `--device`: those need a live glove) is run from the repository root
//!    and must succeed. Its comment (after ` #`) is the quoted output: every
//!    decimal number in it (`29.8698`, `+0.2476`, `0.14`) must appear in
//!    stdout to the digits shown, i.e. some number printed there rounds to
//!    it:
//!
//!    ```text
//!    exoglove model --l1 30 --h 22.4364,7.0564,24.9915,10.5156 --alpha 58.34   # theta = 29.8698 deg
//!    ```
//!
//! 2. **Tables checked against `calibrate --json`.** An HTML comment right
//!    before a Markdown table says which file each row is and which
//!    command and JSON fields (of the first joint) each checked column is;
//!    the decimal numbers of a checked cell must match its fields one for
//!    one, in order, to the digits shown:
//!
//!    ```text
//!    <!-- readme-test: calibrate --json
//!    row PIP: examples/calibration/index_pip.toml
//!    col 5: => e_max_deg, certificate.lower_bound_deg
//!    col 6: --objective lsq => e_max_deg, e_rms_deg
//!    -->
//!    | index joint | ... |
//!    ```
//!
//!    A row is found by the first word of its first cell; columns count
//!    from 1.

mod support;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The repository root: the first directory above this crate with a `Cargo.lock`.
fn repo_root() -> PathBuf {
    let mut dir = Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf();
    loop {
        if dir.join("Cargo.lock").is_file() {
            return dir;
        }
        assert!(
            dir.pop(),
            "no Cargo.lock above {}",
            env!("CARGO_MANIFEST_DIR")
        );
    }
}

/// `README.md` and every `docs/guide/*.md`, as (path relative to the root, text).
fn documents(root: &Path) -> Vec<(String, String)> {
    let mut paths = vec![root.join("README.md")];
    let mut guide: Vec<PathBuf> = std::fs::read_dir(root.join("docs/guide"))
        .expect("docs/guide")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    guide.sort();
    paths.extend(guide);
    paths
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let rel = p.strip_prefix(root).unwrap().display().to_string();
            (rel, text)
        })
        .collect()
}

/// A number written in text: its value and how many digits follow the point.
#[derive(Clone, Copy, Debug)]
struct Num {
    value: f64,
    decimals: usize,
}

impl Num {
    /// Whether `x`, rounded to this number's digits, is this number.
    fn matches(self, x: f64) -> bool {
        let half_unit = 0.5 * 10f64.powi(-i32::try_from(self.decimals).unwrap());
        (x - self.value).abs() <= half_unit * (1.0 + 1e-9)
    }
}

/// Every number in `text`, in order. A digit inside an identifier (`h1`,
/// `Eq7`) is not a number; a sign counts only where it cannot be a hyphen
/// (`Eqs 7-10` holds 7 and 10).
fn numbers(text: &str) -> Vec<Num> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            continue;
        }
        let signed = (c == b'-' || c == b'+')
            && b.get(i + 1).is_some_and(u8::is_ascii_digit)
            && (i == 0 || !b[i - 1].is_ascii_alphanumeric());
        if !(c.is_ascii_digit() || signed) {
            i += 1;
            continue;
        }
        let start = i;
        i += 1;
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        let mut decimals = 0;
        if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
            i += 1;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
                decimals += 1;
            }
        }
        if i + 1 < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if b[j] == b'-' || b[j] == b'+' {
                j += 1;
            }
            if b.get(j).is_some_and(u8::is_ascii_digit) {
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                i = j;
            }
        }
        let value: f64 = text[start..i].parse().unwrap();
        out.push(Num { value, decimals });
    }
    out
}

/// The decimal numbers of `text` (those with a point): the quoted figures.
fn quoted(text: &str) -> Vec<Num> {
    numbers(text)
        .into_iter()
        .filter(|n| n.decimals > 0)
        .collect()
}

/// A checked command line: where it is, its arguments, the figures it quotes.
struct Quote {
    at: String,
    args: Vec<String>,
    figures: Vec<Num>,
}

/// The `exoglove model` / `exoglove calibrate FILE` lines of the `sh` blocks.
fn command_quotes(path: &str, text: &str) -> Vec<Quote> {
    let mut out = Vec::new();
    let mut lang: Option<&str> = None;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("```") {
            lang = if lang.is_some() {
                None
            } else {
                Some(rest.trim())
            };
            continue;
        }
        if lang != Some("sh") {
            continue;
        }
        let Some(cmd) = t.strip_prefix("exoglove ") else {
            continue;
        };
        let (cmd, comment) = cmd.split_once(" #").unwrap_or((cmd, ""));
        let args: Vec<String> = cmd.split_whitespace().map(str::to_owned).collect();
        let checked = match args.first().map(String::as_str) {
            Some("model") => true,
            Some("calibrate") => !args.iter().any(|a| a == "--device"),
            _ => false,
        };
        if checked {
            out.push(Quote {
                at: format!("{path}:{}", n + 1),
                args,
                figures: quoted(comment),
            });
        }
    }
    out
}

/// One checked cell: where, the calibration to run, the fields and their figures.
struct Cell {
    at: String,
    file: String,
    extra_args: Vec<String>,
    fields: Vec<String>,
    figures: Vec<Num>,
}

/// The cells of the tables announced by `<!-- readme-test: calibrate --json`.
fn table_cells(path: &str, text: &str) -> Vec<Cell> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if !lines[i]
            .trim()
            .starts_with("<!-- readme-test: calibrate --json")
        {
            i += 1;
            continue;
        }
        let marker_at = i + 1;
        let mut rows: BTreeMap<String, String> = BTreeMap::new();
        let mut cols: Vec<(usize, Vec<String>, Vec<String>)> = Vec::new();
        i += 1;
        while i < lines.len() && lines[i].trim() != "-->" {
            let l = lines[i].trim();
            if let Some(r) = l.strip_prefix("row ") {
                let (key, file) = r.split_once(':').expect("row KEY: FILE");
                rows.insert(key.trim().to_owned(), file.trim().to_owned());
            } else if let Some(c) = l.strip_prefix("col ") {
                let (num, spec) = c.split_once(':').expect("col N: ARGS => FIELDS");
                let (args, fields) = spec.split_once("=>").expect("col N: ARGS => FIELDS");
                cols.push((
                    num.trim().parse().expect("column number"),
                    args.split_whitespace().map(str::to_owned).collect(),
                    fields
                        .split(',')
                        .map(|f| f.trim().to_owned())
                        .filter(|f| !f.is_empty())
                        .collect(),
                ));
            } else {
                panic!("{path}:{}: unknown line in readme-test marker: {l}", i + 1);
            }
            i += 1;
        }
        i += 1;
        assert!(
            !rows.is_empty() && !cols.is_empty(),
            "{path}:{marker_at}: marker without rows or columns"
        );
        assert!(
            lines
                .get(i)
                .is_some_and(|l| l.trim_start().starts_with('|')),
            "{path}:{marker_at}: the marker must be right before its table"
        );
        let mut seen = 0;
        while i < lines.len() && lines[i].trim_start().starts_with('|') {
            let cells: Vec<&str> = lines[i].trim().trim_matches('|').split('|').collect();
            let key = cells[0].split_whitespace().next().unwrap_or("");
            if let Some(file) = rows.get(key) {
                seen += 1;
                for (col, extra_args, fields) in &cols {
                    let cell = cells
                        .get(col - 1)
                        .unwrap_or_else(|| panic!("{path}:{}: no column {col}", i + 1));
                    out.push(Cell {
                        at: format!("{path}:{} ({key}, column {col})", i + 1),
                        file: file.clone(),
                        extra_args: extra_args.clone(),
                        fields: fields.clone(),
                        figures: quoted(cell),
                    });
                }
            }
            i += 1;
        }
        assert_eq!(
            seen,
            rows.len(),
            "{path}:{marker_at}: every row the marker names must be in the table"
        );
    }
    out
}

/// Runs `exoglove ARGS` from the repository root; stdout, or why it failed.
fn run(root: &Path, args: &[String]) -> Result<String, String> {
    let o = support::command()
        .args(args)
        .current_dir(root)
        .output()
        .map_err(|e| e.to_string())?;
    if o.status.success() {
        Ok(String::from_utf8_lossy(&o.stdout).into_owned())
    } else {
        Err(format!(
            "exited with {}: {}",
            o.status,
            String::from_utf8_lossy(&o.stderr).trim()
        ))
    }
}

/// Checks one command line; the problems found.
fn check_quote(root: &Path, q: &Quote) -> Vec<String> {
    let stdout = match run(root, &q.args) {
        Ok(s) => s,
        Err(e) => return vec![format!("{}: `exoglove {}` {e}", q.at, q.args.join(" "))],
    };
    let printed = numbers(&stdout);
    q.figures
        .iter()
        .filter(|f| !printed.iter().any(|p| f.matches(p.value)))
        .map(|f| {
            format!(
                "{}: `exoglove {}` does not print {:.*}; it printed:\n{stdout}",
                q.at,
                q.args.join(" "),
                f.decimals,
                f.value
            )
        })
        .collect()
}

/// Checks one table cell against the JSON of its calibration; the problems found.
fn check_cell(json: &Value, c: &Cell) -> Vec<String> {
    if c.figures.len() != c.fields.len() {
        return vec![format!(
            "{}: {} decimal numbers for the {} fields {:?}",
            c.at,
            c.figures.len(),
            c.fields.len(),
            c.fields
        )];
    }
    let joint = &json["joints"][0];
    c.fields
        .iter()
        .zip(&c.figures)
        .filter_map(|(field, fig)| {
            let v = field.split('.').fold(joint, |v, k| &v[k]);
            match v.as_f64() {
                Some(x) if fig.matches(x) => None,
                _ => Some(format!(
                    "{}: {field} of `calibrate {} --json {}` is {v}, the table says {:.*}",
                    c.at,
                    c.file,
                    c.extra_args.join(" "),
                    fig.decimals,
                    fig.value
                )),
            }
        })
        .collect()
}

#[test]
fn the_number_scanner_reads_what_the_outputs_print() {
    let v: Vec<f64> =
        numbers("h1 22.1175..23.2341, -0.1192 at 30.00, Eqs 7-10, gap 4.3e-10, Eq7 42.393")
            .iter()
            .map(|n| n.value)
            .collect();
    assert_eq!(
        v,
        [22.1175, 23.2341, -0.1192, 30.0, 7.0, 10.0, 4.3e-10, 42.393]
    );
    let q = quoted("theta = 29.8698 deg (0/30/60/90, Eq 16), +0.2476 at 60.00");
    assert_eq!(q.len(), 3);
    assert!(q[0].matches(29.869_84) && !q[0].matches(29.8697));
    assert!(q[1].matches(0.247_55) && !q[1].matches(-0.2476));
}

#[test]
fn quoted_outputs_match_the_binary() {
    let root = repo_root();
    let docs = documents(&root);
    let quotes: Vec<Quote> = docs
        .iter()
        .flat_map(|(p, t)| command_quotes(p, t))
        .collect();
    let cells: Vec<Cell> = docs.iter().flat_map(|(p, t)| table_cells(p, t)).collect();

    // The checks are not vacuous: the README's tour and the guide's
    // model and calibration pages quote outputs, and the paper's cases
    // table is checked.
    let figures: usize = quotes.iter().map(|q| q.figures.len()).sum();
    assert!(
        quotes.len() >= 10,
        "only {} quoted commands found",
        quotes.len()
    );
    assert!(figures >= 20, "only {figures} quoted figures found");
    assert!(
        cells.len() >= 6,
        "only {} checked table cells found",
        cells.len()
    );

    // Every distinct calibration the tables need, once.
    let mut runs: BTreeMap<Vec<String>, Option<Value>> = BTreeMap::new();
    for c in &cells {
        let mut args = vec!["calibrate".to_owned(), c.file.clone(), "--json".to_owned()];
        args.extend(c.extra_args.iter().cloned());
        runs.insert(args, None);
    }

    // Two workers: the commands are independent and the machines are small.
    let (mut problems, jsons) = std::thread::scope(|s| {
        let half = quotes.len() / 2;
        let (a, b) = quotes.split_at(half);
        let root = &root;
        let ha = s.spawn(move || {
            a.iter()
                .flat_map(|q| check_quote(root, q))
                .collect::<Vec<_>>()
        });
        let hb = s.spawn(move || {
            b.iter()
                .flat_map(|q| check_quote(root, q))
                .collect::<Vec<_>>()
        });
        let jsons: Vec<(Vec<String>, Result<String, String>)> = runs
            .keys()
            .map(|args| (args.clone(), run(root, args)))
            .collect();
        let mut p = ha.join().unwrap();
        p.extend(hb.join().unwrap());
        (p, jsons)
    });
    for (args, out) in jsons {
        match out.and_then(|s| serde_json::from_str(&s).map_err(|e| e.to_string())) {
            Ok(v) => {
                runs.insert(args, Some(v));
            }
            Err(e) => problems.push(format!("`exoglove {}`: {e}", args.join(" "))),
        }
    }
    for c in &cells {
        let mut args = vec!["calibrate".to_owned(), c.file.clone(), "--json".to_owned()];
        args.extend(c.extra_args.iter().cloned());
        if let Some(Some(json)) = runs.get(&args) {
            problems.extend(check_cell(json, c));
        }
    }
    assert!(
        problems.is_empty(),
        "{} quoted output(s) differ from the binary:\n\n{}",
        problems.len(),
        problems.join("\n\n")
    );
}

#[test]
fn a_wrong_quote_is_caught() {
    // The same check on a made-up page: one figure right, one wrong, one table cell wrong.
    let root = repo_root();
    let page = "```sh\n\
        exoglove model --l1 30 --h 22.4364,7.0564,24.9915,10.5156 --alpha 58.34   # theta = 29.8698 deg\n\
        exoglove model --l1 30 --h 22.4364,7.0564,24.9915,10.5156 --theta 30      # alpha = 58.4420 deg\n\
        ```\n\
        <!-- readme-test: calibrate --json\n\
        row PIP: examples/calibration/index_pip.toml\n\
        col 2: => e_max_deg\n\
        -->\n\
        | joint | E_max |\n|---|---|\n| PIP | 0.1193 deg |\n";
    let quotes = command_quotes("page.md", page);
    assert_eq!(quotes.len(), 2);
    assert!(check_quote(&root, &quotes[0]).is_empty());
    assert_eq!(
        check_quote(&root, &quotes[1]).len(),
        1,
        "58.4420 is not 58.4419"
    );
    let cells = table_cells("page.md", page);
    assert_eq!(cells.len(), 1);
    let json = support::json(&[
        "calibrate",
        root.join(&cells[0].file).to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        check_cell(&json, &cells[0]).len(),
        1,
        "0.1193 is not 0.1192"
    );
}
