//! `quasiflex plan SCENE.toml --tol TOL [--on tip|attitude|both] [--verify] [--out FILE]`: the
//! cheapest model, mode count, stiffening, integrator and setting whose estimated error on the
//! scene is within `TOL` (tip deflection in m, attitude in rad, both against the chart's
//! reference), found from a few cheap probe runs instead of the chart's whole grid.
//!
//! How each part of a candidate's error is estimated:
//! * **Modes (truncation).** The full model of every mode-count variant and of the reference
//!   (the variant with the most modes, the chart's) run once with exponential RK4 at the probe
//!   step (the output interval, at most 10 ms): the difference from the reference's probe is the
//!   response of the modes a variant leaves out to the scene's loads and spin, each with its
//!   own participation and dynamic amplification.
//! * **Stiffening (theory §6.1).** The spin `Ω` is the largest rate of a rigid probe (prescribed
//!   or driven); without geometric stiffening the elastic response is off by `≈ 3 Ω²/ω1²`.
//!   Above `Ω/ω1 = 0.25`, or where that error exceeds a quarter of `TOL`, the plan takes the
//!   stiffened variants (the body must declare `stiffening: geometric;`).
//! * **The perturbation model's own error** is `4 ε²` times the tip's and the turn's sizes, with
//!   `ε` the largest first-order validity measure (deflection ratio, slope, `|π1|`) of a cheap
//!   perturbation run (theory §4.1, 6.2). The rigid model's error is measured outright: its tip
//!   is zero, its attitude is the rigid probe's.
//! * **The integrator** gets what the model's error leaves of `TOL`, halved for safety. Fixed
//!   steps: runs at the probe step and at half of it give the error by Richardson's estimate
//!   at the method's order, and its step follows from `h^p` (never above the largest probe step
//!   that ran, on the grid `interval / k`). Dormand–Prince: runs at rtol 1e-6 and 1e-8, error
//!   proportional to the tolerance, steps growing as `rtol^(−1/5)`.
//! * **Cost**: the probe's wall time per step times the steps the setting needs.
//!
//! Prints the candidates (estimated error and wall time; the best setting of each model, mode
//! count and integrator), the choice with its reasons, and writes the chosen scene as TOML
//! (comments kept) that `quasiflex run` accepts. `--verify` runs the choice against the chart's
//! reference (the reference variant's full model, exponential RK4 at 1e-4 s) and prints the
//! measured error and wall time; `--against CSV` also times the chart's cheapest run that meets
//! `TOL` (from a `work_precision.csv`) alternately with the choice, in the same process.

mod estimate;
mod write;

pub use estimate::Target;

use crate::chart::cases::{self, Method, REF_STEP, Setting, dopri, exp_rk4, model_name};
use crate::chart::measure::{Trace, median, reference_trace};
use crate::record::Sink;
use crate::run::{load_scene, simulate};
use anyhow::{Context, bail};
use estimate::{
    Errors, STIFFEN_ALWAYS_ABOVE, StepModel, TolModel, perturbation_error, stiffening_error,
};
use quasiflex_runtime::{
    Body, IntegratorSpec, ModelKind, MotionKind, Observation, Registry, Scene, Scheme,
    ValidityAction,
};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct PlanArgs {
    /// The scene file (TOML); its model, integrator and mode count are what the plan chooses.
    pub scene: PathBuf,
    /// The largest error allowed over the output times: m on the tip, rad on the attitude.
    #[arg(long)]
    pub tol: f64,
    /// What the tolerance bounds.
    #[arg(long, value_enum, default_value = "both")]
    pub on: Target,
    /// Run the choice against the chart's reference and print its measured error and cost.
    #[arg(long)]
    pub verify: bool,
    /// With --verify: a chart's `work_precision.csv`; its cheapest run within TOL is timed
    /// alternately with the choice.
    #[arg(long, requires = "verify")]
    pub against: Option<PathBuf>,
    /// Where to write the chosen scene (default: `<scene stem>.plan.toml` in the current
    /// directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The probe step: the output interval, at most 10 ms (the chart's coarsest step).
fn probe_step(scene: &Scene) -> f64 {
    estimate::on_grid(scene.output_interval.min(1e-2), scene.output_interval).unwrap_or(1e-2)
}

/// A probe: the trace the errors need, plus what the estimates read off the run.
struct Probe {
    trace: Trace,
    wall: f64,
    steps: usize,
    /// The largest first-order validity measure (perturbation runs; 0 otherwise).
    eps: f64,
    /// The largest rotation rate, rad/s.
    spin: f64,
    /// Per elastic coordinate `k`, the largest `|φ_k(tip) q_k|` over the output times, m: how
    /// much each mode carries of the tip (the loads' participation in it, amplified or not by
    /// where their spectrum lies against its frequency).
    modal_tip: Vec<f64>,
}

#[derive(Default)]
struct ProbeSink {
    trace: Trace,
    eps: f64,
    spin: f64,
    modal_tip: Vec<f64>,
}

impl Sink for ProbeSink {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        self.trace.record(body, o)?;
        if let Some(v) = o.validity {
            self.eps = self
                .eps
                .max(v.deflection_ratio)
                .max(v.slope)
                .max(v.rotation1);
        }
        let rate = match body.info().motion {
            MotionKind::Planar => o.x[2].abs(),
            MotionKind::Spatial => o.x[3..6].iter().map(|w| w * w).sum::<f64>().sqrt(),
        };
        self.spin = self.spin.max(rate);
        let info = body.info();
        self.modal_tip.resize(info.n_modes, 0.0);
        for ((c, phi), q) in self
            .modal_tip
            .iter_mut()
            .zip(info.tip_modes)
            .zip(info.modal(o.y))
        {
            *c = c.max((phi * q).abs());
        }
        Ok(())
    }
}

/// Every probe run, once each (the same run serves the truncation estimate and an
/// integrator's first point).
struct Probes<'a> {
    scene: &'a Scene,
    path: &'a str,
    done: Vec<(String, Result<Probe, String>)>,
    wall: f64,
}

impl<'a> Probes<'a> {
    fn run(
        &mut self,
        body: &dyn Body,
        model: ModelKind,
        spec: IntegratorSpec,
    ) -> Result<&Probe, String> {
        let key = format!("{} {model:?} {spec:?}", body.info().name);
        if let Some(i) = self.done.iter().position(|(k, _)| *k == key) {
            return self.done[i].1.as_ref().map_err(Clone::clone);
        }
        let (scene, path) = (self.scene, self.path);
        let go =
            |sink: &mut ProbeSink| simulate(scene, path, body, model, Scheme::Spec(spec), sink);
        let start = Instant::now();
        let mut sink = ProbeSink::default();
        let run = go(&mut sink);
        let mut wall = start.elapsed().as_secs_f64();
        let result = match run {
            Ok(sim) if sink.trace.t.len() == self.scene.output_times().len() => {
                let finite = sink.trace.tip.iter().all(|v| v.is_finite());
                if finite {
                    // A short run is timed again: one sample of a millisecond is mostly noise.
                    if wall < 0.02 {
                        wall = per_run_wall(wall, 3, || {
                            let _ = go(&mut ProbeSink::default());
                        });
                    }
                    Ok(Probe {
                        trace: sink.trace,
                        wall,
                        steps: sim.stats.steps.max(1),
                        eps: sink.eps,
                        spin: sink.spin,
                        modal_tip: sink.modal_tip,
                    })
                } else {
                    Err("non-finite tip deflection".into())
                }
            }
            Ok(_) => Err("stopped before the end".into()),
            // The reason, without the scene path and the monitors' afterword.
            Err(e) => Err({
                let msg = format!("{e:#}");
                let msg = msg
                    .split_once("integration failed: ")
                    .map_or(msg.as_str(), |(_, r)| r);
                msg.split_once("; but the model had left")
                    .map_or(msg, |(r, _)| r)
                    .to_string()
            }),
        };
        self.wall += start.elapsed().as_secs_f64();
        match &result {
            Ok(p) => eprintln!(
                "probe {:3}: {key}: {:.2} ms, {} steps",
                self.done.len() + 1,
                p.wall * 1e3,
                p.steps
            ),
            Err(e) => eprintln!("probe {:3}: {key}: failed: {e}", self.done.len() + 1),
        }
        self.done.push((key, result));
        self.done
            .last()
            .expect("pushed")
            .1
            .as_ref()
            .map_err(Clone::clone)
    }

    fn count(&self) -> usize {
        self.done.len()
    }
}

/// The median wall time of one run of `run` (whose first run took `first` s) over `rounds`
/// batches, each of as many runs as take about 2 ms: sub-millisecond runs are timed in
/// batches, since one sample of them is mostly the clock and the scheduler.
fn per_run_wall(first: f64, rounds: usize, mut run: impl FnMut()) -> f64 {
    let walls = (0..rounds)
        .map(|_| per_run_wall_batched(first, 2e-3, &mut run))
        .collect();
    median(walls)
}

/// One batch of as many runs as take about `batch_s` (at least one), timed: the wall per run.
fn per_run_wall_batched(first: f64, batch_s: f64, mut run: impl FnMut()) -> f64 {
    let batch = ((batch_s / first.max(1e-7)).ceil() as usize).clamp(1, 1000);
    let t = Instant::now();
    for _ in 0..batch {
        run();
    }
    t.elapsed().as_secs_f64() / batch as f64
}

/// The errors of `a` against `b`: tip (m) and attitude (rad), maxima over the output times.
fn errors(a: &Trace, b: &Trace) -> Errors {
    Errors::new(
        crate::chart::measure::max_diff(&a.tip, &b.tip),
        a.attitude_error(b),
    )
}

/// A mode-count variant: its elastic coordinates and its module.
type Variant = (usize, &'static dyn Body);

/// The mode-count variants a plan may choose from and the reference it is measured against:
/// the chart's.
fn family(registry: &Registry, body: &dyn Body) -> (Vec<Variant>, Option<Variant>) {
    (
        crate::chart::candidate_variants(registry, body),
        crate::chart::reference_variant(registry, body),
    )
}

/// Every mode-count variant of `body`'s declaration with its stiffening, by mode count.
fn family_of(registry: &Registry, body: &dyn Body) -> Vec<Variant> {
    registry
        .variants_of(body)
        .into_iter()
        .map(|b| (b.info().n_modes, b))
        .collect()
}

/// A mode count is planned while its model error is at most this share of TOL …
const MODEL_SHARE_MAX: f64 = 0.9;
/// … and no larger count once one is at most this share.
const MODEL_SHARE_ENOUGH: f64 = 0.25;
/// The chart's integrators ([`cases::lines`]) the plan weighs for `model` on `body`: all but
/// the split schemes of a spatial perturbation model, whose step assembles and factors the
/// dense first-order matrix (five times the full model's trapezoidal step; the chart stops
/// their ladder early there too, [`Method::spatial_ladder`]).
fn offered(body: &dyn Body) -> impl Iterator<Item = (ModelKind, &'static Method)> + '_ {
    cases::lines().into_iter().filter(move |(model, method)| {
        !(*model == ModelKind::Perturbation
            && body.info().motion == MotionKind::Spatial
            && method.spatial_ladder.is_some())
    })
}

/// The scene form of a chart scheme: the perturbation model runs a scene's `trapezoidal` as
/// the split trapezoidal scheme, which is what [`Scheme::Split`] is.
fn spec_of(scheme: Scheme) -> IntegratorSpec {
    match scheme {
        Scheme::Spec(spec) => spec,
        Scheme::Split { h } => IntegratorSpec::Trapezoidal { step: h },
    }
}

/// Dormand–Prince probe tolerances.
const DP_PROBES: [f64; 2] = [1e-6, 1e-8];
/// The loosest Dormand–Prince tolerance planned.
const DP_LOOSEST: f64 = 1e-3;
/// Share of the remaining budget the integrator's estimate may use.
const INTEGRATOR_SAFETY: f64 = 0.5;

/// One candidate of the table.
#[derive(Clone)]
struct Candidate {
    model: ModelKind,
    modes: usize,
    body: &'static dyn Body,
    stiffening: bool,
    method: &'static str,
    spec: IntegratorSpec,
    /// Model error (truncation, stiffening, perturbation) and integrator error, estimated.
    model_error: Errors,
    error: Errors,
    wall: f64,
    /// The shortlist's wall time at the planned setting, timed round-robin, s.
    timed: Option<f64>,
}

impl Candidate {
    fn setting(&self) -> String {
        match self.spec {
            IntegratorSpec::Dopri5 { rtol, .. } => format!("rtol {rtol:.0e}"),
            IntegratorSpec::Rk4 { step }
            | IntegratorSpec::ExpRk4 { step }
            | IntegratorSpec::Trapezoidal { step }
            | IntegratorSpec::GeneralizedAlpha { step, .. } => format!("h = {}", short(step)),
        }
    }

    fn describe(&self) -> String {
        // The rigid model has no modes; a spatial body's variants count coordinates over all
        // its fields.
        let modes = match (self.model, self.body.info().motion) {
            (ModelKind::Rigid, _) => String::new(),
            (_, MotionKind::Planar) => format!(", {} modes", self.modes),
            (_, MotionKind::Spatial) => format!(", {} elastic coordinates", self.modes),
        };
        format!(
            "{} + {} {}{modes}{}",
            model_name(self.model),
            self.method,
            self.setting(),
            if self.stiffening { ", stiffened" } else { "" }
        )
    }
}

/// A step in seconds, as short as it reads exactly enough (`0.01/3` → `3.3333e-3`).
fn short(step: f64) -> String {
    for digits in 0..6 {
        let s = format!("{step:.digits$e}");
        if s.parse::<f64>()
            .is_ok_and(|v| (v - step).abs() <= 1e-9 * step)
        {
            return s;
        }
    }
    format!("{step:e}")
}

/// The best setting of `method` for (`model`, `body`) within `budget` on `target`, from its
/// probes; `Err` says why there is none.
fn plan_method(
    probes: &mut Probes<'_>,
    body: &'static dyn Body,
    model: ModelKind,
    method: &Method,
    budget: f64,
    target: Target,
) -> Result<(IntegratorSpec, Errors, f64), String> {
    let scene = probes.scene;
    let interval = scene.output_interval;
    let duration = scene.duration;
    let spec = |setting: f64| spec_of((method.scheme)(setting));
    match method.setting {
        Setting::Step => {
            let order = method.order;
            // The coarsest pair of steps that both run, halving from the probe step.
            let mut h1 = probe_step(scene);
            let mut last_err = String::new();
            // Down to 1/64 of the probe step: an explicit method's stability limit on the
            // stiffest mode (RK4: h ω_max < 2.8) may lie that far below it.
            for _ in 0..6 {
                let h2 = h1 / 2.0;
                let coarse = probes.run(body, model, spec(h1)).map(|p| p.trace.clone());
                let fine = probes
                    .run(body, model, spec(h2))
                    .map(|p| (p.trace.clone(), p.wall / p.steps as f64));
                match (coarse, fine) {
                    (Ok(c), Ok((f, per_step))) => {
                        let m = StepModel::richardson(order, h2, errors(&c, &f));
                        let h = m
                            .step_for(INTEGRATOR_SAFETY * budget, target, h1, interval)
                            .ok_or_else(|| {
                                format!("no step above {:.0e} s meets it", interval * 1e-6)
                            })?;
                        let steps = (duration / h).ceil();
                        return Ok((spec(h), m.error_at(h), per_step * steps));
                    }
                    (Err(e), _) | (_, Err(e)) => last_err = e,
                }
                h1 = h2;
            }
            Err(format!("failed down to h = {} s: {last_err}", short(h1)))
        }
        Setting::Tolerance => {
            let [r1, r2] = DP_PROBES;
            let (a, steps1) = probes
                .run(body, model, spec(r1))
                .map(|p| (p.trace.clone(), p.steps))?;
            let (b, per_step, steps2) = probes
                .run(body, model, spec(r2))
                .map(|p| (p.trace.clone(), p.wall / p.steps as f64, p.steps))?;
            let m = TolModel::from_pair(r1, r2, errors(&a, &b), [steps1, steps2]);
            let rtol = m
                .rtol_for(INTEGRATOR_SAFETY * budget, target, DP_LOOSEST)
                .ok_or("no tolerance down to 1e-12 meets it")?;
            Ok((spec(rtol), m.error_at(rtol), per_step * m.steps_at(rtol)))
        }
    }
}

/// How far the attitude turns from its start over a trace, rad.
fn turn(trace: &Trace) -> f64 {
    trace.attitude.first().map_or(0.0, |a0| {
        trace
            .attitude
            .iter()
            .map(|a| a.error(a0))
            .fold(0.0, f64::max)
    })
}

/// A model's error at each candidate mode count: (modes, body, error with that many modes).
type ByModes = Vec<(usize, &'static dyn Body, Errors)>;

pub fn run(registry: &Registry, args: &PlanArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    if !(args.tol > 0.0 && args.tol.is_finite()) {
        bail!("--tol must be a positive number, not {}", args.tol);
    }
    let target = args.on;
    let tol = args.tol;
    let (mut scene, body, path) = load_scene(registry, &args.scene)?;
    let text = std::fs::read_to_string(&args.scene).with_context(|| format!("reading {path}"))?;
    let q0 = scene.initial_q(body.info().n_modes);
    let p0 = scene.initial_p(body.info().n_modes);
    if q0.iter().chain(&p0).any(|v| *v != 0.0) {
        bail!(
            "{path}: `plan` compares bodies with different mode counts, so the scene must start \
             undeformed (initial.q = initial.p = 0)"
        );
    }
    scene.initial.q.clear();
    scene.initial.p.clear();
    // The perturbation model's own error is estimated from the size monitors' measures.
    if scene.validity.action == ValidityAction::Off {
        scene.validity.action = ValidityAction::Warn;
    }
    // The declaration's unstiffened module and its stiffened twin, whichever the scene names.
    let plain = registry
        .get(&scene.body)
        .context("the scene's body is in the registry")?;
    let stiff = registry.get(&format!("{}_stiff", scene.body));
    let mut probes = Probes {
        scene: &scene,
        path: &path,
        done: Vec::new(),
        wall: 0.0,
    };
    let h_probe = probe_step(&scene);
    let prescribed_attitude = scene.prescribed.theta.is_some();
    let mut notes: Vec<String> = Vec::new();

    // The rigid motion: the spin, the turn and the rigid model's attitude.
    let (plain_candidates, _) = family(registry, plain);
    let &(_, smallest) = plain_candidates
        .first()
        .with_context(|| format!("{path}: no mode-count variants of `{}`", scene.body))?;
    // Prescribed motion is not the rigid model's to run: its spin is the law's, and no rigid
    // candidate is planned.
    let (spin, rigid_trace) = if scene.prescribed.is_active() {
        let spin = scene.prescribed.theta.map_or(0.0, |law| {
            scene
                .output_times()
                .iter()
                .map(|&t| law.at(t).1.abs())
                .fold(0.0, f64::max)
        });
        notes.push(
            "rigid model: not planned (the scene prescribes rigid motion, which the full and \
             perturbation models run)"
                .into(),
        );
        (spin, None)
    } else {
        let rigid = probes
            .run(smallest, ModelKind::Rigid, dopri(1e-10))
            .map_err(|e| anyhow::anyhow!("{path}: the rigid probe failed: {e}"))?;
        (rigid.spin, Some(rigid.trace.clone()))
    };
    let turn_size = match &rigid_trace {
        Some(t) if !prescribed_attitude => turn(t),
        _ => 0.0,
    };
    let omega1 = plain.info().first_frequency;
    let ratio = spin / omega1;

    // Stiffening first: every elastic probe depends on it.
    let mut stiffened = ratio > STIFFEN_ALWAYS_ABOVE && stiff.is_some();
    let family_body = |s: bool| if s { stiff.expect("checked") } else { plain };
    let mut truncation = truncation_probes(&mut probes, registry, family_body(stiffened), h_probe)
        .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
    let stiff_rel = stiffening_error(spin, omega1);
    // What elasticity changes: the whole tip, and the attitude's departure from the rigid one.
    let elastic_of = |t: &Truncation| {
        Errors::new(
            t.tip_scale,
            rigid_trace
                .as_ref()
                .map_or(0.0, |r| r.attitude_error(&t.reference_trace)),
        )
    };
    let mut stiff_error = Errors::default();
    if !stiffened {
        stiff_error = elastic_of(&truncation).scaled(stiff_rel);
        if stiff.is_some() && stiff_error.on(target) > 0.25 * tol {
            stiffened = true;
            stiff_error = Errors::default();
            truncation = truncation_probes(&mut probes, registry, family_body(true), h_probe)
                .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
        }
    }
    notes.push(format!(
        "stiffening: Ω = {spin:.3} rad/s against ω1 = {omega1:.3} rad/s (Ω/ω1 = {ratio:.3}, 3Ω²/ω1² = {stiff_rel:.1e}): {}",
        match (stiffened, stiff.is_some()) {
            (true, _) => "the stiffened variants (above Ω/ω1 = 0.25 or a quarter of TOL)".to_string(),
            (false, true) => format!(
                "not needed (its estimated error {:.1e} is under a quarter of TOL)",
                stiff_error.on(target)
            ),
            (false, false)
                if ratio > STIFFEN_ALWAYS_ABOVE || stiff_error.on(target) > 0.25 * tol =>
            {
                format!(
                    "needed, but the body has no stiffened variant (declare `stiffening: geometric;`); \
                     its estimated error {:.1e} is charged to every elastic candidate",
                    stiff_error.on(target)
                )
            }
            (false, false) => format!(
                "not needed (its estimated error {:.1e} is under a quarter of TOL)",
                stiff_error.on(target)
            ),
        }
    ));
    let elastic = elastic_of(&truncation);
    notes.push(format!(
        "modal participation in the tip, max|φ_k(tip) q_k| of the {}-mode reference (modes under \
         1e-9 of the largest left out): {}; {}",
        truncation.reference_modes,
        {
            let peak = truncation.modal_tip.iter().copied().fold(0.0, f64::max);
            truncation
                .modal_tip
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 1e-9 * peak)
                .map(|(k, c)| format!("{}: {c:.1e}", k + 1))
                .collect::<Vec<_>>()
                .join(", ")
        },
        match truncation.tail {
            Some((tail, p)) => format!(
                "the modes beyond it would add at most about {tail:.1e} m (the sum of their maxima, fit \
                 c_k ∝ k^-{p:.2}): the chart's and the plan's errors are against the reference, not \
                 against this"
            ),
            None => "no power law fits its last modes: the reference's own truncation is not estimated".into(),
        }
    ));
    if truncation.by_modes.len() == 1
        && truncation.by_modes[0].1.info().name == truncation.reference.info().name
    {
        notes.push(
            "truncation: not measured, the body has one mode count (declare `variants: modes = [..]` \
             with more modes than it)"
                .into(),
        );
    }
    notes.push(format!(
        "truncation, full models against the {}-mode reference ({}, exponential RK4 h = {} s): {}",
        truncation.reference_modes,
        truncation.reference.info().name,
        short(h_probe),
        truncation
            .by_modes
            .iter()
            .map(|(n, _, e)| format!("{n}: tip {:.1e} m, attitude {:.1e} rad", e.tip, e.attitude))
            .collect::<Vec<_>>()
            .join("; ")
    ));

    // Each model's error at each mode count.
    // The rigid model's error is the whole elastic effect.
    let rigid_error = elastic;
    let mut models: Vec<(ModelKind, ByModes)> = Vec::new();
    if rigid_trace.is_some() {
        models.push((
            ModelKind::Rigid,
            vec![(0, smallest_of(&truncation), rigid_error)],
        ));
    }
    let full = truncation
        .by_modes
        .iter()
        .filter(|(_, b, _)| b.generated(ModelKind::Full))
        .map(|&(n, b, e)| (n, b, e.plus(stiff_error)))
        .collect();
    models.push((ModelKind::Full, full));
    let mut pert = ByModes::new();
    let scale = Errors::new(truncation.tip_scale, turn_size);
    let all_prescribed = scene.prescribed.mask().iter().all(|m| *m);
    for &(n, b, e) in &truncation.by_modes {
        if !b.generated(ModelKind::Perturbation) {
            continue;
        }
        match probes.run(b, ModelKind::Perturbation, exp_rk4(h_probe)) {
            Ok(p) if all_prescribed => {
                notes.push(format!(
                    "perturbation, {n} modes: ε = {:.2e}, but every rigid coordinate is prescribed: the full \
                     model is then linear in q (T is quadratic in q, q̇ with the rigid rates given), so the \
                     perturbation model is exact",
                    p.eps
                ));
                pert.push((n, b, e.plus(stiff_error)));
            }
            Ok(p) => {
                let own = perturbation_error(p.eps, scale);
                notes.push(format!(
                    "perturbation, {n} modes: ε = {:.2e} (first-order run), 4ε² estimate: tip {:.1e} m, attitude {:.1e} rad",
                    p.eps, own.tip, own.attitude
                ));
                pert.push((n, b, e.plus(stiff_error).plus(own)));
            }
            Err(err) => notes.push(format!("perturbation, {n} modes: the probe failed: {err}")),
        }
        // Enough: more modes only cost more once the model error is a quarter of TOL.
        if pert
            .last()
            .is_some_and(|(_, _, e)| e.on(target) <= MODEL_SHARE_ENOUGH * tol)
        {
            break;
        }
    }
    models.push((ModelKind::Perturbation, pert));

    // Per model, every mode count whose model error leaves the integrator a tenth of TOL, from
    // the fewest, until one leaves it three quarters: fewer modes cost less per step, more
    // modes leave the integrator more of the budget, and the cost decides.
    let mut table: Vec<Candidate> = Vec::new();
    let mut rejected: Vec<String> = Vec::new();
    for (model, errs) in &models {
        let mut counts = Vec::new();
        for &(modes, b, e) in errs {
            if e.on(target) <= MODEL_SHARE_MAX * tol {
                counts.push((modes, b, e));
                if e.on(target) <= MODEL_SHARE_ENOUGH * tol {
                    break;
                }
            }
        }
        if counts.is_empty() {
            let best = errs
                .iter()
                .map(|(_, _, e)| e.on(target))
                .fold(f64::INFINITY, f64::min);
            rejected.push(format!(
                "{}: no mode count within TOL (smallest estimated model error {best:.1e})",
                model_name(*model)
            ));
            continue;
        }
        for (modes, b, model_error) in counts {
            let budget = tol - model_error.on(target);
            for (_, m) in offered(b).filter(|(on, _)| on == model) {
                match plan_method(&mut probes, b, *model, m, budget, target) {
                    Ok((spec, int_error, wall)) => table.push(Candidate {
                        model: *model,
                        modes,
                        body: b,
                        stiffening: stiffened && *model != ModelKind::Rigid,
                        method: m.name,
                        spec,
                        model_error,
                        error: model_error.plus(int_error),
                        wall,
                        timed: None,
                    }),
                    Err(e) => rejected.push(format!(
                        "{} + {} ({modes} modes): {e}",
                        model_name(*model),
                        m.name
                    )),
                }
            }
        }
    }
    table.sort_by(|a, b| a.wall.total_cmp(&b.wall));
    let retime_start = Instant::now();
    let timed = shortlist_times(&scene, &path, &mut table, tol, target);
    let retime = retime_start.elapsed().as_secs_f64();
    let planning = started.elapsed().as_secs_f64();

    println!(
        "plan for {path}: {} ≤ {tol:e} ({})",
        match target {
            Target::Tip => "tip error",
            Target::Attitude => "attitude error",
            Target::Both => "tip and attitude errors",
        },
        match target {
            Target::Tip => "m",
            Target::Attitude => "rad",
            Target::Both => "m and rad",
        }
    );
    for n in &notes {
        println!("  {n}");
    }
    println!();
    println!(
        "| candidate | model error (tip m, attitude rad) | estimated error (tip m, attitude rad) | estimated wall | timed (shortlist) |"
    );
    println!("|---|---|---|---:|---:|");
    for c in &table {
        println!(
            "| {} | {:.1e}, {:.1e} | {:.1e}, {:.1e} | {:.3} ms | {} |",
            c.describe(),
            c.model_error.tip,
            c.model_error.attitude,
            c.error.tip,
            c.error.attitude,
            c.wall * 1e3,
            c.timed
                .map_or(String::new(), |t| format!("{:.3} ms", t * 1e3))
        );
    }
    for r in &rejected {
        println!("  not a candidate: {r}");
    }
    let Some(choice) = timed.or_else(|| table.iter().find(|c| c.error.on(target) <= tol).cloned())
    else {
        bail!(
            "{path}: no candidate's estimated error is within {tol:e}; the best model errors are \
             above (more modes need a variant with more modes: `variants: modes = [..]`)"
        );
    };
    println!();
    println!(
        "choice: {} (estimated error {:.1e}, wall {:.3} ms): {}",
        choice.describe(),
        choice.error.on(target),
        choice.timed.unwrap_or(choice.wall) * 1e3,
        if choice.timed.is_some() {
            "the fastest, timed round-robin, of the candidates estimated within TOL (those whose estimate is within 1.5x of the fastest first timing)"
        } else {
            "the cheapest estimated within TOL"
        }
    );
    println!(
        "planned in {planning:.2} s ({} probe runs, {:.2} s of them; the shortlist timed in {retime:.2} s)",
        probes.count(),
        probes.wall
    );
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .scene
            .file_stem()
            .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from(format!("{stem}.plan.toml"))
    });
    let written = write::chosen_scene(&text, &path, &choice_spec(&choice), args)?;
    crate::run::write_atomic(&out, written.as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {}", out.display());

    if args.verify {
        verify(
            registry,
            &written,
            &out,
            &choice,
            &truncation,
            &scene,
            &path,
            args,
        )?;
    }
    Ok(())
}

/// Times the candidates within `tol` at their planned settings, cheapest estimate first, and
/// returns the fastest: the cost model ranks, a clock decides between near ties.
fn shortlist_times(
    scene: &Scene,
    path: &str,
    table: &mut [Candidate],
    tol: f64,
    target: Target,
) -> Option<Candidate> {
    let feasible: Vec<usize> = (0..table.len())
        .filter(|&i| table[i].error.on(target) <= tol)
        .collect();
    let once = |c: &Candidate| -> Option<f64> {
        let t = Instant::now();
        simulate(
            scene,
            path,
            c.body,
            c.model,
            Scheme::Spec(c.spec),
            &mut Trace::default(),
        )
        .ok()?;
        Some(t.elapsed().as_secs_f64())
    };
    // Who is timed: in order of estimate, while the estimate is within 1.5x of the fastest
    // first timing so far (an estimate can be low: a tolerance's steps held down by stability,
    // a cache-cold probe), at most six.
    let mut members: Vec<(usize, f64)> = Vec::new();
    let mut bound = f64::INFINITY;
    for &i in &feasible {
        if members.len() == 6 || table[i].wall > 1.5 * bound {
            break;
        }
        let c = table[i].clone();
        let Some(first) = once(&c) else { continue };
        let t = per_run_wall(first, 1, || {
            let _ = once(&c);
        });
        bound = bound.min(t);
        members.push((i, first));
    }
    // Then all of them round-robin, in batches of about 5 ms, so that a change of load or clock
    // during the timing hits every member alike: the choice between near ties is this one.
    let mut walls: Vec<Vec<f64>> = vec![Vec::new(); members.len()];
    for _ in 0..5 {
        for (k, &(i, first)) in members.iter().enumerate() {
            let c = &table[i];
            walls[k].push(per_run_wall_batched(first, 5e-3, || {
                let _ = once(c);
            }));
        }
    }
    let mut best: Option<(f64, usize)> = None;
    for (k, &(i, _)) in members.iter().enumerate() {
        let t = median(std::mem::take(&mut walls[k]));
        table[i].timed = Some(t);
        if best.is_none_or(|(b, _)| t < b) {
            best = Some((t, i));
        }
    }
    best.map(|(_, i)| table[i].clone())
}

/// What the written scene sets.
pub(crate) struct Chosen<'a> {
    pub body: &'a str,
    pub stiffening: bool,
    pub model: ModelKind,
    pub spec: IntegratorSpec,
    pub summary: String,
}

fn choice_spec(c: &Candidate) -> Chosen<'_> {
    Chosen {
        body: c
            .body
            .info()
            .name
            .strip_suffix("_stiff")
            .unwrap_or(c.body.info().name),
        stiffening: c.stiffening,
        model: c.model,
        spec: c.spec,
        summary: format!(
            "{} (estimated error: tip {:.1e} m, attitude {:.1e} rad; wall {:.2} ms)",
            c.describe(),
            c.error.tip,
            c.error.attitude,
            c.wall * 1e3
        ),
    }
}

fn smallest_of(t: &Truncation) -> &'static dyn Body {
    t.by_modes.first().map_or(t.reference, |(_, b, _)| *b)
}

/// The full models of a family against its reference.
struct Truncation {
    by_modes: ByModes,
    reference: &'static dyn Body,
    reference_modes: usize,
    reference_trace: Trace,
    /// The reference's largest |tip|, m.
    tip_scale: f64,
    /// Each reference mode's largest share of the tip, m.
    modal_tip: Vec<f64>,
    /// What the modes beyond the reference's would add to its tip (m), and the power law's
    /// exponent, where one fits.
    tail: Option<(f64, f64)>,
}

fn truncation_probes(
    probes: &mut Probes<'_>,
    registry: &Registry,
    body: &dyn Body,
    h: f64,
) -> Result<Truncation, String> {
    let (candidates, reference) = family(registry, body);
    let (reference_modes, reference) =
        reference.ok_or("the body has no variant whose full model is generated")?;
    let probe_model = |b: &dyn Body| {
        if b.generated(ModelKind::Full) {
            ModelKind::Full
        } else {
            ModelKind::Perturbation
        }
    };
    let (reference_trace, modal_tip) = probes
        .run(reference, ModelKind::Full, exp_rk4(h))
        .map(|p| (p.trace.clone(), p.modal_tip.clone()))
        .map_err(|e| format!("the reference's probe failed: {e}"))?;
    // A spatial body's coordinates run field by field: one power law does not fit them.
    let tail = match reference.info().motion {
        MotionKind::Planar => estimate::tail_beyond(&modal_tip),
        MotionKind::Spatial => None,
    };
    let tip = reference_trace.tip_scale();
    let mut by_modes = Vec::new();
    for &(n, b) in &candidates {
        if let Ok(p) = probes.run(b, probe_model(b), exp_rk4(h)) {
            by_modes.push((n, b, errors(&p.trace, &reference_trace)));
        }
    }
    Ok(Truncation {
        by_modes,
        reference,
        reference_modes,
        reference_trace,
        tip_scale: tip,
        modal_tip,
        tail,
    })
}

#[allow(clippy::too_many_arguments)]
fn verify(
    registry: &Registry,
    written: &str,
    out: &std::path::Path,
    choice: &Candidate,
    truncation: &Truncation,
    scene: &Scene,
    path: &str,
    args: &PlanArgs,
) -> anyhow::Result<()> {
    let out_path = out.display().to_string();
    let (chosen, body) = crate::run::scene_from_str(registry, written, &out_path)?;
    let mut chosen = chosen;
    chosen.initial.q.clear();
    chosen.initial.p.clear();
    let start = Instant::now();
    let (reference, _) = reference_trace(scene, path, truncation.reference, exp_rk4(REF_STEP))?;
    let ref_wall = start.elapsed().as_secs_f64();
    let run_once = |trace: &mut Trace| -> anyhow::Result<f64> {
        let t = Instant::now();
        simulate(
            &chosen,
            &out_path,
            body,
            chosen.model,
            Scheme::Spec(chosen.integrator),
            trace,
        )?;
        Ok(t.elapsed().as_secs_f64())
    };
    let mut trace = Trace::default();
    let first = run_once(&mut trace)?;
    let measured = errors(&trace, &reference);
    let against = match &args.against {
        Some(csv) => Some(chart_cheapest(registry, body, csv, args.tol, args.on)?),
        None => None,
    };
    // Timed alternately with the chart's cheapest, in batches of about 2 ms, so that load
    // changes hit both alike.
    let chart_first = match &against {
        Some(c) => {
            let t = Instant::now();
            simulate(
                scene,
                path,
                c.body,
                c.model,
                c.scheme,
                &mut Trace::default(),
            )?;
            Some(t.elapsed().as_secs_f64())
        }
        None => None,
    };
    let mut walls = Vec::new();
    let mut chart_walls = Vec::new();
    for _ in 0..7 {
        walls.push(per_run_wall(first, 1, || {
            let _ = run_once(&mut Trace::default());
        }));
        if let (Some(c), Some(cf)) = (&against, chart_first) {
            chart_walls.push(per_run_wall(cf, 1, || {
                let _ = simulate(
                    scene,
                    path,
                    c.body,
                    c.model,
                    c.scheme,
                    &mut Trace::default(),
                );
            }));
        }
    }
    let wall = median(walls);
    let ok = measured.on(args.on) <= args.tol;
    println!(
        "verified against the {}-mode reference ({}, exponential RK4 h = {REF_STEP:e} s, {ref_wall:.2} s): \
         tip error {:.2e} m, attitude error {:.2e} rad, wall {:.3} ms median of 7 (planned {:.3} ms): {}",
        truncation.reference_modes,
        truncation.reference.info().name,
        measured.tip,
        measured.attitude,
        wall * 1e3,
        choice.timed.unwrap_or(choice.wall) * 1e3,
        if ok { "within TOL" } else { "NOT within TOL" }
    );
    if let Some(c) = against {
        let cw = median(chart_walls);
        println!(
            "the chart's cheapest run within TOL: {} (chart errors: tip {:.2e} m, attitude {:.2e} rad), \
             wall {:.3} ms median of 7 in this run; plan / chart = {:.2}",
            c.describe,
            c.errors.tip,
            c.errors.attitude,
            cw * 1e3,
            wall / cw
        );
    }
    if !ok {
        bail!(
            "{path}: the plan's measured error {:.2e} exceeds --tol {:e}",
            measured.on(args.on),
            args.tol
        );
    }
    Ok(())
}

/// A run of a chart's CSV.
struct ChartRun {
    body: &'static dyn Body,
    model: ModelKind,
    scheme: Scheme,
    errors: Errors,
    describe: String,
}

/// The chart run with the smallest wall time whose recorded errors are within `tol`.
fn chart_cheapest(
    registry: &Registry,
    scene_body: &dyn Body,
    csv_path: &std::path::Path,
    tol: f64,
    target: Target,
) -> anyhow::Result<ChartRun> {
    let shown = csv_path.display().to_string();
    let mut reader =
        csv::Reader::from_path(csv_path).with_context(|| format!("reading {shown}"))?;
    let headers = reader.headers()?.clone();
    let col = |name: &str| {
        headers.iter().position(|h| h == name).with_context(|| {
            format!("{shown}: no `{name}` column (not a chart's work_precision.csv)")
        })
    };
    // Charts before the `body` column name the variant by its mode count only.
    let c_body = headers.iter().position(|h| h == "body");
    let (c_model, c_int, c_set, c_modes, c_tip, c_att, c_wall, c_status) = (
        col("method")?,
        col("integrator")?,
        col("setting")?,
        col("modes")?,
        col("tip_error_m")?,
        col("attitude_error_rad")?,
        col("wall_s")?,
        col("status")?,
    );
    let mut best: Option<(f64, ChartRun)> = None;
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.with_context(|| format!("{shown}: row {}", i + 2))?;
        if &rec[c_status] != "ok" {
            continue;
        }
        let num = |c: usize| -> anyhow::Result<f64> {
            rec[c]
                .parse()
                .with_context(|| format!("{shown}: row {}: `{}` is not a number", i + 2, &rec[c]))
        };
        let errors = Errors::new(num(c_tip)?, num(c_att)?);
        if errors.on(target) > tol {
            continue;
        }
        let wall = num(c_wall)?;
        if best.as_ref().is_some_and(|(w, _)| *w <= wall) {
            continue;
        }
        let model = match &rec[c_model] {
            "rigid" => ModelKind::Rigid,
            "perturbation" => ModelKind::Perturbation,
            "full" => ModelKind::Full,
            other => bail!("{shown}: row {}: unknown model `{other}`", i + 2),
        };
        let method = crate::chart::cases::METHODS
            .iter()
            .find(|m| m.name == &rec[c_int])
            .with_context(|| {
                format!(
                    "{shown}: row {}: unknown integrator `{}`",
                    i + 2,
                    &rec[c_int]
                )
            })?;
        let body = match c_body {
            Some(c) => registry.get(&rec[c]),
            None => {
                let modes: usize = rec[c_modes].parse().unwrap_or(usize::MAX);
                family_of(registry, scene_body)
                    .into_iter()
                    .find(|(n, _)| *n == modes)
                    .map(|(_, b)| b)
            }
        }
        .with_context(|| format!("{shown}: row {}: its body is not in this build", i + 2))?;
        let setting = num(c_set)?;
        best = Some((
            wall,
            ChartRun {
                body,
                model,
                scheme: (method.scheme)(setting),
                errors,
                describe: format!(
                    "{} + {} {:e}, {} ({} modes)",
                    &rec[c_model],
                    method.name,
                    setting,
                    body.info().name,
                    body.info().n_modes
                ),
            },
        ));
    }
    best.map(|(_, r)| r)
        .with_context(|| format!("{shown}: no run within {tol:e}"))
}
