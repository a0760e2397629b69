//! One chart run and its errors against the reference trace.

use super::cases::Case;
use crate::record::Sink;
use crate::run::simulate;
use anyhow::Context;
use quasiflex_runtime::{Body, IntegratorSpec, ModelKind, Observation, Scene, Scheme};
use std::time::Instant;

/// Records only what the errors need: θ and the tip deflection at each output time.
#[derive(Default)]
pub struct Trace {
    pub t: Vec<f64>,
    pub theta: Vec<f64>,
    pub tip: Vec<f64>,
}

impl Trace {
    /// The largest |tip| (m), at least the smallest positive number: the scale of tip errors.
    pub fn tip_scale(&self) -> f64 {
        self.tip
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(f64::MIN_POSITIVE)
    }
}

/// A run whose tip error exceeds this many times the reference's largest |tip| has diverged.
pub const DIVERGED_TIP: f64 = 10.0;
/// A run whose attitude error exceeds this (rad) has diverged, for the chart.
pub const DIVERGED_THETA: f64 = 1.0;

impl Sink for Trace {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        let y = o.y;
        self.t.push(o.t);
        self.theta.push(body.attitude(y));
        self.tip.push(body.info().tip_deflection(y));
        Ok(())
    }
}

/// One row of `work_precision.csv`.
pub struct Row {
    pub case: Case,
    pub modes: usize,
    pub result: Result<Measured, String>,
}

pub struct Measured {
    pub tip_err: f64,
    /// Against the full model with the run's own mode count (integrator and model error only).
    pub tip_err_same: f64,
    pub tip_rel: f64,
    pub theta_err: f64,
    pub wall: f64,
    pub rhs: usize,
    pub steps: usize,
}

pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs one case once and measures its errors; [`time_case`] adds the timing repeats.
pub fn measure(
    scene: &Scene,
    path: &str,
    body: &dyn Body,
    case: Case,
    reference: &Trace,
    same_modes: &Trace,
    tip_scale: f64,
) -> Result<Measured, String> {
    let mut trace = Trace::default();
    let start = Instant::now();
    let sim = simulate(scene, path, body, case.model, case.scheme, &mut trace);
    let wall = start.elapsed().as_secs_f64();
    let sim = sim.map_err(|e| {
        let msg = format!("{e:#}");
        // Drop the scene path prefix: the row already says what ran.
        msg.split_once("integration failed: ")
            .map_or(msg.clone(), |(_, r)| r.to_string())
    })?;
    let stats = sim.stats;
    if trace.tip.len() != reference.tip.len() {
        return Err(format!(
            "stopped after {} of {} output times",
            trace.tip.len(),
            reference.tip.len()
        ));
    }
    let tip_err = max_diff(&trace.tip, &reference.tip);
    let theta_err = max_diff(&trace.theta, &reference.theta);
    if !(tip_err.is_finite() && theta_err.is_finite()) {
        return Err("non-finite error".into());
    }
    if tip_err > DIVERGED_TIP * tip_scale || theta_err > DIVERGED_THETA {
        return Err(format!(
            "diverged: tip error {tip_err:.1e} m (max|tip| {tip_scale:.1e} m), θ error {theta_err:.1e} rad"
        ));
    }
    Ok(Measured {
        tip_err,
        tip_err_same: max_diff(&trace.tip, &same_modes.tip),
        tip_rel: tip_err / tip_scale,
        theta_err,
        wall,
        rhs: stats.rhs_evals,
        steps: stats.steps,
    })
}

/// One more timed run of a case that succeeded (its result is not needed again).
pub fn time_case(scene: &Scene, path: &str, body: &dyn Body, case: Case) -> Option<f64> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(scene, path, body, case.model, case.scheme, &mut trace).ok()?;
    Some(start.elapsed().as_secs_f64())
}

pub fn reference_trace(
    scene: &Scene,
    path: &str,
    body: &dyn Body,
    spec: IntegratorSpec,
) -> anyhow::Result<(Trace, f64)> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(
        scene,
        path,
        body,
        ModelKind::Full,
        Scheme::Spec(spec),
        &mut trace,
    )
    .with_context(|| format!("reference run ({spec:?})"))?;
    Ok((trace, start.elapsed().as_secs_f64()))
}
