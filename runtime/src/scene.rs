//! Scene files (TOML): which body, initial state, loads, duration, model and integrator.
//!
//! ```toml
//! body = "planar_beam"
//! duration = 10.0          # s
//! output_interval = 0.01   # s
//! model = "perturbation"   # rigid | perturbation | full
//! [integrator]
//! method = "dopri5"        # or "rk4" / "exp_rk4" / "trapezoidal" with `step`,
//!                          # or "generalized_alpha" with `step` and `rho_inf`
//! rtol = 1e-9
//! atol = 1e-12
//! [initial]
//! r = [0.0, 0.0]
//! theta = 0.0
//! v = [0.0, 0.0]
//! omega = 0.0
//! q = [0.0, 0.0, 0.0, 0.0]
//! p = [0.0, 0.0, 0.0, 0.0]
//! # a spatial body instead: r = [x, y, z], v = [vx, vy, vz], omega = [wx, wy, wz] (body
//! # components), attitude = { axis = [0.0, 0.0, 1.0], angle = 0.5 } or
//! # quaternion = [e0, e1, e2, e3] (scalar first)
//! [loads.torque]           # keyed by the body's load names
//! kind = "bang_bang"
//! amplitude = 5.0
//! duration = 4.0
//! [validity]               # optional; ValidityThresholds has every key and its default
//! action = "warn"          # or "stop" / "relinearise"
//! deflection_ratio = 0.05
//! ```
//!
//! Load kinds: `constant`, `step`, `bang_bang`, `sine`, `sine_pulse` (one sine period:
//! `kind = "sine_pulse"`, `amplitude`, `period`, optional `start`) and `table`
//! ([`LoadProfile`]).
//!
//! Parsing checks the shape of the file (syntax, unknown keys, types) and every value that
//! needs no body (finite numbers, positive times and tolerances, output interval within the
//! run, load parameters); [`Scene::validate`] checks it against a body (number of modes, load
//! names), [`Scene::validate_body`] also against its motion kind (a planar block for a planar
//! body, a spatial one for a spatial body). Every error reads `file:line:col: key: what is wrong and what would be right`,
//! then the line with the culprit underlined; the source map kept in the scene lets
//! `validate` (and callers, through [`Scene::error_at`]) point into the file too.

use crate::exponential::ExpRk4;
use crate::implicit::GeneralizedAlpha;
use crate::loads::{LoadProfile, LoadSet, num};
use crate::monitor::ValidityThresholds;
use crate::ode::{AnySolver, Dopri5, IntegrateError, Integrator, OdeSystem, Rk4};
use crate::prescribed::{AngleLaw, Prescription};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;
use std::sync::Arc;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Which equations a scene integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Zero order only: the body as rigid.
    Rigid,
    /// Zero and first order together (theory §4.10).
    Perturbation,
    /// The full nonlinear model (reference).
    Full,
}

/// Integrator and its accuracy setting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorSpec {
    /// Adaptive Dormand–Prince 5(4).
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
        /// Largest step, s (default unbounded).
        #[serde(default)]
        h_max: Option<f64>,
        /// Step budget (default [`Dopri5::DEFAULT_MAX_STEPS`]).
        #[serde(default)]
        max_steps: Option<usize>,
    },
    /// Fixed-step RK4.
    Rk4 {
        /// Step, s.
        step: f64,
    },
    /// Fixed-step exponential Runge–Kutta of stiff order 4 (Hochbruck–Ostermann) with the stiff
    /// linear part frozen at the start.
    ExpRk4 {
        /// Step, s.
        step: f64,
    },
    /// Fixed-step trapezoidal rule (implicit, A-stable, order 2, no numerical damping), Newton
    /// on the generated Jacobian; the perturbation model runs it split ([`crate::split`]).
    Trapezoidal {
        /// Step, s.
        step: f64,
    },
    /// Fixed-step first-order generalized-α (Jansen–Whiting–Hulbert), order 2, with the
    /// highest modes damped to the spectral radius `rho_inf` per step; the perturbation model
    /// runs it split ([`crate::split`]).
    GeneralizedAlpha {
        /// Step, s.
        step: f64,
        /// High-frequency spectral radius, `0 ≤ rho_inf ≤ 1` (1: no damping, 0: the most).
        rho_inf: f64,
    },
}

impl IntegratorSpec {
    /// The configured Dormand–Prince integrator, if this is one.
    pub fn dopri5(&self) -> Option<Dopri5> {
        match *self {
            Self::Dopri5 {
                rtol,
                atol,
                h_max,
                max_steps,
            } => Some(Dopri5 {
                h_max: h_max.unwrap_or(f64::INFINITY),
                max_steps: max_steps.unwrap_or(Dopri5::DEFAULT_MAX_STEPS),
                ..Dopri5::new(rtol, atol)
            }),
            _ => None,
        }
    }

    /// The configured RK4 integrator, if this is one.
    pub fn rk4(&self) -> Option<Rk4> {
        match *self {
            Self::Rk4 { step } => Some(Rk4::new(step)),
            _ => None,
        }
    }
}

/// The scene's integrator runs directly: `scene.integrator.integrate(&mut ode, …)`, or is
/// stepped: `scene.integrator.solver(ode, t0, z0, t_stop)`.
impl Integrator for IntegratorSpec {
    type Solver<const N: usize, S: OdeSystem<N>> = AnySolver<N, S>;

    fn solver<const N: usize, S: OdeSystem<N>>(
        &self,
        sys: S,
        t0: f64,
        y0: SVector<f64, N>,
        t_stop: f64,
    ) -> Result<AnySolver<N, S>, IntegrateError> {
        Ok(match *self {
            Self::Dopri5 { .. } => AnySolver::Dopri5(
                self.dopri5()
                    .expect("a Dopri5 spec")
                    .solver(sys, t0, y0, t_stop)?,
            ),
            Self::Rk4 { step } => AnySolver::Rk4(Rk4::new(step).solver(sys, t0, y0, t_stop)?),
            Self::ExpRk4 { step } => {
                AnySolver::ExpRk4(ExpRk4::new(step).solver(sys, t0, y0, t_stop)?)
            }
            Self::Trapezoidal { step } => AnySolver::GeneralizedAlpha(
                GeneralizedAlpha::trapezoidal(step).solver(sys, t0, y0, t_stop)?,
            ),
            Self::GeneralizedAlpha { step, rho_inf } => AnySolver::GeneralizedAlpha(
                GeneralizedAlpha::new(step, rho_inf).solver(sys, t0, y0, t_stop)?,
            ),
        })
    }
}

/// Initial state: inertial position and orientation of the body frame, body-frame
/// quasi-velocities, modal coordinates and velocities.
///
/// A planar body takes `r = [x, y]`, `theta`, `v = [vx, vy]` and a number `omega`; a spatial
/// one `r = [x, y, z]`, `v = [vx, vy, vz]`, `omega = [ωx, ωy, ωz]` (body components) and its
/// attitude as `attitude = { axis = [..], angle = .. }` or `quaternion = [e0, e1, e2, e3]`
/// (identity if neither). Parsing refuses a block that mixes the two kinds;
/// [`Scene::validate_body`] refuses one of the other kind than the body. In the file `omega`
/// is one key; here a number lands in [`Initial::omega`], an array in [`Initial::omega_body`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "initial::RawInitial", into = "initial::RawInitial")]
pub struct Initial {
    /// `[Rx, Ry]` (planar) or `[Rx, Ry, Rz]` (spatial), m (inertial). A `Vec`, so that a wrong
    /// length is reported by the scene's checks in its own words (and at the value) rather
    /// than by serde. Omitted: zeros, three of them if the block is spatial.
    pub r: Vec<f64>,
    /// `θ`, rad (planar).
    pub theta: f64,
    /// `[Vx, Vy]` or `[Vx, Vy, Vz]`, m/s (body components); omitted as `r`.
    pub v: Vec<f64>,
    /// `ω`, rad/s (planar; 0 when `omega` is written as an array).
    pub omega: f64,
    /// Modal coordinates, one per mode (empty = all zero).
    pub q: Vec<f64>,
    /// Modal velocities, one per mode (empty = all zero).
    pub p: Vec<f64>,
    /// `[ωx, ωy, ωz]`, rad/s, body components (spatial): `omega` written as an array.
    pub omega_body: Option<Vec<f64>>,
    /// The initial attitude as a rotation from the inertial axes (spatial).
    pub attitude: Option<AxisAngle>,
    /// The initial attitude as a unit quaternion `[e0, e1, e2, e3]`, scalar first (spatial);
    /// normalised by [`spatial_initial`] (parsing refuses one off unit norm by more than
    /// [`QUATERNION_NORM_TOLERANCE`]).
    pub quaternion: Option<Vec<f64>>,
}

impl Default for Initial {
    /// A planar body at rest at the origin.
    fn default() -> Self {
        Self {
            r: vec![0.0; 2],
            theta: 0.0,
            v: vec![0.0; 2],
            omega: 0.0,
            q: Vec::new(),
            p: Vec::new(),
            omega_body: None,
            attitude: None,
            quaternion: None,
        }
    }
}

mod initial;
pub use initial::{AxisAngle, QUATERNION_NORM_TOLERANCE, spatial_initial};

/// A scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Name of the body (its `.body` file stem).
    pub body: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Interval between output samples, s.
    pub output_interval: f64,
    /// Which equations to integrate.
    pub model: ModelKind,
    /// Integrator settings.
    pub integrator: IntegratorSpec,
    /// Initial state.
    pub initial: Initial,
    /// Load profiles keyed by the body's load names; loads not listed are zero.
    #[serde(default)]
    pub loads: BTreeMap<String, LoadProfile>,
    /// Validity monitors: thresholds, spectral tolerance and interval, and the action at a
    /// crossing (`warn`, `stop`, `relinearise`; defaults of [`ValidityThresholds`]).
    #[serde(default)]
    pub validity: ValidityThresholds,
    /// Run the body's variant with geometric stiffening (theory §6.1; module `<body>_stiff`,
    /// generated when the `.body` declares `stiffening: geometric;`).
    #[serde(default)]
    pub stiffening: bool,
    /// Rigid coordinates that follow a law of time (theory §3.5), e.g.
    /// `theta = { law = "spin_up", rate = 6.0, ramp = 15.0 }`, `r = "fixed"`.
    #[serde(default)]
    pub prescribed: Prescription,
    /// Where each key sits in the source text, so that [`Scene::validate`] (which runs after
    /// parsing, once the body is known) can still point at `line:col`. Empty unless the scene
    /// came from [`Scene::from_toml_str`].
    #[serde(skip)]
    source: SourceMap,
}

/// The most output samples a scene may ask for: beyond this the output (one row per sample)
/// runs to gigabytes, which is a mistyped interval rather than a wish.
pub const MAX_OUTPUT_SAMPLES: f64 = 1e7;

/// A position in a scene file, with the line it is on for an excerpt.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub col: usize,
    /// The text of that line.
    pub source_line: String,
    /// How many characters from `col` to underline (at least 1).
    pub width: usize,
}

/// A scene could not be read or does not fit its body.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneError {
    /// The TOML is malformed or does not match the scene's shape.
    Parse {
        /// File the scene came from.
        path: String,
        /// Dotted key the error is at, when it could be located (e.g. `initial.q`).
        key: Option<String>,
        /// What is wrong and what was expected.
        message: String,
        /// Where in the file, when known.
        at: Option<Location>,
    },
    /// A value is out of range or does not match the body.
    Invalid {
        /// File the scene came from.
        path: String,
        /// Dotted key of the offending value.
        key: String,
        /// What is wrong and what was expected.
        reason: String,
        /// Where in the file, when known.
        at: Option<Location>,
    },
}

impl SceneError {
    /// The dotted key the error is about, if known.
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Parse { key, .. } => key.as_deref(),
            Self::Invalid { key, .. } => Some(key),
        }
    }

    /// Where in the file the error is, if known.
    pub fn location(&self) -> Option<&Location> {
        match self {
            Self::Parse { at, .. } | Self::Invalid { at, .. } => at.as_ref(),
        }
    }
}

/// `path:line:col: `key`: message`, then the line with the offending part underlined.
impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (path, key, message, at) = match self {
            Self::Parse {
                path,
                key,
                message,
                at,
            } => (path, key.as_deref(), message, at),
            Self::Invalid {
                path,
                key,
                reason,
                at,
            } => (path, Some(key.as_str()), reason, at),
        };
        write!(f, "{path}:")?;
        if let Some(at) = at {
            write!(f, "{}:{}:", at.line, at.col)?;
        }
        if let Some(key) = key {
            write!(f, " `{key}`:")?;
        }
        write!(f, " {message}")?;
        if let Some(at) = at {
            let gutter = " ".repeat(at.line.to_string().len());
            let pad = " ".repeat(at.col.saturating_sub(1));
            let marks = "^".repeat(at.width);
            write!(
                f,
                "\n{gutter} |\n{} | {}\n{gutter} | {pad}{marks}",
                at.line, at.source_line
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

/// One key of the source: where the key and its value are, and the value's length if it is an
/// array (toml reports a wrong length without a span; the length finds the culprit).
#[derive(Debug, Clone)]
struct Entry {
    key: Range<usize>,
    value: Range<usize>,
    len: Option<usize>,
}

/// Spans of every key of a scene's TOML, by dotted path: `initial.q`, `initial.q[2]`,
/// `loads.torque.points[1][0]`.
#[derive(Debug, Clone, Default)]
struct SourceMap {
    text: Arc<str>,
    entries: BTreeMap<String, Entry>,
}

/// Where a value was written is not part of the scene: two scenes with equal values are equal.
impl PartialEq for SourceMap {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl SourceMap {
    fn new(text: &str, doc: &Spanned<DeTable<'_>>) -> Self {
        let mut map = Self {
            text: text.into(),
            entries: BTreeMap::new(),
        };
        map.table("", doc.get_ref());
        map
    }

    fn table(&mut self, prefix: &str, table: &DeTable<'_>) {
        for (k, v) in table.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            self.value(path, k.span(), v);
        }
    }

    fn value(&mut self, path: String, key: Range<usize>, v: &Spanned<DeValue<'_>>) {
        let mut len = None;
        match v.get_ref() {
            DeValue::Table(t) => self.table(&path, t),
            DeValue::Array(a) => {
                len = Some(a.len());
                for (i, e) in a.iter().enumerate() {
                    self.value(format!("{path}[{i}]"), e.span(), e);
                }
            }
            _ => {}
        }
        let value = v.span();
        self.entries.insert(path, Entry { key, value, len });
    }

    /// The location of `span`, if it lies in the text.
    fn at(&self, span: Range<usize>) -> Option<Location> {
        location(&self.text, span)
    }

    /// The value at `path`, else the nearest enclosing key that was written (a defaulted field
    /// is reported at its table).
    fn value_at(&self, path: &str) -> Option<Location> {
        let mut p = path;
        loop {
            if let Some(e) = self.entries.get(p) {
                return self.at(e.value.clone());
            }
            p = &p[..p.rfind(['.', '['])?];
        }
    }

    /// The key at `path` (for a table, its name in the header), else as [`Self::value_at`].
    fn key_at(&self, path: &str) -> Option<Location> {
        match self.entries.get(path) {
            Some(e) => self.at(e.key.clone()),
            None => self.value_at(path),
        }
    }

    /// The one written path whose last key is `name` (`initial.theat` for `theat`).
    fn only_path_ending(&self, name: &str) -> Option<&str> {
        let dotted = format!(".{name}");
        let mut hits = self
            .entries
            .keys()
            .filter(|p| *p == name || p.ends_with(&dotted));
        match (hits.next(), hits.next()) {
            (Some(p), None) => Some(p.as_str()),
            _ => None,
        }
    }

    /// The one scalar written under `prefix` whose value is what serde shows in a type error
    /// (`floating point `1500000.0``, `string "0.9 N m"`, `boolean `true``).
    fn only_value_showing(&self, prefix: &str, shown: &str) -> Option<String> {
        let (kind, value) = shown
            .split_once([' ', '`', '"'])
            .map_or((shown, ""), |(k, _)| {
                let v =
                    shown[k.len()..].trim_start_matches(|c: char| c.is_alphabetic() || c == ' ');
                (k, v.trim_matches(['`', '"']))
            });
        let under = |p: &str| prefix.is_empty() || p.starts_with(&format!("{prefix}."));
        let matches = |text: &str| match kind {
            "floating" | "integer" => {
                let clean = text.replace('_', "");
                matches!((clean.parse::<f64>(), value.parse::<f64>()), (Ok(a), Ok(b)) if a == b)
            }
            "string" => text.trim_matches(['"', '\'']) == value,
            "boolean" => text == value,
            _ => false,
        };
        let mut hits = self.entries.iter().filter(|(p, e)| {
            e.len.is_none()
                && under(p)
                && self
                    .text
                    .get(e.value.clone())
                    .is_some_and(|t| matches(t.trim()))
        });
        match (hits.next(), hits.next()) {
            (Some((p, _)), None) => Some(p.clone()),
            _ => None,
        }
    }

    /// The innermost written key whose value holds byte `pos`.
    fn path_at(&self, pos: usize) -> Option<&str> {
        self.entries
            .iter()
            .filter(|(_, e)| e.value.start <= pos && pos < e.value.end.max(e.value.start + 1))
            .min_by_key(|(_, e)| e.value.len())
            .map(|(p, _)| p.as_str())
    }
}

/// Line, column and line text of the start of `span` in `text`; the underline stops at the
/// end of the line.
fn location(text: &str, span: Range<usize>) -> Option<Location> {
    let start = span.start.min(text.len());
    if !text.is_char_boundary(start) {
        return None;
    }
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let source_line = text[line_start..line_end].trim_end_matches('\r');
    let col = text[line_start..start].chars().count() + 1;
    let end = span.end.clamp(start, line_end.max(start));
    let width = text.get(start..end).map_or(1, |s| s.chars().count()).max(1);
    Some(Location {
        line: text[..line_start].matches('\n').count() + 1,
        col,
        source_line: source_line.to_string(),
        width,
    })
}

/// The dotted key at byte `pos` of `src`: the nearest `[table]` header above it joined with the
/// key of the `key = value` line that holds `pos`. Textual, for syntax errors, when there is
/// no parsed document to ask.
fn key_near(src: &str, pos: usize) -> Option<String> {
    let pos = pos.min(src.len());
    let before = src.get(..pos)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let mut key = None;
    let mut header = None;
    // Walk lines backwards from the error line.
    let mut lines: Vec<&str> = src[..line_start].lines().collect();
    let line_end = src[line_start..]
        .find('\n')
        .map_or(src.len(), |i| line_start + i);
    lines.push(&src[line_start..line_end]);
    for line in lines.iter().rev() {
        let t = line.trim_start();
        if t.starts_with('[') {
            let h = t.trim_start_matches('[');
            let h = h.split(']').next().unwrap_or("").trim();
            header = Some(h.to_string());
            break;
        }
        if key.is_none()
            && !t.starts_with('#')
            && let Some((k, _)) = t.split_once('=')
        {
            key = Some(k.trim().trim_matches('"').to_string());
        }
    }
    match (header, key) {
        (Some(h), Some(k)) => Some(format!("{h}.{k}")),
        (Some(h), None) => Some(h),
        (None, Some(k)) => Some(k),
        (None, None) => None,
    }
}

/// The names quoted in backticks in a serde message: for `unknown field `x`, expected one of
/// `a`, `b``, the wrong name then the allowed ones.
fn backticked(message: &str) -> Vec<&str> {
    message.split('`').skip(1).step_by(2).collect()
}

/// Edit distance in characters, a swap of neighbours counting as one edit (optimal string
/// alignment): `theat` is one edit from `theta`.
fn edit_distance(a: &str, b: &str) -> usize {
    strsim::osa_distance(a, b)
}

/// The candidate closest to `word`, if close enough to be a typo of it (a third of its
/// letters wrong at most, ignoring case). Public for callers that check names against a list
/// of their own (the command line's registry of bodies).
pub fn did_you_mean<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let lower = word.to_lowercase();
    candidates
        .iter()
        .map(|&c| (edit_distance(&lower, &c.to_lowercase()), c))
        .filter(|&(d, c)| d <= (c.chars().count() / 3).max(1))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// `did you mean `x`? The keys here are …` (or just the list when nothing is close), names in
/// `quote` and the list joined with `and`/`or` as `conj` says.
fn suggestion(word: &str, candidates: &[&str], what: &str, conj: &str, quote: &str) -> String {
    let list = listing(candidates, conj, quote);
    match did_you_mean(word, candidates) {
        Some(c) => {
            let mut w = what.chars();
            let what: String = w
                .next()
                .map_or(String::new(), |f| f.to_uppercase().chain(w).collect());
            format!("did you mean {quote}{c}{quote}? {what} {list}")
        }
        None => format!("{what} {list}"),
    }
}

/// `a`, `b` and `c` (or `or`).
fn listing(names: &[&str], conj: &str, quote: &str) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("{quote}{n}{quote}")).collect();
    match quoted.split_last() {
        None => "(none)".to_string(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} {conj} {last}", rest.join(", ")),
    }
}

/// What a scene key holds (a phrase that follows "`key` is"), for messages about a missing or
/// wrong value.
fn expected(key: &str) -> Option<&'static str> {
    Some(match key {
        "body" => "the registry name of the body, its `.body` file stem, e.g. `body = \"arm\"`",
        "duration" => "the simulated time in s, e.g. `duration = 10.0`",
        "output_interval" => "the time between output samples in s, e.g. `output_interval = 0.01`",
        "model" => "`\"rigid\"`, `\"perturbation\"` or `\"full\"`, e.g. `model = \"perturbation\"`",
        "integrator" => {
            "a table: `method = \"dopri5\"` with `rtol` and `atol`, `method = \"rk4\"`, `\"exp_rk4\"` or `\"trapezoidal\"` with `step`, or `method = \"generalized_alpha\"` with `step` and `rho_inf`"
        }
        "initial" => {
            "a table of `r`, `theta`, `v`, `omega`, `q` and `p` (a spatial body: `attitude` or `quaternion` instead of `theta`), each optional"
        }
        "r" => "the position `[x, y]` (spatial: `[x, y, z]`) in m, e.g. `r = [0.0, 0.0]`",
        "v" => {
            "the body-frame velocity `[vx, vy]` (spatial: `[vx, vy, vz]`) in m/s, e.g. `v = [0.0, 0.0]`"
        }
        "theta" => "the angle in rad, e.g. `theta = 0.0`",
        "omega" => {
            "the angular rate in rad/s, e.g. `omega = 1.0` (spatial: body components `[ωx, ωy, ωz]`)"
        }
        "quaternion" => {
            "the attitude as a unit quaternion, scalar first, e.g. `quaternion = [1.0, 0.0, 0.0, 0.0]`"
        }
        "attitude" => {
            "the attitude as a rotation, e.g. `attitude = { axis = [0.0, 0.0, 1.0], angle = 0.5 }`"
        }
        "axis" => "the rotation axis `[x, y, z]`, e.g. `axis = [0.0, 0.0, 1.0]`",
        "angle" => "the rotation angle in rad, e.g. `angle = 0.5`",
        "q" => "the modal coordinates, one per mode, e.g. `q = [0.0, 0.0, 0.0, 0.0]`",
        "p" => "the modal velocities, one per mode, e.g. `p = [0.0, 0.0, 0.0, 0.0]`",
        "method" => {
            "`\"dopri5\"`, `\"rk4\"`, `\"exp_rk4\"`, `\"trapezoidal\"` or `\"generalized_alpha\"`"
        }
        "rtol" => "the relative tolerance, e.g. `rtol = 1e-9`",
        "atol" => "the absolute tolerance, e.g. `atol = 1e-12`",
        "step" => "the fixed step in s, e.g. `step = 1e-3`",
        "rho_inf" => "the high-frequency spectral radius in [0, 1], e.g. `rho_inf = 0.8`",
        "h_max" => "the largest step in s, e.g. `h_max = 0.01`",
        "max_steps" => "the step budget, a whole number, e.g. `max_steps = 1000000`",
        "kind" => {
            "the profile: `\"constant\"`, `\"step\"`, `\"bang_bang\"`, `\"sine\"`, `\"sine_pulse\"` or `\"table\"`"
        }
        "amplitude" => "the peak magnitude in N or N m, e.g. `amplitude = 1.0`",
        "value" => "the magnitude in N or N m, e.g. `value = 1.0`",
        "frequency" => "the frequency in Hz, e.g. `frequency = 0.5`",
        "period" => "the length of the pulse in s, e.g. `period = 4.0`",
        "points" => "a list of `[t, u]` pairs, e.g. `points = [[0.0, 0.0], [1.0, 2.0]]`",
        "action" => "`\"warn\"`, `\"stop\"` or `\"relinearise\"`, e.g. `action = \"stop\"`",
        _ => return None,
    })
}

/// Serde's wording for a type, in the user's terms.
fn plain_types(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a whole number ≥ 0")
        .replace("expected a sequence", "expected an array")
        .replace("expected an array of length 2", "expected a pair `[t, u]`")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
}

/// A syntax error in the user's terms: toml's message, with what to write instead for the
/// usual slips.
fn syntax_message(message: &str, src: &str, pos: usize) -> String {
    let message = message.trim_end().replace('\n', "; ");
    let before = src.get(..pos).unwrap_or(src);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = src[line_start..].lines().next().unwrap_or("");
    // `key =` with nothing (or only a comment) after it.
    if let Some((k, rest)) = line.split_once('=') {
        let rest = rest.trim_start();
        if (rest.is_empty() || rest.starts_with('#')) && !k.trim().is_empty() {
            return format!(
                "invalid TOML: `{}` has no value: write one after `=`",
                k.trim()
            );
        }
    }
    let hint = if message.contains("duplicate key") {
        "; each key (and table) may be given once: remove or merge the repeated one"
    } else if message.contains("basic string") {
        "; a string must be closed on its line with `\"`"
    } else {
        ""
    };
    format!("invalid TOML: {message}{hint}")
}

impl SourceMap {
    /// A deserialisation error in the user's terms: the message, the key it is about and where
    /// in the file (toml reports some errors at the table that holds the culprit, some without
    /// a span at all; the culprit is then found by name or shape).
    fn explain(&self, e: &toml::de::Error) -> (String, Option<String>, Option<Location>) {
        let message = e.message().trim_end();
        let names = backticked(message);
        let key = e
            .span()
            .and_then(|sp| self.path_at(sp.start))
            .map(str::to_string);
        let here = e.span().and_then(|sp| self.at(sp));
        let join = |k: &Option<String>, field: &str| match k {
            Some(k) if !k.is_empty() => format!("{k}.{field}"),
            _ => field.to_string(),
        };
        if message.starts_with("unknown field") && !names.is_empty() {
            let (wrong, allowed) = (names[0], &names[1..]);
            let text = if allowed.is_empty() {
                format!("unknown key `{wrong}`; this table takes no keys")
            } else {
                format!(
                    "unknown key `{wrong}`; {}",
                    suggestion(wrong, allowed, "the keys here are", "and", "`")
                )
            };
            // Inside a tagged table (`[integrator]`, `[loads.*]`) toml gives no span: find
            // the key by its name, if it is written once.
            let path = match &key {
                Some(k) if k == wrong || k.ends_with(&format!(".{wrong}")) => k.clone(),
                Some(_) => join(&key, wrong),
                None => self
                    .only_path_ending(wrong)
                    .map_or(wrong.to_string(), str::to_string),
            };
            let at = self.key_at(&path).or(here);
            return (text, Some(path), at);
        }
        if message.starts_with("unknown variant") && !names.is_empty() {
            let (wrong, allowed) = (names[0], &names[1..]);
            let text = format!(
                "unknown value \"{wrong}\"; {}",
                suggestion(wrong, allowed, "expected", "or", "\"")
            );
            return (text, key, here);
        }
        if message.starts_with("missing field") && !names.is_empty() {
            let field = names[0];
            let what = expected(field).map_or(String::new(), |w| format!(": {w}"));
            if key.as_deref().is_none_or(str::is_empty) {
                // Missing at the top level: point at the first top-level key, where it goes.
                let at = self
                    .entries
                    .iter()
                    .filter(|(p, _)| !p.contains(['.', '[']))
                    .min_by_key(|(_, e)| e.key.start)
                    .and_then(|(_, e)| self.at(e.key.clone()));
                let text = format!(
                    "missing key `{field}` at the top level (before the first `[table]`){what}"
                );
                return (text, Some(field.to_string()), at.or(here));
            }
            let text = format!("missing key `{field}`{what}");
            return (text, Some(join(&key, field)), here);
        }
        // `invalid length 3, expected 2 elements in sequence`: inside a tagged table there is
        // no span; the culprit is the array of that length under the table.
        if let Some(rest) = message.strip_prefix("invalid length ")
            && let Some((n, rest)) = rest.split_once(", expected ")
            && let Ok(n) = n.parse::<usize>()
        {
            let prefix = key.clone().unwrap_or_default();
            let culprit = self
                .entries
                .iter()
                .filter(|(p, e)| p.starts_with(prefix.as_str()) && e.len == Some(n))
                .min_by_key(|(_, e)| e.value.start);
            if let Some((path, e)) = culprit {
                let want = rest.split_whitespace().next().unwrap_or("?");
                let text = if path.contains(".points[") && want == "2" {
                    format!("expected a pair `[t, u]`, got {n} values")
                } else {
                    format!("expected {want} values, got {n}")
                };
                return (text, Some(path.clone()), self.at(e.value.clone()));
            }
        }
        // A wrong type inside a tagged table comes at the table: find the value serde shows.
        let (mut key, mut here) = (key, here);
        if let Some(rest) = message.strip_prefix("invalid type: ")
            && let Some((shown, _)) = rest.split_once(", expected")
            && let Some(path) = self.only_value_showing(key.as_deref().unwrap_or(""), shown)
        {
            here = self.value_at(&path);
            key = Some(path);
        }
        // A wrong type: say what the key holds.
        let what = key
            .as_deref()
            .and_then(|k| expected(k.rsplit('.').next().unwrap_or(k)));
        let text = match what {
            Some(w) if message.starts_with("invalid type") => {
                let k = key.as_deref().unwrap_or_default();
                let k = k.rsplit('.').next().unwrap_or(k);
                format!("{}: `{k}` is {w}", plain_types(message))
            }
            _ => plain_types(message),
        };
        (text, key, here)
    }
}

impl Scene {
    /// Parse a scene from TOML text; `path` names the source in errors. Checks the shape
    /// (keys, types) and every value that needs no body: finite numbers, positive times and
    /// tolerances, the load parameters. Errors carry `line:col`.
    pub fn from_toml_str(s: &str, path: &str) -> Result<Scene, SceneError> {
        let parse_error =
            |message: String, key: Option<String>, at: Option<Location>| SceneError::Parse {
                path: path.to_string(),
                key,
                message,
                at,
            };
        let doc = DeTable::parse(s).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let message = syntax_message(e.message(), s, span.start);
            parse_error(message, key_near(s, span.start), location(s, span))
        })?;
        let source = SourceMap::new(s, &doc);
        let mut scene: Scene = toml::from_str(s).map_err(|e| {
            let (message, key, at) = source.explain(&e);
            parse_error(message, key, at)
        })?;
        scene.source = source;
        scene.check_values(path)?;
        Ok(scene)
    }

    /// An error about the value at the dotted `key` (`body`, `loads.torque.start`), located in
    /// the file when the scene came from [`Scene::from_toml_str`] (at the nearest written
    /// enclosing key if `key` itself was defaulted). For checks made by the caller, e.g. that
    /// `body` names a known body.
    pub fn error_at(
        &self,
        path: &str,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> SceneError {
        self.invalid(path, key, reason)
    }

    fn invalid(&self, path: &str, key: impl Into<String>, reason: impl Into<String>) -> SceneError {
        let key = key.into();
        SceneError::Invalid {
            at: self.source.value_at(&key),
            path: path.to_string(),
            key,
            reason: reason.into(),
        }
    }

    /// `v` must be finite and positive; `what` says what the key holds.
    fn positive(&self, path: &str, key: &str, v: f64, what: &str) -> Result<(), SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.invalid(
                path,
                key,
                format!("must be a finite number > 0 ({what}), got {}", num(v)),
            ))
        }
    }

    /// Range checks that need no body.
    fn check_values(&self, path: &str) -> Result<(), SceneError> {
        let bad = |key: &str, reason: String| Err(self.invalid(path, key, reason));
        let positive = |key: &str, v: f64, what: &str| self.positive(path, key, v, what);
        if self.body.trim().is_empty() {
            bad(
                "body",
                format!("must not be empty: {}", expected("body").unwrap_or("")),
            )?;
        }
        positive("duration", self.duration, "the simulated time in s")?;
        positive(
            "output_interval",
            self.output_interval,
            "the time between output samples in s",
        )?;
        if self.output_interval > self.duration {
            bad(
                "output_interval",
                format!(
                    "{} s is longer than the run (duration = {} s): use at most the duration, e.g. {}",
                    num(self.output_interval),
                    num(self.duration),
                    num(self.duration / 100.0)
                ),
            )?;
        }
        let samples = self.duration / self.output_interval;
        if samples > MAX_OUTPUT_SAMPLES {
            bad(
                "output_interval",
                format!(
                    "asks for {samples:.3e} output samples over {} s, more than the {MAX_OUTPUT_SAMPLES:e} a run may write: use at least {:e} s",
                    self.duration,
                    self.duration / MAX_OUTPUT_SAMPLES
                ),
            )?;
        }
        self.check_integrator(path)?;
        self.check_initial(path)?;
        for (name, profile) in &self.loads {
            self.check_load(path, name, profile)?;
        }
        let v = &self.validity;
        match self.prescribed.theta {
            Some(AngleLaw::Spin { rate }) => {
                if !rate.is_finite() {
                    bad(
                        "prescribed.theta.rate",
                        format!("must be a finite number, got {}", num(rate)),
                    )?;
                }
            }
            Some(AngleLaw::SpinUp { rate, ramp }) => {
                if !rate.is_finite() {
                    bad(
                        "prescribed.theta.rate",
                        format!("must be a finite number, got {}", num(rate)),
                    )?;
                }
                positive("prescribed.theta.ramp", ramp, "the spin-up time in s")?;
            }
            Some(AngleLaw::Fixed) | None => {}
        }
        if let Some(floor) = v.omega_ref {
            positive("validity.omega_ref", floor, "a rate in rad/s")?;
        }
        for (key, x) in [
            ("validity.rate_ratio", v.rate_ratio),
            ("validity.rotation", v.rotation),
            ("validity.deflection_ratio", v.deflection_ratio),
            ("validity.slope", v.slope),
            ("validity.spin_ratio", v.spin_ratio),
            ("validity.growth_rate", v.growth_rate),
        ] {
            positive(key, x, "a threshold")?;
        }
        if !(v.spectral_gate >= 0.0 && v.spectral_gate.is_finite()) {
            bad(
                "validity.spectral_gate",
                format!(
                    "must be a finite number ≥ 0 (the driving ratio below which no spectrum is \
                     taken; 0: always), got {}",
                    num(v.spectral_gate)
                ),
            )?;
        }
        positive(
            "validity.spectral_interval",
            v.spectral_interval,
            "the time between spectra in s, e.g. 0.1",
        )?;
        Ok(())
    }

    fn check_integrator(&self, path: &str) -> Result<(), SceneError> {
        let bad = |key: &str, reason: String| Err(self.invalid(path, key, reason));
        let positive = |key: &str, v: f64, what: &str| self.positive(path, key, v, what);
        match self.integrator {
            IntegratorSpec::Dopri5 {
                rtol,
                atol,
                h_max,
                max_steps,
            } => {
                positive("integrator.rtol", rtol, "a relative tolerance, e.g. 1e-9")?;
                // Below this the step-size control only chases rounding (the integrator
                // refuses it too, but without a location).
                if rtol < 10.0 * f64::EPSILON {
                    bad(
                        "integrator.rtol",
                        format!(
                            "{} is below 10 machine epsilons ({:.1e}), which no step can meet: use at least that",
                            num(rtol),
                            10.0 * f64::EPSILON
                        ),
                    )?;
                }
                // With atol = 0 a state component at zero (a mode at rest) has no error scale.
                positive("integrator.atol", atol, "an absolute tolerance, e.g. 1e-12")?;
                if let Some(h) = h_max {
                    positive(
                        "integrator.h_max",
                        h,
                        "the largest step in s; omit it for no bound",
                    )?;
                }
                if max_steps == Some(0) {
                    bad(
                        "integrator.max_steps",
                        format!(
                            "must be at least 1 (omit it for the default {})",
                            Dopri5::DEFAULT_MAX_STEPS
                        ),
                    )?;
                }
            }
            IntegratorSpec::Rk4 { step }
            | IntegratorSpec::ExpRk4 { step }
            | IntegratorSpec::Trapezoidal { step }
            | IntegratorSpec::GeneralizedAlpha { step, .. } => {
                if let IntegratorSpec::GeneralizedAlpha { rho_inf, .. } = self.integrator
                    && !(0.0..=1.0).contains(&rho_inf)
                {
                    bad(
                        "integrator.rho_inf",
                        format!(
                            "{} is outside [0, 1]: the high-frequency spectral radius, 1 for no damping (the trapezoidal rule), 0 for the most, e.g. 0.8",
                            num(rho_inf)
                        ),
                    )?;
                }
                positive("integrator.step", step, "the fixed step in s, e.g. 1e-3")?;
                if step > self.duration {
                    bad(
                        "integrator.step",
                        format!(
                            "{} s is longer than the whole run (duration = {} s): use a step of at most the duration",
                            num(step),
                            num(self.duration)
                        ),
                    )?;
                }
                let steps = self.duration / step;
                if steps > Rk4::DEFAULT_MAX_STEPS as f64 {
                    bad(
                        "integrator.step",
                        format!(
                            "needs {steps:.3e} steps over {} s, more than the step budget of {}: use at least {:e} s",
                            self.duration,
                            Rk4::DEFAULT_MAX_STEPS,
                            self.duration / Rk4::DEFAULT_MAX_STEPS as f64
                        ),
                    )?;
                }
            }
        }
        Ok(())
    }

    fn check_load(&self, path: &str, name: &str, profile: &LoadProfile) -> Result<(), SceneError> {
        let key = format!("loads.{name}");
        profile
            .check()
            .map_err(|e| self.invalid(path, format!("{key}.{}", e.field), e.reason))?;
        if let Some(start) = profile.start()
            && start >= self.duration
        {
            return Err(self.invalid(
                path,
                format!("{key}.start"),
                format!(
                    "the load starts at t = {} s, at or after the end of the run (duration = {} s), so it never acts: start it earlier or lengthen the run",
                    num(start),
                    num(self.duration)
                ),
            ));
        }
        Ok(())
    }

    /// The registry name of the module the scene runs: `body`, or `<body>_stiff` with
    /// stiffening.
    pub fn module(&self) -> String {
        if self.stiffening {
            format!("{}_stiff", self.body)
        } else {
            self.body.clone()
        }
    }

    /// Check the scene against a body with `n_modes` elastic coordinates and the given load
    /// names. `path` names the source in errors.
    pub fn validate(
        &self,
        path: &str,
        n_modes: usize,
        load_names: &[&str],
    ) -> Result<(), SceneError> {
        for (key, v) in [
            ("initial.q", &self.initial.q),
            ("initial.p", &self.initial.p),
        ] {
            if !v.is_empty() && v.len() != n_modes {
                return Err(self.invalid(
                    path,
                    key,
                    format!(
                        "expected {n_modes} values (the body `{}` has {n_modes} modes), got {}; omit it for all zeros",
                        self.body,
                        v.len()
                    ),
                ));
            }
        }
        for name in self.loads.keys() {
            if !load_names.contains(&name.as_str()) {
                let key = format!("loads.{name}");
                let reason = if load_names.is_empty() {
                    format!("the body `{}` has no loads: remove `[{key}]`", self.body)
                } else {
                    format!(
                        "the body `{}` has no load `{name}`; {}",
                        self.body,
                        suggestion(
                            name,
                            load_names,
                            if load_names.len() == 1 {
                                "its only load is"
                            } else {
                                "its loads are"
                            },
                            "and",
                            "`"
                        )
                    )
                };
                return Err(SceneError::Invalid {
                    at: self.source.key_at(&key),
                    path: path.to_string(),
                    key,
                    reason,
                });
            }
        }
        Ok(())
    }

    /// Load profiles in the body's load order; loads the scene does not mention are zero.
    pub fn load_set(&self, load_names: &[&str]) -> LoadSet {
        LoadSet::new(
            load_names
                .iter()
                .map(|n| {
                    self.loads
                        .get(*n)
                        .cloned()
                        .unwrap_or_else(LoadProfile::zero)
                })
                .collect(),
        )
    }

    /// Output times `0, Δ, 2Δ, …` up to and including `duration` (the last one is `duration`
    /// exactly, even when `duration` is not a multiple of `Δ`).
    pub fn output_times(&self) -> Vec<f64> {
        let n = (self.duration / self.output_interval * (1.0 - 1e-12)).ceil() as usize;
        let mut t: Vec<f64> = (0..n).map(|i| i as f64 * self.output_interval).collect();
        t.push(self.duration);
        t
    }

    /// Modal coordinates with the empty default expanded to `n_modes` zeros.
    pub fn initial_q(&self, n_modes: usize) -> Vec<f64> {
        expand(&self.initial.q, n_modes)
    }

    /// Modal velocities with the empty default expanded to `n_modes` zeros.
    pub fn initial_p(&self, n_modes: usize) -> Vec<f64> {
        expand(&self.initial.p, n_modes)
    }
}

fn expand(v: &[f64], n: usize) -> Vec<f64> {
    if v.is_empty() {
        vec![0.0; n]
    } else {
        v.to_vec()
    }
}

#[cfg(test)]
mod tests;
