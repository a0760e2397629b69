//! `quasiflex chart SCENE.toml --out DIR`: work–precision and error-versus-modes charts.
//!
//! Runs the scene for every model (rigid, perturbation, full) × integrator (RK4 over a ladder
//! of steps, Dormand–Prince over a ladder of tolerances, exponential RK4 over a ladder of steps,
//! the split RK4 + trapezoidal scheme of the perturbation model over a ladder of steps) ×
//! mode-count variant of the scene's body,
//! and measures each run against a reference: the full model with the most modes, exponential
//! RK4 at h = 1e-4 s. The reference is checked against h = 5e-5 s and against Dormand–Prince at
//! rtol 1e-12, and both differences are printed.
//!
//! Errors are maxima over the scene's output times: tip deflection (absolute, m, and relative
//! to the reference's largest |tip|) and attitude θ (rad). Cost is the median wall time of
//! `--repeats` runs, taken round-robin over a variant's cases so that load changes during the
//! chart do not favour one model, and the right-hand-side count.
//!
//! A run whose tip error exceeds ten times the largest |tip| (or whose θ error exceeds 1 rad)
//! is reported as failed (diverged), with its errors in the reason.
//!
//! Writes `work_precision.csv`, `work_precision.svg/.png` (tip error against wall time at the
//! body's own mode count), `work_precision_max_modes.svg/.png` (the same at the reference's mode
//! count, where integrator error is not hidden by truncation) and `error_vs_modes.svg/.png`.

use crate::run::{Scheme, Sink, load_scene, simulate};
use crate::shape::split_variant;
use anyhow::{Context, bail};
use nalgebra::SVector;
use quasiflex::plot::{Chart, Series, write_chart};
use quasiflex_bodies::models::{self, BodyKind, BodyVisitor, PlanarBody};
use quasiflex_runtime::{IntegratorSpec, ModelKind, Scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct ChartArgs {
    /// The scene file (TOML); its model and integrator are ignored, its body picks the family.
    pub scene: PathBuf,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Timed repeats per run (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
}

/// RK4 steps, s.
const RK4_STEPS: [f64; 6] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4];
/// Dormand–Prince relative tolerances (atol = 1e-3 · rtol).
/// (Not tighter than 1e-10: at 1e-12 Dormand–Prince agrees with the reference only to about
/// 2e-10 of the tip deflection.)
const DP_RTOLS: [f64; 8] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
/// Exponential RK4 steps, s. Finer steps reach the reference's own round-off (tip errors
/// ~1e-18 m on the slew), where the chart would measure the reference, not the run.
const EXP_STEPS: [f64; 4] = [1e-2, 5e-3, 2e-3, 1e-3];
/// Split-scheme steps, s.
const SPLIT_STEPS: [f64; 7] = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4];
/// Reference step (exponential RK4 on the full model) and the halved one its convergence is
/// checked against. Exponential RK4 is the reference because it is the most accurate scheme
/// charted (the stiff modes are exact in it); Dormand–Prince at `DP_CHECK_RTOL`, an
/// independent integrator, is compared with it as well.
const REF_STEP: f64 = 1e-4;
const CHECK_STEP: f64 = 5e-5;
const DP_CHECK_RTOL: f64 = 1e-12;
/// Mode counts charted (where the body has a variant).
const MODE_LADDER: [usize; 5] = [1, 2, 4, 8, 16];

fn dopri(rtol: f64) -> IntegratorSpec {
    IntegratorSpec::Dopri5 {
        rtol,
        atol: 1e-3 * rtol,
        h_max: None,
        max_steps: None,
    }
}

/// One run of the chart.
#[derive(Clone, Copy, Debug)]
struct Case {
    model: ModelKind,
    integrator: &'static str,
    setting: f64,
    scheme: Scheme,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for model in [ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full] {
        for h in RK4_STEPS {
            out.push(Case {
                model,
                integrator: "rk4",
                setting: h,
                scheme: Scheme::Spec(IntegratorSpec::Rk4 { step: h }),
            });
        }
        for r in DP_RTOLS {
            out.push(Case {
                model,
                integrator: "dopri5",
                setting: r,
                scheme: Scheme::Spec(dopri(r)),
            });
        }
        for h in EXP_STEPS {
            out.push(Case {
                model,
                integrator: "exp_rk4",
                setting: h,
                scheme: Scheme::Spec(IntegratorSpec::ExpRk4 { step: h }),
            });
        }
        if model == ModelKind::Perturbation {
            for h in SPLIT_STEPS {
                out.push(Case {
                    model,
                    integrator: "split",
                    setting: h,
                    scheme: Scheme::Split { h },
                });
            }
        }
    }
    out
}

fn model_name(m: ModelKind) -> &'static str {
    match m {
        ModelKind::Rigid => "rigid",
        ModelKind::Perturbation => "perturbation",
        ModelKind::Full => "full",
    }
}

/// Records only what the errors need: θ and the tip deflection at each output time.
#[derive(Default)]
struct Trace {
    theta: Vec<f64>,
    tip: Vec<f64>,
}

impl Sink for Trace {
    fn record<const NQ: usize, B: PlanarBody<NQ>>(
        &mut self,
        _body: &B,
        _t: f64,
        y: &SVector<f64, NQ>,
        _x: &SVector<f64, NQ>,
    ) -> anyhow::Result<()> {
        self.theta.push(y[2]);
        self.tip.push(B::tip_deflection(y));
        Ok(())
    }
}

struct NModes;
impl BodyVisitor for NModes {
    type Output = usize;
    fn visit<const NQ: usize, const NF: usize, const NP: usize, B: PlanarBody<NQ>>(
        self,
        _: B,
    ) -> usize {
        B::N_MODES
    }
}

/// The mode-count variants of the scene's body that exist, by mode count.
fn variants(body: &str) -> Vec<(usize, BodyKind)> {
    let (base, _) = split_variant(body);
    let mut out: Vec<(usize, BodyKind)> = Vec::new();
    let names =
        std::iter::once(base.to_string()).chain(MODE_LADDER.iter().map(|n| format!("{base}_n{n}")));
    for name in names {
        if let Some(kind) = models::lookup(&name) {
            let n = kind.visit(NModes);
            if MODE_LADDER.contains(&n) && !out.iter().any(|(m, _)| *m == n) {
                out.push((n, kind));
            }
        }
    }
    out.sort_by_key(|(n, _)| *n);
    out
}

/// One row of `work_precision.csv`.
struct Row {
    case: Case,
    modes: usize,
    result: Result<Measured, String>,
}

struct Measured {
    tip_err: f64,
    /// Against the full model with the run's own mode count (integrator and model error only).
    tip_err_same: f64,
    tip_rel: f64,
    theta_err: f64,
    wall: f64,
    rhs: usize,
    steps: usize,
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Runs one case once and measures its errors; [`time_case`] adds the timing repeats.
fn measure(
    scene: &Scene,
    path: &str,
    kind: BodyKind,
    case: Case,
    reference: &Trace,
    same_modes: &Trace,
    tip_scale: f64,
) -> Result<Measured, String> {
    let mut trace = Trace::default();
    let start = Instant::now();
    let sim = simulate(scene, path, kind, case.model, case.scheme, &mut trace);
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
    if tip_err > 10.0 * tip_scale || theta_err > 1.0 {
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
fn time_case(scene: &Scene, path: &str, kind: BodyKind, case: Case) -> Option<f64> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(scene, path, kind, case.model, case.scheme, &mut trace).ok()?;
    Some(start.elapsed().as_secs_f64())
}

fn reference_trace(
    scene: &Scene,
    path: &str,
    kind: BodyKind,
    spec: IntegratorSpec,
) -> anyhow::Result<(Trace, f64)> {
    let mut trace = Trace::default();
    let start = Instant::now();
    simulate(
        scene,
        path,
        kind,
        ModelKind::Full,
        Scheme::Spec(spec),
        &mut trace,
    )
    .with_context(|| format!("reference run ({spec:?})"))?;
    Ok((trace, start.elapsed().as_secs_f64()))
}

fn exp_rk4(step: f64) -> IntegratorSpec {
    IntegratorSpec::ExpRk4 { step }
}

pub fn run(args: &ChartArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let (mut scene, kind, path) = load_scene(&args.scene)?;
    let vars = variants(kind.name());
    if vars.is_empty() {
        bail!("{path}: no mode-count variants of `{}`", scene.body);
    }
    let own_modes = kind.visit(NModes);
    // The scene's initial modal state is given for its own body; other variants start
    // undeformed unless it is zero anyway.
    let q0 = scene.initial_q(own_modes);
    let p0 = scene.initial_p(own_modes);
    if q0.iter().chain(&p0).any(|v| *v != 0.0) {
        bail!(
            "{path}: `chart` compares bodies with different mode counts, so the scene must start \
             undeformed (initial.q = initial.p = 0)"
        );
    }
    scene.initial.q.clear();
    scene.initial.p.clear();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;

    let &(ref_modes, ref_kind) = vars.last().expect("non-empty");
    eprintln!(
        "reference: full model, {} ({ref_modes} modes), exponential RK4 h = {REF_STEP:e} s",
        ref_kind.name()
    );
    let (reference, ref_wall) = reference_trace(&scene, &path, ref_kind, exp_rk4(REF_STEP))?;
    let (check, _) = reference_trace(&scene, &path, ref_kind, exp_rk4(CHECK_STEP))?;
    let (dp, _) = reference_trace(&scene, &path, ref_kind, dopri(DP_CHECK_RTOL))?;
    let ref_tip_change = max_diff(&reference.tip, &check.tip);
    let ref_theta_change = max_diff(&reference.theta, &check.theta);
    let dp_tip_diff = max_diff(&reference.tip, &dp.tip);
    let dp_theta_diff = max_diff(&reference.theta, &dp.theta);
    let tip_scale = reference
        .tip
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    eprintln!(
        "reference: max|tip| = {tip_scale:.4e} m, {ref_wall:.2} s; h = {CHECK_STEP:e} s changes \
         it by {ref_tip_change:.2e} m at the tip ({:.2e} relative), {ref_theta_change:.2e} rad in θ",
        ref_tip_change / tip_scale
    );

    // Same-mode references: the full model of each variant with the reference's integrator.
    let mut same = Vec::new();
    for &(modes, vkind) in &vars {
        if modes == ref_modes {
            same.push(None);
        } else {
            same.push(Some(
                reference_trace(&scene, &path, vkind, exp_rk4(REF_STEP))?.0,
            ));
        }
    }

    let all = cases();
    let total = all.len() * vars.len();
    let mut rows = Vec::new();
    let mut k = 0;
    for (&(modes, vkind), same) in vars.iter().zip(&same) {
        let same = same.as_ref().unwrap_or(&reference);
        let first_row = rows.len();
        for &case in &all {
            k += 1;
            let result = measure(&scene, &path, vkind, case, &reference, same, tip_scale);
            match &result {
                Ok(m) => eprintln!(
                    "[{k:3}/{total}] {:12} {:6} {:7.0e} n={modes:2}: tip {:.2e} (rel {:.1e}), θ {:.2e}, {:.2e} s, {} rhs",
                    model_name(case.model),
                    case.integrator,
                    case.setting,
                    m.tip_err,
                    m.tip_rel,
                    m.theta_err,
                    m.wall,
                    m.rhs
                ),
                Err(e) => eprintln!(
                    "[{k:3}/{total}] {:12} {:6} {:7.0e} n={modes:2}: failed: {e}",
                    model_name(case.model),
                    case.integrator,
                    case.setting
                ),
            }
            rows.push(Row {
                case,
                modes,
                result,
            });
        }
        // Timing repeats round-robin over the variant's cases, so that a change of machine
        // load during the chart shifts every case alike instead of biasing the later ones.
        // Runs longer than 2 s are timed once: their noise is small against their length.
        let mut walls: Vec<Vec<f64>> = rows[first_row..]
            .iter()
            .map(|r| r.result.as_ref().map_or(Vec::new(), |m| vec![m.wall]))
            .collect();
        for _ in 1..args.repeats.max(1) {
            for (r, w) in rows[first_row..].iter().zip(&mut walls) {
                if w.first().is_some_and(|&first| first <= 2.0)
                    && let Some(t) = time_case(&scene, &path, vkind, r.case)
                {
                    w.push(t);
                }
            }
        }
        for (r, w) in rows[first_row..].iter_mut().zip(walls) {
            if let Ok(m) = &mut r.result {
                m.wall = median(w);
            }
        }
    }

    // Convergence of the reference against the smallest error charted.
    let smallest = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .map(|m| m.tip_err)
        .filter(|e| *e > 0.0)
        .fold(f64::INFINITY, f64::min);
    let smallest_theta = rows
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .map(|m| m.theta_err)
        .filter(|e| *e > 0.0)
        .fold(f64::INFINITY, f64::min);
    // The criterion is on the tip error, the one the work-precision charts show; θ errors of
    // the full model reach round-off (~1e-14 rad on θ ≈ 1 rad), where no reference is tighter.
    let converged = ref_tip_change < 0.1 * smallest;
    println!(
        "reference check: Dormand–Prince rtol {DP_CHECK_RTOL:e} differs from the reference by \
         {dp_tip_diff:.2e} m at the tip ({:.2e} relative) and {dp_theta_diff:.2e} rad in θ",
        dp_tip_diff / tip_scale
    );
    println!(
        "reference convergence: h {REF_STEP:e} -> {CHECK_STEP:e} s changes tip by {ref_tip_change:.2e} m \
         (smallest tip error charted {smallest:.2e} m, ratio {:.3}) and θ by {ref_theta_change:.2e} rad \
         (smallest θ error {smallest_theta:.2e} rad, ratio {:.3}): {}",
        ref_tip_change / smallest,
        ref_theta_change / smallest_theta,
        if converged {
            "tip converged (ratio < 0.1)"
        } else {
            "tip NOT converged: the smallest tip errors are reference error"
        }
    );

    write_csv(&args.out.join("work_precision.csv"), &rows)?;
    let summary = summary(&rows, ref_modes);
    print!("{summary}");
    crate::run::write_atomic(&args.out.join("summary.md"), summary.as_bytes())?;
    let title_scene = args
        .scene
        .file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    write_chart(
        &work_precision(&rows, own_modes, kind.name(), &title_scene),
        &args.out.join("work_precision"),
    )?;
    write_chart(
        &work_precision(&rows, ref_modes, ref_kind.name(), &title_scene),
        &args.out.join("work_precision_max_modes"),
    )?;
    write_chart(
        &error_vs_modes(&rows, &title_scene),
        &args.out.join("error_vs_modes"),
    )?;
    println!(
        "{} runs ({} failed) in {:.1} s -> {}",
        rows.len(),
        rows.iter().filter(|r| r.result.is_err()).count(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn write_csv(path: &Path, rows: &[Row]) -> anyhow::Result<()> {
    // Built in memory and written with a rename: never a half-written CSV.
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "method",
        "integrator",
        "setting",
        "modes",
        "tip_error_m",
        "tip_error_rel",
        "tip_error_same_modes_m",
        "attitude_error_rad",
        "wall_s",
        "rhs_evals",
        "steps",
        "status",
        "reason",
    ])?;
    for r in rows {
        let head = [
            model_name(r.case.model).to_string(),
            r.case.integrator.to_string(),
            format!("{:e}", r.case.setting),
            r.modes.to_string(),
        ];
        let tail: Vec<String> = match &r.result {
            Ok(m) => vec![
                format!("{:.6e}", m.tip_err),
                format!("{:.6e}", m.tip_rel),
                format!("{:.6e}", m.tip_err_same),
                format!("{:.6e}", m.theta_err),
                format!("{:.6e}", m.wall),
                m.rhs.to_string(),
                m.steps.to_string(),
                "ok".into(),
                String::new(),
            ],
            Err(e) => {
                let mut v = vec![String::new(); 7];
                v.push("failed".into());
                v.push(e.clone());
                v
            }
        };
        w.write_record(head.iter().chain(&tail))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| anyhow::anyhow!("building the CSV: {e}"))?;
    crate::run::write_atomic(path, &bytes)
}

/// A run as the summary names it: `full + exp_rk4 h = 1e-2 s, 16 modes, 1.33 ms`.
fn describe(r: &Row, m: &Measured) -> String {
    let setting = if r.case.integrator == "dopri5" {
        format!("rtol {:.0e}", r.case.setting)
    } else {
        format!("h = {:.0e} s", r.case.setting)
    };
    format!(
        "{} + {} {setting}, {} modes, {:.2} ms",
        model_name(r.case.model),
        r.case.integrator,
        r.modes,
        m.wall * 1e3
    )
}

/// The cheapest successful run among `rows` that `keep` accepts.
fn cheapest(rows: &[Row], keep: impl Fn(&Row, &Measured) -> bool) -> Option<(&Row, &Measured)> {
    rows.iter()
        .filter_map(|r| r.result.as_ref().ok().map(|m| (r, m)))
        .filter(|(r, m)| keep(r, m))
        .min_by(|a, b| a.1.wall.total_cmp(&b.1.wall))
}

/// `a`'s wall time over `b`'s, to two decimals, or a dash if either run is missing.
fn wall_ratio(a: Option<(&Row, &Measured)>, b: Option<(&Row, &Measured)>) -> String {
    match (a, b) {
        (Some((_, a)), Some((_, b))) => format!("{:.2}", a.wall / b.wall),
        _ => "—".into(),
    }
}

/// Markdown: which run is cheapest at each tip-error band, and the perturbation model against
/// the full one at ten times the perturbation model's own error (issue 5's comparison).
fn summary(rows: &[Row], ref_modes: usize) -> String {
    let mut out = String::new();
    let name = |x: Option<(&Row, &Measured)>| x.map_or("none".to_string(), |(r, m)| describe(r, m));
    let _ = writeln!(
        out,
        "\n| tip error ≤ (relative) | cheapest run | cheapest perturbation-model run | \
         cheapest full-model run | full / perturbation |\n|---|---|---|---|---|"
    );
    for band in [1e-1, 1e-2, 1e-3, 1e-5, 1e-7, 1e-9, 1e-11] {
        let all = cheapest(rows, |_, m| m.tip_rel <= band);
        let of = |model: ModelKind| {
            cheapest(rows, move |r, m| r.case.model == model && m.tip_rel <= band)
        };
        let (pert, full) = (of(ModelKind::Perturbation), of(ModelKind::Full));
        let ratio = wall_ratio(full, pert);
        let _ = writeln!(
            out,
            "| {band:.0e} | {} | {} | {} | {ratio} |",
            name(all),
            name(pert),
            name(full)
        );
    }
    // The perturbation model's own error: its smallest difference from the full model at the
    // reference's mode count (a bound: integrator error is in it too).
    let _ = writeln!(
        out,
        "\n| at {ref_modes} modes | perturbation's own error | level (×10) | cheapest perturbation run | \
         cheapest full run | full / perturbation wall |\n|---|---|---|---|---|---|"
    );
    let at_ref = |r: &Row, model: ModelKind| r.modes == ref_modes && r.case.model == model;
    for (what, err) in [
        (
            "tip (m)",
            (|m: &Measured| m.tip_err_same) as fn(&Measured) -> f64,
        ),
        ("θ (rad)", |m: &Measured| m.theta_err),
    ] {
        let own = rows
            .iter()
            .filter(|r| at_ref(r, ModelKind::Perturbation))
            .filter_map(|r| r.result.as_ref().ok())
            .map(err)
            .fold(f64::INFINITY, f64::min);
        let level = 10.0 * own;
        let pert = cheapest(rows, |r, m| {
            at_ref(r, ModelKind::Perturbation) && err(m) <= level
        });
        let full = cheapest(rows, |r, m| at_ref(r, ModelKind::Full) && err(m) <= level);
        let ratio = wall_ratio(full, pert);
        let _ = writeln!(
            out,
            "| {what} | {own:.2e} | {level:.2e} | {} | {} | {ratio} |",
            name(pert),
            name(full)
        );
    }
    out
}

/// The (method, integrator) pairs in chart order.
const LINES: [(ModelKind, &str); 10] = [
    (ModelKind::Rigid, "rk4"),
    (ModelKind::Rigid, "dopri5"),
    (ModelKind::Rigid, "exp_rk4"),
    (ModelKind::Perturbation, "rk4"),
    (ModelKind::Perturbation, "dopri5"),
    (ModelKind::Perturbation, "exp_rk4"),
    (ModelKind::Perturbation, "split"),
    (ModelKind::Full, "rk4"),
    (ModelKind::Full, "dopri5"),
    (ModelKind::Full, "exp_rk4"),
];

fn work_precision(rows: &[Row], modes: usize, body: &str, scene: &str) -> Chart {
    let series = LINES
        .iter()
        .map(|&(model, integ)| {
            // In ladder order, coarse to fine (rows are in that order).
            let points: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.modes == modes && r.case.model == model && r.case.integrator == integ)
                .filter_map(|r| r.result.as_ref().ok())
                .map(|m| (m.wall, m.tip_rel))
                .collect();
            Series {
                name: format!("{} + {integ}", model_name(model)),
                points,
                markers: true,
            }
        })
        .collect();
    Chart {
        title: format!("Work–precision, {scene}: {body} ({modes} modes) vs. reference"),
        x_label: "wall time per run (s, median)".into(),
        y_label: "max tip-deflection error / max |tip|".into(),
        log_x: true,
        log_y: true,
        series,
    }
}

fn error_vs_modes(rows: &[Row], scene: &str) -> Chart {
    let tight = *DP_RTOLS.last().expect("non-empty");
    let mut series = Vec::new();
    for model in [ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full] {
        let pick = |f: fn(&Measured) -> f64| -> Vec<(f64, f64)> {
            rows.iter()
                .filter(|r| {
                    r.case.model == model
                        && r.case.integrator == "dopri5"
                        && r.case.setting == tight
                })
                .filter_map(|r| r.result.as_ref().ok().map(|m| (r.modes as f64, f(m))))
                .collect()
        };
        series.push(Series {
            name: format!("{}: tip (relative)", model_name(model)),
            points: pick(|m| m.tip_rel),
            markers: true,
        });
        series.push(Series {
            name: format!("{}: θ (rad)", model_name(model)),
            points: pick(|m| m.theta_err),
            markers: true,
        });
    }
    let mut title = String::new();
    let _ = write!(
        title,
        "Error vs. mode count, {scene}, Dormand–Prince rtol {tight:.0e}"
    );
    Chart {
        title,
        x_label: "number of modes".into(),
        y_label: "max error: tip / max|tip|, θ in rad".into(),
        log_x: true,
        log_y: true,
        series,
    }
}
