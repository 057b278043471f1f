//! Case files: TOML in, plain data out ([`Case`], serde types only).
//!
//! Two stages here, each with errors that name the file and the dotted key:
//! 1. parse the TOML and apply `--set KEY=VALUE` overrides to the document;
//! 2. deserialize with serde (`deny_unknown_fields`), so a typo is an error.
//!
//! The third, checking ranges and combinations and resolving the laws,
//! the curves and the mesh into solver inputs, is `app::setup`: this
//! module knows no physics and reads no mesh.

mod schema;

pub use schema::*;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A case as read, with the file it came from (for messages).
#[derive(Clone, Debug)]
pub struct LoadedCase {
    pub path: PathBuf,
    pub case: Case,
    /// the keys `--set` overrode (for warnings about ones not used)
    pub overrides: Vec<String>,
}

impl LoadedCase {
    /// Keys that do nothing in this case: overrides of what every region
    /// replaces ([`Case::unused_by_regions`]), and a τ beside a named β law
    /// (Table 1's laws have c3 = 0; `--set forchheimer.tau=2` passed in
    /// silence, the user trial of 2026-12-20).
    pub fn unused_overrides(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .overrides
            .iter()
            .filter_map(|k| self.case.unused_by_regions(k))
            .collect();
        if let Some(f) = &self.case.forchheimer {
            if f.tau != 1.0 && f.beta.is_str() {
                out.push(format!(
                    "forchheimer.tau: τ = {} is not used by a named β law (Table 1's have c3 = 0); \
                     only a custom law {{ c0, c1, c2, c3, tau }} with c3 ≠ 0 uses it",
                    f.tau
                ));
            }
        }
        // A curve no boundary names scales nothing (the user trial of
        // 2026-12-20: a typo in `curve = ` would leave it unused unseen,
        // but that is refused; a curve defined and never named was not).
        for name in self.case.curves.keys() {
            if !self
                .case
                .boundary
                .iter()
                .any(|b| b.curve.as_deref() == Some(name))
            {
                out.push(format!(
                    "curves.{name}: no [[boundary]] names it (curve = \"{name}\"), so it \
                     scales nothing"
                ));
            }
        }
        out
    }
}

pub(crate) fn case_error(path: &Path, key: impl Into<String>, message: impl Into<String>) -> Error {
    // A message quoting a huge value (a 10 MB string from the parser)
    // stays one readable line: values are cut where the message is built,
    // and the whole line here as a last resort (at 1,000 characters: at
    // 400 the rigid-body-motion message lost its remedy mid-sentence).
    let cut = |s: String, n: usize| match s.char_indices().nth(n) {
        Some((i, _)) => format!("{}… ({} characters)", &s[..i], s.chars().count()),
        None => s,
    };
    Error::Case {
        path: path.to_path_buf(),
        key: cut(key.into(), 120),
        message: cut(message.into(), 1000),
    }
}

/// Parse `VALUE` of `--set KEY=VALUE` as a TOML value; a bare word that is
/// not valid TOML is taken as a string (`--set forchheimer.beta=jones`).
pub fn parse_override_value(text: &str) -> toml::Value {
    let doc = format!("v = {text}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.to_string())),
        Err(_) => toml::Value::String(text.to_string()),
    }
}

/// Why a `--set` value that became a string was probably not meant as one,
/// for the message when the key wants something else: a number out of
/// f64's range (1e400 read as the text "1e400", "expected f64"), or an
/// array or table whose words lack quotes (`[topp]`).
pub fn override_hint(text: &str) -> Option<&'static str> {
    let t = text.trim();
    if t.parse::<f64>().is_ok_and(|v| v.is_infinite()) && !t.to_ascii_lowercase().contains("inf") {
        Some("the number is beyond f64's range (about 1.8e308)")
    } else if t.starts_with('[') || t.starts_with('{') {
        Some(
            "not TOML, so it was read as one string: the words in it need quotes, e.g. '[\"top\"]'",
        )
    } else {
        None
    }
}

/// Set a dotted key in a TOML table, creating intermediate tables. An
/// entry of an array of tables is named by its index from 0, as error
/// messages name it: `boundary[2].value` (or `boundary.2.value`). Without
/// that, `[[boundary]]` and `[[region]]` keys could not be set at all.
fn set_dotted(root: &mut toml::Table, key: &str, value: toml::Value, path: &Path) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(case_error(
            path,
            key,
            "--set needs a dotted key such as solid.Hm",
        ));
    }
    // `name[i]` is `name` then `i`.
    let mut steps: Vec<(String, Option<usize>)> = Vec::new();
    for part in &parts {
        match part.split_once('[') {
            Some((name, rest)) if rest.ends_with(']') => {
                let index = rest[..rest.len() - 1].parse().map_err(|_| {
                    case_error(
                        path,
                        key,
                        format!("{part}: the index in [...] is not a whole number"),
                    )
                })?;
                if !name.is_empty() {
                    steps.push((name.to_string(), None));
                }
                steps.push((String::new(), Some(index)));
            }
            _ => match (part.parse::<usize>(), steps.is_empty()) {
                (Ok(i), false) => steps.push((String::new(), Some(i))),
                _ => steps.push((part.to_string(), None)),
            },
        }
    }
    let shown = |upto: usize| {
        let mut s = String::new();
        for (name, index) in &steps[..=upto] {
            match index {
                Some(i) => s.push_str(&format!("[{i}]")),
                None if s.is_empty() => s.push_str(name),
                None => s.push_str(&format!(".{name}")),
            }
        }
        s
    };
    let last = steps.len() - 1;
    // `root` is moved into a value and back at the end, so that one loop
    // walks tables and arrays alike.
    let mut holder = toml::Value::Table(std::mem::take(root));
    let mut cursor = &mut holder;
    let mut outcome = Ok(());
    for (i, (name, index)) in steps.iter().enumerate() {
        let step: &mut toml::Value = match (cursor, index) {
            (toml::Value::Table(t), None) => {
                if i == last {
                    t.insert(name.clone(), value);
                    break;
                }
                t.entry(name.clone())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            (toml::Value::Array(a), Some(k)) => {
                let n = a.len();
                match a.get_mut(*k) {
                    Some(v) if i < last => v,
                    Some(_) => {
                        outcome = Err(case_error(
                            path,
                            shown(i),
                            "is an entry of an array: set one of its keys, e.g. .value",
                        ));
                        break;
                    }
                    None => {
                        let base = shown(i.saturating_sub(1));
                        outcome = Err(case_error(
                            path,
                            shown(i),
                            format!(
                                "the case has {n} [[{base}]] entries, numbered from 0{}",
                                if n > 0 {
                                    format!(" ({base}[0]…{base}[{}])", n - 1)
                                } else {
                                    String::new()
                                }
                            ),
                        ));
                        break;
                    }
                }
            }
            (toml::Value::Array(_), None) => {
                let base = shown(i.saturating_sub(1));
                outcome = Err(case_error(
                    path,
                    base.clone(),
                    format!(
                        "is an array of tables: name an entry by its index, e.g. {base}[0].{name}"
                    ),
                ));
                break;
            }
            // The table was made by this walk: the case has no such
            // entries ("region: is not an array" said nothing of that).
            (toml::Value::Table(t), Some(_)) if t.is_empty() => {
                let base = shown(i.saturating_sub(1));
                outcome = Err(case_error(
                    path,
                    base.clone(),
                    format!(
                        "the case has no [[{base}]] entries: --set changes the keys of an \
                         entry, it cannot add one; add it to the file"
                    ),
                ));
                break;
            }
            (_, Some(_)) => {
                outcome = Err(case_error(
                    path,
                    shown(i.saturating_sub(1)),
                    "is not an array",
                ));
                break;
            }
            (_, None) => {
                outcome = Err(case_error(
                    path,
                    shown(i.saturating_sub(1)),
                    "is a value, not a table, so it has no sub-keys",
                ));
                break;
            }
        };
        cursor = step;
    }
    if let toml::Value::Table(t) = holder {
        *root = t;
    }
    outcome
}

/// Parse case text (with its path for messages) and apply overrides.
pub fn parse_case(text: &str, path: &Path, overrides: &[(String, String)]) -> Result<Case> {
    let mut doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let msg = e
            .to_string()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        case_error(path, "(syntax)", msg)
    })?;
    for (key, value) in overrides {
        set_dotted(&mut doc, key, parse_override_value(value), path)?;
    }
    serde_path_to_error::deserialize::<_, Case>(toml::Value::Table(doc)).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." {
            "(top level)".to_string()
        } else {
            key
        };
        // One line: serde's text may add "in `table`" on a line of its own.
        let text = e.into_inner().to_string();
        let message: Vec<&str> = text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty() && !l.starts_with("in `"))
            .collect();
        let mut message = message.join(" ");
        // The override behind an "invalid type: string" error, if any.
        if message.starts_with("invalid type: string") {
            if let Some(hint) = overrides
                .iter()
                .find(|(k, _)| {
                    key.replace('[', ".").replace(']', "") == k.replace('[', ".").replace(']', "")
                })
                .and_then(|(_, v)| override_hint(v))
            {
                message = format!("{message} ({hint})");
            }
        }
        case_error(path, key, message)
    })
}

/// A case file's text. A file that cannot be read is an I/O error (exit 4);
/// one that is not UTF-8 text is an invalid case (exit 3).
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    String::from_utf8(bytes).map_err(|e| {
        case_error(
            path,
            "file",
            format!(
                "not UTF-8 text (byte {} is invalid): a case file is TOML",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// Read a case file and apply overrides (checked when it is resolved into
/// a setup, see `app::setup`).
pub fn load(path: &Path, overrides: &[(String, String)]) -> Result<LoadedCase> {
    let text = read_text(path)?;
    let case = parse_case(&text, path, overrides)?;
    Ok(LoadedCase {
        path: path.to_path_buf(),
        case,
        overrides: overrides.iter().map(|(k, _)| k.clone()).collect(),
    })
}

impl Case {
    /// Why a top-level key does nothing in this case, if it does not:
    /// every `[[region]]` replaces the table it belongs to (or, for
    /// `forchheimer.*`, either replaces it or flows by Darcy). An
    /// override of such a key ran the case unchanged, without a word (the
    /// user trial of 2026-12-20: `--set conductivity.k0R=1e-10`).
    pub fn unused_by_regions(&self, key: &str) -> Option<String> {
        if self.region.is_empty() {
            return None;
        }
        let section = key.split(['.', '[']).next().unwrap_or(key);
        let flow = |r: &RegionInput| r.flow.unwrap_or(self.model.flow);
        let unused = match section {
            "solid" => self.region.iter().all(|r| r.solid.is_some()),
            "mixture" => self.region.iter().all(|r| r.mixture.is_some()),
            "conductivity" => self.region.iter().all(|r| r.conductivity.is_some()),
            "forchheimer" => self
                .region
                .iter()
                .all(|r| r.forchheimer.is_some() || flow(r) == Flow::Darcy),
            "model" if key == "model.flow" => self.region.iter().all(|r| r.flow.is_some()),
            _ => false,
        };
        unused.then(|| {
            let what = if key == "model.flow" { "flow" } else { section };
            format!(
                "{key}: every [[region]] sets its own {what}{}, so the top-level value is not \
                 used; set a region's (region[0].{}…)",
                if section == "forchheimer" {
                    " or flows by Darcy"
                } else {
                    ""
                },
                if key == "model.flow" { "flow" } else { key }
            )
        })
    }
}

/// Split `KEY=VALUE` from the command line.
pub fn split_override(arg: &str) -> Result<(String, String)> {
    match arg.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(Error::Usage {
            argument: format!("--set {arg}"),
            message: "expected KEY=VALUE, e.g. --set conductivity.k0R=1e-15".into(),
        }),
    }
}
