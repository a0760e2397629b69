//! The grid of a sweep: the `--vary` arguments, the scene keys they set, and every case's
//! scene, each built and checked exactly as `quasiflex run` checks a scene file before any
//! case runs.
//!
//! A case's scene is the scene file's TOML with the case's values set at their keys and parsed
//! again by [`crate::run::scene_from_str`], so every check of `run` applies (an unknown key, a
//! value of the wrong type, a value out of range). Its errors are reported at the key in the
//! scene file (the value it replaced, or the nearest written enclosing key), naming the
//! `--vary` argument and the case.

use super::VaryError;
use crate::run::scene_from_str;
use anyhow::Context;
use quasiflex_runtime::scene::did_you_mean;
use quasiflex_runtime::{Body, Registry, Scene, SceneError};
use std::path::Path;
use toml::{Table, Value};

/// The top-level keys of a scene file. A `--vary` key whose first part is none of these is the
/// short form of a key under `[loads]` (`torque.amplitude` for `loads.torque.amplitude`).
const TOP_LEVEL: [&str; 10] = [
    "body",
    "duration",
    "output_interval",
    "model",
    "integrator",
    "initial",
    "loads",
    "validity",
    "stiffening",
    "prescribed",
];

/// The most cases one sweep may have: beyond this a grid is a mistyped count, not a wish.
pub const MAX_CASES: usize = 10_000_000;

/// What one `--vary` argument sets.
#[derive(Clone, Debug, PartialEq)]
enum Target {
    /// A scene key, by its dotted parts.
    Key(Vec<String>),
    /// The mode-count variant of the scene's body.
    Modes,
}

/// One `--vary` argument: the key it sets and its values.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The argument as given (`torque.amplitude=0.5..2.0:16`).
    pub arg: String,
    /// The key it sets, resolved (`loads.torque.amplitude`, or `modes`): the CSV column.
    pub key: String,
    target: Target,
    /// The values, in order.
    values: Vec<Value>,
    /// The values as the CSV writes them.
    pub labels: Vec<String>,
}

/// One case: its index in the grid, the value of each axis and the scene it runs.
pub struct Case {
    /// Position in the grid; the last `--vary` argument varies fastest.
    pub index: usize,
    /// The value of each axis, as the CSV writes it.
    pub labels: Vec<String>,
    /// The case's scene (checked on its body).
    pub scene: Scene,
    /// The body it runs on (a mode-count variant with `modes`).
    pub body: &'static dyn Body,
}

/// Splits `KEY=VALUES`.
fn split_arg<'a>(path: &str, arg: &'a str) -> Result<(&'a str, &'a str), VaryError> {
    let err = |col, message: String| VaryError::new(path, arg, col, message);
    let Some((key, spec)) = arg.split_once('=') else {
        return Err(err(
            1,
            "expected KEY=a..b:N (N evenly spaced values from a to b) or KEY=v1,v2,...".into(),
        ));
    };
    let key_trim = key.trim();
    if key_trim.is_empty() {
        return Err(err(1, "the key before `=` is empty".into()));
    }
    if key_trim.split('.').any(|s| s.trim().is_empty()) {
        return Err(err(
            1,
            format!("`{key_trim}` has an empty part between dots"),
        ));
    }
    if spec.trim().is_empty() {
        return Err(err(key.len() + 2, "no values after `=`".into()));
    }
    Ok((key_trim, spec))
}

/// Splits a list at the commas outside brackets, braces and quotes (`[0,0,1],[0,1,0]` is two
/// values), with each item's byte offset in `spec`.
fn split_list(spec: &str) -> Vec<(usize, &str)> {
    let (mut depth, mut quote, mut start) = (0i32, None::<char>, 0);
    let mut out = Vec::new();
    for (i, c) in spec.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push((start, &spec[start..i]));
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push((start, &spec[start..]));
    out
}

/// A list item as a TOML value; a bare word (`rk4`) is a string.
fn list_value(item: &str) -> Option<Value> {
    let parsed = toml::from_str::<Table>(&format!("v = {item}"))
        .ok()
        .and_then(|mut t| t.remove("v"));
    parsed.or_else(|| {
        let bare = !item.is_empty()
            && item
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'));
        bare.then(|| Value::String(item.to_string()))
    })
}

/// The CSV text of a value: numbers in Rust's shortest round-trip form, strings unquoted.
fn label(v: &Value) -> String {
    match v {
        Value::Float(f) => format!("{f}"),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// The values of `spec`: `a..b:N` (both ends included) or a comma-separated list. `whole`:
/// a range of whole numbers gives integers (the key holds an integer in the file, or is
/// `modes`). `offset` is the spec's byte offset in the argument, for columns.
fn parse_values(
    path: &str,
    arg: &str,
    offset: usize,
    spec: &str,
    whole: bool,
) -> Result<Vec<Value>, VaryError> {
    let err = |at: usize, message: String| VaryError::new(path, arg, offset + at + 1, message);
    let items = split_list(spec);
    if items.len() == 1
        && let Some((a, rest)) = spec.split_once("..")
    {
        let Some((b, n)) = rest.rsplit_once(':') else {
            return Err(err(
                0,
                format!("`{spec}` is a range without a count: write a..b:N, e.g. {a}..{rest}:5"),
            ));
        };
        let number = |s: &str, at: usize| -> Result<f64, VaryError> {
            match s.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(err(at, format!("`{}` is not a finite number", s.trim()))),
            }
        };
        let lo = number(a, 0)?;
        let hi = number(b, a.len() + 2)?;
        let n_at = a.len() + 2 + b.len() + 1;
        let n: usize = n.trim().parse().map_err(|_| {
            err(
                n_at,
                format!("the count `{}` is not a whole number", n.trim()),
            )
        })?;
        if n < 2 {
            return Err(err(
                n_at,
                format!("a range needs a count of at least 2 (got {n}); one value is KEY=v"),
            ));
        }
        // Rounded to 15 significant digits, so that 0..0.3:4 gives 0.1 and 0.2 rather than
        // their neighbours 0.09999999999999999 and 0.19999999999999998.
        let values: Vec<f64> = (0..n)
            .map(|i| {
                if i + 1 == n {
                    hi
                } else {
                    let v = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                    format!("{v:.14e}").parse().expect("a formatted number")
                }
            })
            .collect();
        let integers = whole
            && values
                .iter()
                .all(|v| v.fract() == 0.0 && v.abs() < 2f64.powi(53));
        return Ok(values
            .into_iter()
            .map(|v| {
                if integers {
                    Value::Integer(v as i64)
                } else {
                    Value::Float(v)
                }
            })
            .collect());
    }
    items
        .into_iter()
        .map(|(at, item)| {
            let trimmed = item.trim();
            if trimmed.is_empty() {
                return Err(err(at, "an empty value in the list".into()));
            }
            list_value(trimmed).ok_or_else(|| {
                err(
                    at + (item.len() - item.trim_start().len()),
                    format!("`{trimmed}` is not a TOML value (a number, true/false, a word, \"a string\" or [an, array])"),
                )
            })
        })
        .collect()
}

/// Every key path written under `t` (tables and values), dotted, after `prefix`.
fn paths(t: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = format!("{prefix}{k}");
        if let Value::Table(inner) = v {
            paths(inner, &format!("{p}."), out);
        }
        out.push(p);
    }
}

/// The value written at `parts` in `t`, if any.
fn lookup<'a>(t: &'a Table, parts: &[String]) -> Option<&'a Value> {
    let (last, parents) = parts.split_last()?;
    let mut t = t;
    for p in parents {
        t = t.get(p)?.as_table()?;
    }
    t.get(last)
}

/// The scene key `key` names: a full dotted path, or a short form resolved to the one key
/// under `[loads]` it ends (`torque.amplitude` → `loads.torque.amplitude`).
fn resolve(path: &str, arg: &str, key: &str, table: &Table) -> Result<Vec<String>, VaryError> {
    let parts: Vec<String> = key.split('.').map(|s| s.trim().to_string()).collect();
    if TOP_LEVEL.contains(&parts[0].as_str()) {
        return Ok(parts);
    }
    let mut written = Vec::new();
    if let Some(loads) = table.get("loads").and_then(Value::as_table) {
        paths(loads, "loads.", &mut written);
    }
    let full = format!("loads.{key}");
    let suffix = format!(".{key}");
    let mut found: Vec<&str> = written
        .iter()
        .map(String::as_str)
        .filter(|p| p.ends_with(&suffix))
        .collect();
    // A key not written yet (`torque.start`) of a load that is.
    if table
        .get("loads")
        .and_then(Value::as_table)
        .and_then(|l| l.get(&parts[0]))
        .is_some_and(Value::is_table)
        && !found.contains(&full.as_str())
    {
        found.push(&full);
    }
    found.sort_unstable();
    found.dedup();
    match found.as_slice() {
        [one] => Ok(one.split('.').map(String::from).collect()),
        [] => {
            let short: Vec<&str> = written
                .iter()
                .filter_map(|p| p.strip_prefix("loads."))
                .collect();
            let mut names: Vec<&str> = TOP_LEVEL.to_vec();
            names.extend(short.iter().copied());
            names.push("modes");
            let hint = did_you_mean(key, &names)
                .map_or(String::new(), |n| format!("did you mean `{n}`? "));
            Err(VaryError::new(
                path,
                arg,
                1,
                format!(
                    "unknown key `{key}`: {hint}a key is a dotted path into the scene ({}), a \
                     key of a load under [loads] ({}), or `modes`",
                    TOP_LEVEL.join(", "),
                    if short.is_empty() {
                        "the scene has none".to_string()
                    } else {
                        short.join(", ")
                    }
                ),
            ))
        }
        many => Err(VaryError::new(
            path,
            arg,
            1,
            format!(
                "`{key}` is ambiguous: it could be any of {}; write the full key",
                many.iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    }
}

/// Sets `v` at `parts` in `t`, making the tables on the way.
fn set(t: &mut Table, parts: &[String], v: Value) -> Result<(), String> {
    let (last, parents) = parts.split_last().expect("a key has a part");
    let mut t = t;
    for (i, p) in parents.iter().enumerate() {
        let entry = t
            .entry(p.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            other => {
                return Err(format!(
                    "`{}` is a {}, not a table: `--vary` sets a whole value (e.g. `{}=...`)",
                    parts[..=i].join("."),
                    other.type_str(),
                    parts[..=i].join(".")
                ));
            }
        };
    }
    t.insert(last.clone(), v);
    Ok(())
}

/// The scene file's path, its scene as written, its TOML and the grid's axes.
pub(crate) struct Parsed {
    pub path: String,
    pub scene: Scene,
    pub table: Table,
    pub axes: Vec<Axis>,
}

/// Reads the scene file (checked as `run` checks it) and parses the `--vary` arguments.
pub(crate) fn parse(registry: &Registry, file: &Path, vary: &[String]) -> anyhow::Result<Parsed> {
    let (scene, body, path) = crate::run::load_scene(registry, file)?;
    scene.validate_body(&path, body.info())?;
    let text = std::fs::read_to_string(file).with_context(|| format!("reading scene {path}"))?;
    let table: Table = toml::from_str(&text).with_context(|| format!("parsing {path}"))?;
    let mut axes: Vec<Axis> = Vec::new();
    for arg in vary {
        let (key, spec) = split_arg(&path, arg)?;
        let offset = arg.find('=').expect("split") + 1;
        let target = if key == "modes" {
            Target::Modes
        } else {
            Target::Key(resolve(&path, arg, key, &table)?)
        };
        let whole = match &target {
            Target::Modes => true,
            Target::Key(parts) => matches!(lookup(&table, parts), Some(Value::Integer(_))),
        };
        let values = parse_values(&path, arg, offset, spec, whole)?;
        let key = match &target {
            Target::Modes => "modes".to_string(),
            Target::Key(parts) => parts.join("."),
        };
        if let Target::Modes = target
            && let Some(v) = values
                .iter()
                .find(|v| !matches!(v, Value::Integer(n) if *n >= 1))
        {
            return Err(VaryError::new(
                &path,
                arg,
                offset + 1,
                format!("a mode count is a whole number ≥ 1, got `{}`", label(v)),
            )
            .into());
        }
        if let Some(prev) = axes.iter().find(|a| a.key == key) {
            return Err(VaryError::new(
                &path,
                arg,
                1,
                format!("`{key}` is already varied by `--vary {}`", prev.arg),
            )
            .into());
        }
        let labels = values.iter().map(label).collect();
        axes.push(Axis {
            arg: arg.clone(),
            key,
            target,
            values,
            labels,
        });
    }
    let total = axes
        .iter()
        .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
        .filter(|n| *n <= MAX_CASES);
    if total.is_none() {
        anyhow::bail!(
            "{path}: the grid of {} has more than {MAX_CASES} cases",
            axes.iter()
                .map(|a| format!("{} values of `{}`", a.values.len(), a.key))
                .collect::<Vec<_>>()
                .join(" × ")
        );
    }
    Ok(Parsed {
        path,
        scene,
        table,
        axes,
    })
}

impl Parsed {
    /// The number of cases.
    pub fn count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The value index of each axis in case `index` (the last axis varies fastest).
    fn digits(&self, index: usize) -> Vec<usize> {
        let mut rest = index;
        let mut d = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            d[k] = rest % a.values.len();
            rest /= a.values.len();
        }
        d
    }

    /// Case `index`: its scene with every axis' value set, parsed and checked as `run` checks
    /// a scene file, on its body (the mode-count variant with `modes`).
    pub fn case(&self, registry: &Registry, index: usize) -> anyhow::Result<Case> {
        let digits = self.digits(index);
        let labels: Vec<String> = self
            .axes
            .iter()
            .zip(&digits)
            .map(|(a, &d)| a.labels[d].clone())
            .collect();
        let mut table = self.table.clone();
        let mut modes = None;
        for (a, &d) in self.axes.iter().zip(&digits) {
            match &a.target {
                Target::Key(parts) => set(&mut table, parts, a.values[d].clone())
                    .map_err(|m| VaryError::new(&self.path, &a.arg, 1, m))?,
                Target::Modes => modes = a.values[d].as_integer().map(|n| n as usize),
            }
        }
        let text = toml::to_string(&table).context("writing a case's scene")?;
        let (mut scene, mut body) =
            scene_from_str(registry, &text, &self.path).map_err(|e| self.relocate(e, index))?;
        if let Some(n) = modes {
            body = self.variant(registry, &scene, body, n, index)?;
            let own = scene.body.as_str();
            let (q, p) = (scene.initial_q(n), scene.initial_p(n));
            if q.iter().chain(&p).any(|v| *v != 0.0) {
                return Err(self.located(
                    index,
                    "initial",
                    format!(
                        "`modes` runs `{own}` with other mode counts, so the scene must start \
                         undeformed (initial.q = initial.p = 0)"
                    ),
                ));
            }
            scene.initial.q.clear();
            scene.initial.p.clear();
        }
        scene
            .validate_body(&self.path, body.info())
            .map_err(|e| self.relocate(e.into(), index))?;
        Ok(Case {
            index,
            labels,
            scene,
            body,
        })
    }

    /// The `n`-mode variant of `body` (same declaration, same stiffening).
    fn variant(
        &self,
        registry: &Registry,
        scene: &Scene,
        body: &'static dyn Body,
        n: usize,
        index: usize,
    ) -> anyhow::Result<&'static dyn Body> {
        let info = body.info();
        let mut variants: Vec<&'static dyn Body> = registry
            .bodies()
            .iter()
            .copied()
            .filter(|b| b.info().base == info.base && b.info().stiffening == info.stiffening)
            .collect();
        variants.sort_by_key(|b| b.info().n_modes);
        variants.dedup_by_key(|b| b.info().n_modes);
        variants
            .iter()
            .copied()
            .find(|b| b.info().n_modes == n)
            .ok_or_else(|| {
                let have: Vec<String> = variants
                    .iter()
                    .map(|b| b.info().n_modes.to_string())
                    .collect();
                self.located(
                    index,
                    "body",
                    format!(
                        "`{}` has no {n}-mode variant{} (it has {}; declare more with \
                         `variants: modes = [...]` in {})",
                        scene.body,
                        if info.stiffening {
                            " with stiffening"
                        } else {
                            ""
                        },
                        have.join(", "),
                        info.source
                    ),
                )
            })
    }

    /// Which `--vary` values make case `index`, for messages.
    fn describe(&self, index: usize, key: Option<&str>) -> String {
        let digits = self.digits(index);
        let set: Vec<String> = self
            .axes
            .iter()
            .zip(&digits)
            .map(|(a, &d)| format!("{} = {}", a.key, a.labels[d]))
            .collect();
        let args: Vec<String> = match key.and_then(|k| self.axes.iter().find(|a| a.key == k)) {
            Some(a) => vec![format!("`--vary {}`", a.arg)],
            None => self
                .axes
                .iter()
                .map(|a| format!("`--vary {}`", a.arg))
                .collect(),
        };
        format!(
            "case {index}: {}, from {}",
            set.join(", "),
            args.join(" and ")
        )
    }

    /// An error about case `index` at `key` of the scene file.
    fn located(&self, index: usize, key: &str, reason: String) -> anyhow::Error {
        let what = self.describe(index, Some(key));
        self.scene
            .error_at(&self.path, key, format!("{reason} ({what})"))
            .into()
    }

    /// A case's error, moved into the scene file: located at its key there and naming the
    /// `--vary` arguments that made the case.
    fn relocate(&self, e: anyhow::Error, index: usize) -> anyhow::Error {
        let Some(se) = e.downcast_ref::<SceneError>() else {
            return e.context(format!("{}: {}", self.path, self.describe(index, None)));
        };
        let (key, message) = match se {
            SceneError::Parse { key, message, .. } => (key.clone(), message.clone()),
            SceneError::Invalid { key, reason, .. } => (Some(key.clone()), reason.clone()),
        };
        let key = key.filter(|k| !k.is_empty());
        match key {
            Some(k) => self.located(index, &k, message),
            None => anyhow::anyhow!("{}: {message} ({})", self.path, self.describe(index, None)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(spec: &str, whole: bool) -> Vec<String> {
        parse_values("s.toml", spec, 0, spec, whole)
            .unwrap()
            .iter()
            .map(label)
            .collect()
    }

    #[test]
    fn ranges_include_both_ends_and_lists_keep_their_types() {
        assert_eq!(values("0.5..2.0:4", false), ["0.5", "1", "1.5", "2"]);
        assert_eq!(values("2..8:4", true), ["2", "4", "6", "8"]);
        // 0.1 steps are not whole: floats even where the file holds an integer.
        assert_eq!(values("0..0.3:4", true), ["0", "0.1", "0.2", "0.3"]);
        assert_eq!(values("-1..1:3", false), ["-1", "0", "1"]);
        let v = parse_values("s.toml", "x", 0, "2, 4.5,rk4,\"a,b\",[0,0,1],true", false).unwrap();
        assert_eq!(
            v,
            [
                Value::Integer(2),
                Value::Float(4.5),
                Value::String("rk4".into()),
                Value::String("a,b".into()),
                Value::Array(vec![
                    Value::Integer(0),
                    Value::Integer(0),
                    Value::Integer(1)
                ]),
                Value::Boolean(true),
            ]
        );
    }

    #[test]
    fn bad_specs_say_where() {
        let e = |spec: &str| parse_values("s.toml", spec, 0, spec, false).unwrap_err();
        let r = e("0.5..x:3");
        assert_eq!(r.col, 6, "{r}");
        assert!(r.message.contains("`x` is not a finite number"), "{r}");
        assert!(e("1..2").message.contains("without a count"));
        assert!(e("1..2:1").message.contains("at least 2"));
        assert!(e("1..2:z").message.contains("not a whole number"));
        assert!(e("1,,2").message.contains("empty value"));
        assert_eq!(e("1, [2").col, 4);
    }
}
