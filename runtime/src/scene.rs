//! Scene files (TOML): which body, initial state, loads, duration, model and integrator.
//!
//! ```toml
//! body = "planar_beam"
//! duration = 10.0          # s
//! output_interval = 0.01   # s
//! model = "perturbation"   # rigid | perturbation | full
//! [integrator]
//! method = "dopri5"        # or "rk4" / "exp_rk4" with `step`
//! rtol = 1e-9
//! atol = 1e-12
//! [initial]
//! r = [0.0, 0.0]
//! theta = 0.0
//! v = [0.0, 0.0]
//! omega = 0.0
//! q = [0.0, 0.0, 0.0, 0.0]
//! p = [0.0, 0.0, 0.0, 0.0]
//! [loads.torque]           # keyed by the body's load names
//! kind = "bang_bang"
//! amplitude = 5.0
//! duration = 4.0
//! ```
//!
//! Parsing checks the shape of the file (unknown keys, types); [`Scene::validate`] checks it
//! against a body (number of modes, load names). Every error names the offending key.

use crate::exponential::ExpRk4;
use crate::loads::{LoadProfile, LoadSet};
use crate::monitor::ValidityThresholds;
use crate::ode::{Dopri5, IntegrateError, Integrator, OdeSystem, Outcome, Rk4};
use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::ops::ControlFlow;

/// Which equations a scene integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Zero order only: the body as rigid.
    Rigid,
    /// Zero and first order together (THEORY 4.10).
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
            Self::Rk4 { .. } | Self::ExpRk4 { .. } => None,
        }
    }

    /// The configured RK4 integrator, if this is one.
    pub fn rk4(&self) -> Option<Rk4> {
        match *self {
            Self::Rk4 { step } => Some(Rk4::new(step)),
            Self::Dopri5 { .. } | Self::ExpRk4 { .. } => None,
        }
    }
}

/// The scene's integrator runs directly: `scene.integrator.integrate(&mut ode, …)`.
impl Integrator for IntegratorSpec {
    fn integrate<const N: usize, S, O>(
        &self,
        sys: &mut S,
        t0: f64,
        y0: SVector<f64, N>,
        t_out: &[f64],
        observer: O,
    ) -> Result<Outcome<N>, IntegrateError>
    where
        S: OdeSystem<N>,
        O: FnMut(f64, &SVector<f64, N>) -> ControlFlow<()>,
    {
        match *self {
            Self::Dopri5 { .. } => self
                .dopri5()
                .expect("a Dopri5 spec")
                .integrate(sys, t0, y0, t_out, observer),
            Self::Rk4 { step } => Rk4::new(step).integrate(sys, t0, y0, t_out, observer),
            Self::ExpRk4 { step } => ExpRk4::new(step).integrate(sys, t0, y0, t_out, observer),
        }
    }
}

/// Initial state of a planar body: inertial position and orientation of the body frame,
/// body-frame quasi-velocities, modal coordinates and velocities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// `[Rx, Ry]`, m (inertial). A `Vec` so that a wrong length is an error: serde's fixed
    /// arrays silently ignore extra TOML elements.
    #[serde(default = "zero2")]
    pub r: Vec<f64>,
    /// `θ`, rad.
    #[serde(default)]
    pub theta: f64,
    /// `[Vx, Vy]`, m/s (body components).
    #[serde(default = "zero2")]
    pub v: Vec<f64>,
    /// `ω`, rad/s.
    #[serde(default)]
    pub omega: f64,
    /// Modal coordinates, one per mode (empty = all zero).
    #[serde(default)]
    pub q: Vec<f64>,
    /// Modal velocities, one per mode (empty = all zero).
    #[serde(default)]
    pub p: Vec<f64>,
}

fn zero2() -> Vec<f64> {
    vec![0.0; 2]
}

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
    /// Validity thresholds for the perturbation model (defaults of [`ValidityThresholds`]).
    #[serde(default)]
    pub validity: ValidityThresholds,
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
        /// toml's message, with line, column and an excerpt.
        message: String,
    },
    /// A value is out of range or does not match the body.
    Invalid {
        /// File the scene came from.
        path: String,
        /// Dotted key of the offending value.
        key: String,
        /// What is wrong and what was expected.
        reason: String,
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
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parse {
                path,
                key: Some(key),
                message,
            } => write!(f, "{path}: in `{key}`: {message}"),
            Self::Parse {
                path,
                key: None,
                message,
            } => write!(f, "{path}: {message}"),
            Self::Invalid { path, key, reason } => write!(f, "{path}: `{key}`: {reason}"),
        }
    }
}

impl std::error::Error for SceneError {}

/// The dotted key at byte `pos` of `src`: the nearest `[table]` header above it joined with the
/// key of the `key = value` line that holds `pos` (or starts the multi-line value holding it).
/// Textual on purpose: the error already carries line and column, this only names the key.
fn key_at(src: &str, pos: usize) -> Option<String> {
    let pos = pos.min(src.len());
    let before = &src[..pos];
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

/// The key named in an `unknown field` message, for errors whose span covers a whole table.
fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.split("unknown field `").nth(1)?;
    rest.split('`').next()
}

impl Scene {
    /// Parse a scene from TOML text; `path` names the source in errors.
    pub fn from_toml_str(s: &str, path: &str) -> Result<Scene, SceneError> {
        let scene: Scene = toml::from_str(s).map_err(|e| {
            let mut key = e.span().and_then(|sp| key_at(s, sp.start));
            // toml points an unknown key at the table that holds it: append the key itself.
            if let Some(field) = unknown_field(e.message()) {
                key = Some(match key {
                    Some(k) if !k.ends_with(field) => format!("{k}.{field}"),
                    Some(k) => k,
                    None => field.to_string(),
                });
            }
            SceneError::Parse {
                path: path.to_string(),
                key,
                message: e.to_string(),
            }
        })?;
        scene.check_values(path)?;
        Ok(scene)
    }

    fn invalid(path: &str, key: impl Into<String>, reason: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: path.to_string(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Range checks that need no body.
    fn check_values(&self, path: &str) -> Result<(), SceneError> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Self::invalid(
                    path,
                    key,
                    format!("must be positive, got {v}"),
                ))
            }
        };
        positive("duration", self.duration)?;
        positive("output_interval", self.output_interval)?;
        match self.integrator {
            IntegratorSpec::Dopri5 {
                rtol, atol, h_max, ..
            } => {
                if !(rtol >= 0.0 && atol >= 0.0 && rtol + atol > 0.0) {
                    return Err(Self::invalid(
                        path,
                        "integrator.rtol",
                        format!("rtol, atol must be ≥ 0 and not both 0, got {rtol}, {atol}"),
                    ));
                }
                if let Some(h) = h_max {
                    positive("integrator.h_max", h)?;
                }
            }
            IntegratorSpec::Rk4 { step } | IntegratorSpec::ExpRk4 { step } => {
                positive("integrator.step", step)?
            }
        }
        let i = &self.initial;
        for (key, v) in [("initial.r", &i.r), ("initial.v", &i.v)] {
            if v.len() != 2 {
                return Err(Self::invalid(
                    path,
                    key,
                    format!("expected 2 values (planar), got {}", v.len()),
                ));
            }
        }
        let scalars = [("initial.theta", i.theta), ("initial.omega", i.omega)];
        for (key, v) in scalars
            .into_iter()
            .chain(i.r.iter().map(|&v| ("initial.r", v)))
            .chain(i.v.iter().map(|&v| ("initial.v", v)))
            .chain(i.q.iter().map(|&v| ("initial.q", v)))
            .chain(i.p.iter().map(|&v| ("initial.p", v)))
        {
            if !v.is_finite() {
                return Err(Self::invalid(path, key, format!("must be finite, got {v}")));
            }
        }
        for (name, profile) in &self.loads {
            profile
                .validate()
                .map_err(|r| Self::invalid(path, format!("loads.{name}"), r))?;
        }
        Ok(())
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
                return Err(Self::invalid(
                    path,
                    key,
                    format!(
                        "expected {n_modes} values (the body `{}` has {n_modes} modes), got {}",
                        self.body,
                        v.len()
                    ),
                ));
            }
        }
        for name in self.loads.keys() {
            if !load_names.contains(&name.as_str()) {
                return Err(Self::invalid(
                    path,
                    format!("loads.{name}"),
                    format!(
                        "the body `{}` has no load `{name}`; its loads are: {}",
                        self.body,
                        if load_names.is_empty() {
                            "(none)".to_string()
                        } else {
                            load_names.join(", ")
                        }
                    ),
                ));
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
mod tests {
    use super::*;

    const VALID: &str = r#"
body = "planar_beam"
duration = 10.0          # s
output_interval = 0.01   # s
model = "perturbation"
[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12
[initial]
r = [0.0, 0.0]
theta = 0.0
v = [0.0, 0.0]
omega = 0.0
q = [0.0, 0.0, 0.0, 0.0]
p = [0.0, 0.0, 0.0, 0.0]
[loads.torque]
kind = "bang_bang"
amplitude = 5.0
start = 0.0
duration = 4.0
"#;

    const LOADS: &[&str] = &["torque", "push"];

    #[test]
    fn valid_scene_parses_and_validates() {
        let s = Scene::from_toml_str(VALID, "scenes/a.toml").unwrap();
        assert_eq!(s.model, ModelKind::Perturbation);
        assert_eq!(s.integrator.dopri5().unwrap().rtol, 1e-9);
        s.validate("scenes/a.toml", 4, LOADS).unwrap();
        let loads = s.load_set(LOADS);
        assert_eq!(loads.profiles[1], LoadProfile::zero());
        let t = s.output_times();
        assert_eq!((t.len(), t[0], *t.last().unwrap()), (1001, 0.0, 10.0));
        assert_eq!(s.validity, ValidityThresholds::default());
    }

    #[test]
    fn rk4_scene_parses() {
        let src = VALID.replace(
            "method = \"dopri5\"\nrtol = 1e-9\natol = 1e-12",
            "method = \"rk4\"\nstep = 1e-3",
        );
        let s = Scene::from_toml_str(&src, "b.toml").unwrap();
        assert_eq!(s.integrator.rk4().unwrap().h, 1e-3);
    }

    fn parse_err(src: &str) -> SceneError {
        let e = Scene::from_toml_str(src, "bad.toml").unwrap_err();
        eprintln!("{e}");
        e
    }

    #[test]
    fn unknown_key_is_named() {
        let e = parse_err(&VALID.replace("theta = 0.0", "theta = 0.0\ntheat = 1.0"));
        assert_eq!(e.key(), Some("initial.theat"));
        assert!(e.to_string().contains("theat") && e.to_string().contains("line"));
        let e = parse_err(&format!("stray = 1\n{VALID}"));
        assert_eq!(e.key(), Some("stray"));
        // After `[loads.torque]`, TOML puts a trailing key into that table.
        let e = parse_err(&format!("{VALID}\nstray = 1\n"));
        assert_eq!(e.key(), Some("loads.torque.stray"));
        let e = parse_err(&VALID.replace("start = 0.0", "start = 0.0\nwidth = 1.0"));
        assert!(e.key().unwrap().contains("loads.torque"), "{e}");
        assert!(e.to_string().contains("width"), "{e}");
    }

    #[test]
    fn wrong_type_is_named() {
        let e = parse_err(&VALID.replace("duration = 10.0", "duration = \"ten\""));
        assert_eq!(e.key(), Some("duration"));
        assert!(e.to_string().contains("line 3"), "{e}");
        let e = parse_err(&VALID.replace("omega = 0.0", "omega = [1.0]"));
        assert_eq!(e.key(), Some("initial.omega"));
        let e = parse_err(&VALID.replace("model = \"perturbation\"", "model = \"rigd\""));
        assert_eq!(e.key(), Some("model"));
        let e = parse_err(&VALID.replace("r = [0.0, 0.0]", "r = [0.0, 0.0, 1.0]"));
        assert_eq!(e.key(), Some("initial.r"));
    }

    #[test]
    fn wrong_sizes_and_values_are_named() {
        let s = Scene::from_toml_str(VALID, "a.toml").unwrap();
        let e = s.validate("a.toml", 3, LOADS).unwrap_err();
        assert_eq!(e.key(), Some("initial.q"));
        assert!(e.to_string().contains("expected 3 values"), "{e}");
        let e = s.validate("a.toml", 4, &["push"]).unwrap_err();
        assert_eq!(e.key(), Some("loads.torque"));
        assert!(e.to_string().contains("push"), "{e}");
        let e = parse_err(&VALID.replace("output_interval = 0.01", "output_interval = -1.0"));
        assert_eq!(e.key(), Some("output_interval"));
        let e = parse_err(&VALID.replace("duration = 4.0", "duration = 4.0\nramp = 3.0"));
        assert_eq!(e.key(), Some("loads.torque"));
    }
}
