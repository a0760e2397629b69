//! `quasiflex stability SCENE.toml --sweep step|spin|modes|load --out DIR`: stability maps.
//!
//! A grid over the step (or, for adaptive methods, the tolerance) and one scene parameter (the
//! spin rate, a scale of every load amplitude, or the body's mode-count variant); each cell is
//! run with each model (rigid, perturbation, full) and integrator of the chart's list
//! (`chart::cases::METHODS`; a scene with prescribed motion leaves out the rigid model and the
//! split schemes, which do not run it) and classed ([`classify`]) as accurate, stable but
//! inaccurate, or failed with its kind: blow-up (non-finite state, or a tip error past 10 ×
//! the reference's largest |tip|, at least 1e-6 of the body's length), validity-monitor stop,
//! step-size collapse or step budget, Newton failure.
//!
//! Each parameter value has its own reference, the chart's: the full model of the value's body
//! (the scene's own, or the mode-count variant of the row) by exponential RK4 at h = 1e-4 s,
//! checked against h = 5e-5 s. The error is the chart's measure on the scene's output times:
//! the larger of the tip-deflection error relative to the reference's largest |tip| and the
//! attitude error in rad. Mode-count rows are measured against their own mode count, so that
//! the map shows the scheme and the model, not modal truncation (that is `chart`'s
//! error-versus-modes figure).
//!
//! Writes `stability.csv` (one row per cell, grid order, no timings: the same inputs give the
//! same bytes), `maps.svg/.png` (every map) and, for a parameter sweep, `map_<model>_<integrator>
//! .svg/.png` per map. Nothing is written before every cell has run; then everything goes into
//! a staging folder in `DIR` and is renamed into place, so an error or an interruption leaves
//! no partial output.

pub mod classify;
mod map;
pub mod sweep;

use crate::chart::cases::{CHECK_STEP, Method, REF_STEP, Setting, exp_rk4, lines, model_name};
use crate::chart::measure::{DIVERGED_TIP, Trace, max_diff, reference_trace};
use crate::plot::write_figure;
use crate::run::load_scene;
use anyhow::{Context, bail};
use classify::{Class, Errors, Failure};
use indicatif::{ProgressBar, ProgressStyle};
use map::{MapFigure, Panel};
use quasiflex_runtime::{IntegratorSpec, ModelKind, Registry, Scheme, SimulateError};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use sweep::{Point, Sweep};

/// Default fixed steps, s: each divides a 10 ms output interval, so the step run is the step
/// asked for (fixed-step schemes cut each output interval into whole steps).
pub const DEFAULT_STEPS: [f64; 9] = [1e-2, 5e-3, 2.5e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4];
/// Default Dormand–Prince relative tolerances (atol = 1e-3 · rtol).
pub const DEFAULT_RTOLS: [f64; 7] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-8, 1e-10];

#[derive(clap::Args, Clone)]
pub struct StabilityArgs {
    /// The scene file (TOML); its model and integrator are ignored.
    pub scene: PathBuf,
    /// What the rows vary: only the step (a row per model and integrator), the spin rate, the
    /// mode count (the body's variants) or a scale of every load amplitude.
    #[arg(long, value_enum)]
    pub sweep: Sweep,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Parameter values: spin rates (rad/s), load scales, or mode counts (default: spin 1/6 …
    /// 5/3 of the scene's rate, or 0,5,10,20,40,60,80 rad/s if it has none; load
    /// 1,10,100,1e3,3e3,1e4,3e4; every variant).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub values: Vec<f64>,
    /// Fixed steps of the fixed-step schemes, s (default: 1e-2,5e-3,2.5e-3,2e-3,1e-3,5e-4,
    /// 2.5e-4,2e-4,1e-4).
    #[arg(long, value_delimiter = ',')]
    pub steps: Vec<f64>,
    /// Relative tolerances of the adaptive schemes, atol = 1e-3 · rtol (default: 1e-1,1e-2,
    /// 1e-3,1e-4,1e-6,1e-8,1e-10).
    #[arg(long, value_delimiter = ',')]
    pub rtols: Vec<f64>,
    /// A run is accurate if its error (tip relative to max|tip|, attitude in rad) is at most this.
    #[arg(long, default_value_t = 1e-2)]
    pub tol: f64,
    /// Step budget of an adaptive run.
    #[arg(long, default_value_t = 100_000)]
    pub max_steps: usize,
    /// Models to run (default all): rigid, perturbation, full.
    #[arg(long, value_delimiter = ',')]
    pub models: Vec<String>,
    /// Integrators to run (default all): rk4, dopri5, exp_rk4, split.
    #[arg(long, value_delimiter = ',')]
    pub integrators: Vec<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Stop every cell's run at its first validity crossing (the scene's `[validity] action =
    /// "stop"`), so that a model leaving its validity is a monitor-stop cell rather than a run
    /// that warns and carries on. The reference keeps the scene's own action.
    #[arg(long)]
    pub stop_on_invalid: bool,
}

/// One cell: a parameter value (index into the points), a model and method, a setting.
#[derive(Clone, Copy)]
struct Cell {
    point: usize,
    model: ModelKind,
    method: &'static Method,
    setting: f64,
}

/// What a cell gave.
struct CellResult {
    class: Class,
    errors: Option<Errors>,
    failed_at: Option<f64>,
    reason: String,
}

/// A parameter value's reference, or why it failed.
struct Reference {
    trace: Result<Trace, String>,
    /// Largest change of the tip (relative to max|tip|) and the attitude (rad) when its step is
    /// halved.
    check: Option<(f64, f64)>,
}

fn parse_models(names: &[String]) -> anyhow::Result<Vec<ModelKind>> {
    let all = [ModelKind::Rigid, ModelKind::Perturbation, ModelKind::Full];
    if names.is_empty() {
        return Ok(all.to_vec());
    }
    names
        .iter()
        .map(|n| {
            all.into_iter()
                .find(|m| model_name(*m) == n)
                .with_context(|| {
                    format!("--models: unknown model `{n}`; expected rigid, perturbation or full")
                })
        })
        .collect()
}

fn parse_methods(names: &[String]) -> anyhow::Result<Vec<&'static str>> {
    let all: Vec<&'static str> = crate::chart::cases::METHODS
        .iter()
        .map(|m| m.name)
        .collect();
    if names.is_empty() {
        return Ok(all);
    }
    names
        .iter()
        .map(|n| {
            all.iter().copied().find(|m| m == n).with_context(|| {
                format!(
                    "--integrators: unknown integrator `{n}`; expected one of {}",
                    all.join(", ")
                )
            })
        })
        .collect()
}

fn check_settings(flag: &str, v: &[f64]) -> anyhow::Result<()> {
    if v.is_empty() {
        bail!("{flag}: give at least one value");
    }
    if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        bail!("{flag}: {x} is not a finite number > 0");
    }
    Ok(())
}

/// The scheme of `method` at `setting`, an adaptive one with the step budget.
fn scheme(method: &Method, setting: f64, max_steps: usize) -> Scheme {
    match (method.scheme)(setting) {
        Scheme::Spec(IntegratorSpec::Dopri5 {
            rtol, atol, h_max, ..
        }) => Scheme::Spec(IntegratorSpec::Dopri5 {
            rtol,
            atol,
            h_max,
            max_steps: Some(max_steps),
        }),
        s => s,
    }
}

fn reference(p: &Point, path: &str) -> Reference {
    let run = |h| reference_trace(&p.scene, path, p.body, exp_rk4(h)).map(|(t, _)| t);
    match run(REF_STEP) {
        Err(e) => Reference {
            trace: Err(format!("{e:#}")),
            check: None,
        },
        Ok(r) => {
            let check = run(CHECK_STEP).ok().map(|c| {
                (
                    max_diff(&r.tip, &c.tip) / classify::tip_scale(&r, p.body.info().length),
                    r.attitude_error(&c),
                )
            });
            Reference {
                trace: Ok(r),
                check,
            }
        }
    }
}

fn run_cell(
    p: &Point,
    path: &str,
    c: &Cell,
    reference: &Reference,
    args: &StabilityArgs,
) -> CellResult {
    let mut trace = Trace::default();
    let mut scene = p.scene.clone();
    if args.stop_on_invalid {
        scene.validity.action = quasiflex_runtime::ValidityAction::Stop;
    }
    let sim = crate::run::simulate(
        &scene,
        path,
        p.body,
        c.model,
        scheme(c.method, c.setting, args.max_steps),
        &mut trace,
    );
    match sim {
        Err(e) => {
            let typed = e.downcast_ref::<SimulateError>();
            let (kind, t) = typed.map_or((Failure::Other, None), classify::failure);
            CellResult {
                class: Class::Failed(kind),
                errors: None,
                failed_at: t,
                reason: typed.map_or_else(|| format!("{e:#}"), |s| s.to_string()),
            }
        }
        Ok(sim) => {
            let warnings = sim.warnings.join("; ");
            let Ok(r) = &reference.trace else {
                return CellResult {
                    class: Class::Unchecked,
                    errors: None,
                    failed_at: None,
                    reason: "the reference failed at this value".into(),
                };
            };
            let length = p.body.info().length;
            let e = classify::errors(&trace, r, length);
            let class = classify::completed(&e, args.tol);
            let reason = match e.grew_at {
                Some(t) => format!(
                    "tip error passed {DIVERGED_TIP} × max|tip| ({:.2e} m) at t = {t} s",
                    classify::tip_scale(r, length)
                ),
                None => warnings,
            };
            CellResult {
                class,
                failed_at: e.grew_at,
                errors: Some(e),
                reason,
            }
        }
    }
}

/// A parameter value as the rows and the summary print it.
fn value_label(sweep: Sweep, v: f64) -> String {
    match sweep {
        Sweep::Step => String::new(),
        Sweep::Modes => format!("{v}"),
        _ if v == 0.0 || (1e-3..1e4).contains(&v.abs()) => format!("{v}"),
        _ => format!("{v:e}"),
    }
}

pub fn run(registry: &Registry, args: &StabilityArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let mut args = args.clone();
    if args.steps.is_empty() {
        args.steps = DEFAULT_STEPS.to_vec();
    }
    if args.rtols.is_empty() {
        args.rtols = DEFAULT_RTOLS.to_vec();
    }
    let args = &args;
    let (scene, body, path) = load_scene(registry, &args.scene)?;
    check_settings("--steps", &args.steps)?;
    check_settings("--rtols", &args.rtols)?;
    if !(args.tol.is_finite() && args.tol > 0.0) {
        bail!("--tol: {} is not a finite number > 0", args.tol);
    }
    if args.max_steps == 0 {
        bail!("--max-steps: must be at least 1");
    }
    // Fixed-step schemes cut each output interval into whole steps (`runtime::ode`): say so
    // where that is not the step asked for, since the map is labelled with the latter.
    let dt = scene.output_interval;
    for &h in &args.steps {
        let run = dt / ((dt / h) * (1.0 - 1e-12)).ceil().max(1.0);
        if (run - h).abs() > 1e-9 * h {
            eprintln!(
                "note: h = {h:e} s does not divide the output interval {dt} s; fixed-step runs \
                 use {run:e} s"
            );
        }
    }
    let models = parse_models(&args.models)?;
    let methods = parse_methods(&args.integrators)?;
    let points = sweep::points(registry, &scene, &path, body, args.sweep, &args.values)?;
    // Validate every row's scene on its body before anything runs.
    for p in &points {
        let info = p.body.info();
        p.scene.validate_body(&path, info)?;
    }
    // Prescribed rigid motion is run by the full and perturbation models, not by the rigid
    // model or the split scheme: those cells are left out rather than failed.
    let prescribed = scene.prescribed.is_active();
    let lines: Vec<(ModelKind, &'static Method)> = lines()
        .into_iter()
        .filter(|(m, method)| models.contains(m) && methods.contains(&method.name))
        // A body built with only some `orders:` runs only those models.
        .filter(|(m, _)| points.iter().all(|p| p.body.generated(*m)))
        .filter(|(m, method)| {
            let split = matches!((method.scheme)(1e-3), Scheme::Split { .. });
            !(prescribed && (*m == ModelKind::Rigid || split))
        })
        .collect();
    if lines.is_empty() {
        bail!(
            "no model runs any of the integrators asked for (the split scheme is the \
             perturbation model's only; a scene with prescribed motion runs neither the rigid \
             model nor the split scheme)"
        );
    }
    let settings = |m: &Method| match m.setting {
        Setting::Step => &args.steps,
        Setting::Tolerance => &args.rtols,
    };
    let cells: Vec<Cell> = (0..points.len())
        .flat_map(|point| {
            lines.iter().flat_map(move |&(model, method)| {
                settings(method).iter().map(move |&setting| Cell {
                    point,
                    model,
                    method,
                    setting,
                })
            })
        })
        .collect();

    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(j) = args.jobs {
            b = b.num_threads(j.max(1));
        }
        b.build().context("starting the worker threads")?
    };
    let bar = ProgressBar::new((points.len() + cells.len()) as u64).with_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} runs, {elapsed} elapsed, {eta} left",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("stability {}", args.sweep.name()));
    let (references, results) = pool.install(|| {
        let references: Vec<Reference> = points
            .par_iter()
            .map(|p| {
                let r = reference(p, &path);
                bar.inc(1);
                r
            })
            .collect();
        let results: Vec<CellResult> = cells
            .par_iter()
            .map(|c| {
                let r = run_cell(&points[c.point], &path, c, &references[c.point], args);
                bar.inc(1);
                r
            })
            .collect();
        (references, results)
    });
    bar.finish_and_clear();

    let csv = csv_bytes(args.sweep, &points, &cells, &results)?;
    let figures = figures(
        args,
        &scene_name(&args.scene),
        &points,
        &lines,
        &cells,
        &results,
    );
    write_outputs(&args.out, &csv, &figures)?;
    print!(
        "{}",
        summary(
            args,
            &path,
            &points,
            &references,
            &lines,
            &cells,
            &results,
            started
        )
    );
    Ok(())
}

fn scene_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or_else(String::new, |v| format!("{v:.6e}"))
}

fn csv_bytes(
    sweep: Sweep,
    points: &[Point],
    cells: &[Cell],
    results: &[CellResult],
) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "sweep",
        "parameter",
        "body",
        "model",
        "integrator",
        "setting_kind",
        "setting",
        "class",
        "error",
        "tip_error_rel",
        "attitude_error_rad",
        "failure_time_s",
        "reason",
    ])?;
    for (c, r) in cells.iter().zip(results) {
        let p = &points[c.point];
        let e = r.errors.as_ref();
        w.write_record([
            sweep.name().to_string(),
            if sweep == Sweep::Step {
                String::new()
            } else {
                format!("{}", p.value)
            },
            p.body.info().name.to_string(),
            model_name(c.model).to_string(),
            c.method.name.to_string(),
            match c.method.setting {
                Setting::Step => "step_s",
                Setting::Tolerance => "rtol",
            }
            .to_string(),
            format!("{:e}", c.setting),
            r.class.name().to_string(),
            fmt_opt(e.map(Errors::error)),
            fmt_opt(e.map(|e| e.tip_rel)),
            fmt_opt(e.map(|e| e.theta)),
            r.failed_at.map_or_else(String::new, |t| format!("{t}")),
            r.reason.clone(),
        ])?;
    }
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("building the CSV: {e}"))
}

fn setting_label(s: Setting) -> &'static str {
    match s {
        Setting::Step => "step h (s), log scale",
        Setting::Tolerance => "rtol (atol = 1e-3·rtol), log scale",
    }
}

/// The figures to write: `(file stem, figure)`.
fn figures(
    args: &StabilityArgs,
    scene: &str,
    points: &[Point],
    lines: &[(ModelKind, &'static Method)],
    cells: &[Cell],
    results: &[CellResult],
) -> Vec<(String, MapFigure)> {
    let sweep = args.sweep;
    let title = format!(
        "Stability map, {scene}: {} sweep, accurate = error ≤ {:e}",
        sweep.name(),
        args.tol
    );
    let cell_of = |(c, r): (&Cell, &CellResult)| (c.setting, r.class);
    let mut out = Vec::new();
    if sweep == Sweep::Step {
        // One panel per kind of setting, a row per model and integrator.
        let mut panels = Vec::new();
        for kind in [Setting::Step, Setting::Tolerance] {
            let rows: Vec<(ModelKind, &Method)> = lines
                .iter()
                .copied()
                .filter(|l| l.1.setting == kind)
                .collect();
            if rows.is_empty() {
                continue;
            }
            let cells = cells
                .iter()
                .zip(results)
                .filter_map(|(c, r)| {
                    let row = rows
                        .iter()
                        .position(|l| l.0 == c.model && l.1.name == c.method.name)?;
                    let (s, class) = cell_of((c, r));
                    Some((row, s, class))
                })
                .collect();
            panels.push(Panel {
                title: match kind {
                    Setting::Step => "fixed-step schemes".into(),
                    Setting::Tolerance => "adaptive schemes".into(),
                },
                x_label: setting_label(kind).into(),
                y_label: sweep.label().into(),
                columns: match kind {
                    Setting::Step => args.steps.clone(),
                    Setting::Tolerance => args.rtols.clone(),
                },
                rows: rows
                    .iter()
                    .map(|(m, method)| format!("{} + {}", model_name(*m), method.name))
                    .collect(),
                cells,
            });
        }
        let cols = panels.len();
        out.push((
            "maps".to_string(),
            MapFigure {
                title,
                panels,
                cols,
                panel_size: (760, 120 + 34 * lines.len() as u32),
            },
        ));
        return out;
    }
    let rows: Vec<String> = points.iter().map(|p| value_label(sweep, p.value)).collect();
    let panel = |&(model, method): &(ModelKind, &'static Method)| Panel {
        title: format!("{} + {}", model_name(model), method.name),
        x_label: setting_label(method.setting).into(),
        y_label: sweep.label().into(),
        columns: match method.setting {
            Setting::Step => args.steps.clone(),
            Setting::Tolerance => args.rtols.clone(),
        },
        rows: rows.clone(),
        cells: cells
            .iter()
            .zip(results)
            .filter(|(c, _)| c.model == model && c.method.name == method.name)
            .map(|(c, r)| (c.point, c.setting, r.class))
            .collect(),
    };
    let size = (620, 110 + 34 * rows.len() as u32);
    out.push((
        "maps".to_string(),
        MapFigure {
            title: title.clone(),
            panels: lines.iter().map(panel).collect(),
            cols: 3,
            panel_size: size,
        },
    ));
    for l in lines {
        out.push((
            // No dot in a file stem: `gen_alpha_0.8` would lose its `.8` to the extension.
            format!("map_{}_{}", model_name(l.0), l.1.name).replace('.', "_"),
            MapFigure {
                title: title.clone(),
                panels: vec![panel(l)],
                cols: 1,
                panel_size: (900, size.1 + 40),
            },
        ));
    }
    out
}

/// Removes the staging folder however the command ends.
struct Staging(PathBuf);

impl Drop for Staging {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes everything into a staging folder inside `out`, then renames each file into `out`.
fn write_outputs(out: &Path, csv: &[u8], figures: &[(String, MapFigure)]) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stage = Staging(out.join(format!(".stability.{}.tmp", std::process::id())));
    std::fs::create_dir_all(&stage.0).with_context(|| format!("creating {}", stage.0.display()))?;
    let mut files = vec!["stability.csv".to_string()];
    std::fs::write(stage.0.join("stability.csv"), csv)
        .with_context(|| format!("writing {}", stage.0.display()))?;
    for (stem, fig) in figures {
        write_figure(fig, &stage.0.join(stem))?;
        files.push(format!("{stem}.svg"));
        files.push(format!("{stem}.png"));
    }
    // Nothing is renamed unless every destination can take a file.
    if let Some(f) = files.iter().find(|f| out.join(f).is_dir()) {
        bail!(
            "cannot write {}: a directory is in the way",
            out.join(f).display()
        );
    }
    for f in &files {
        std::fs::rename(stage.0.join(f), out.join(f))
            .with_context(|| format!("writing {}", out.join(f).display()))?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn summary(
    args: &StabilityArgs,
    path: &str,
    points: &[Point],
    references: &[Reference],
    lines: &[(ModelKind, &'static Method)],
    cells: &[Cell],
    results: &[CellResult],
    started: Instant,
) -> String {
    let mut s = String::new();
    let sweep = args.sweep;
    // A spatial body's attitude error is the angle of the rotation between the attitudes.
    let attitude = match points.first().map(|p| p.body.info().motion) {
        Some(quasiflex_runtime::MotionKind::Spatial) => "attitude rotation angle",
        _ => "θ",
    };
    let _ = writeln!(
        s,
        "stability {path}, sweep {}: {} cells, accurate = error ≤ {:e} (tip / max|tip|, {attitude} in rad)",
        sweep.name(),
        cells.len(),
        args.tol
    );
    let failed_refs: Vec<String> = points
        .iter()
        .zip(references)
        .filter_map(|(p, r)| {
            r.trace
                .as_ref()
                .err()
                .map(|e| format!("{} ({e})", value_label(sweep, p.value)))
        })
        .collect();
    let worst = references
        .iter()
        .filter_map(|r| r.check)
        .fold((0.0f64, 0.0f64), |a, b| (a.0.max(b.0), a.1.max(b.1)));
    // Rows whose reference moves by more than a tenth of the tolerance when its step is halved.
    let loose: Vec<String> = points
        .iter()
        .zip(references)
        .filter(|(_, r)| r.check.is_some_and(|c| c.0.max(c.1) > 0.1 * args.tol))
        .map(|(p, _)| value_label(sweep, p.value))
        .collect();
    let _ = writeln!(
        s,
        "reference: full model, exponential RK4 h = {REF_STEP:e} s per row; h = {CHECK_STEP:e} s \
         moves it by at most {:.1e} (tip, relative) and {:.1e} rad{}",
        worst.0,
        worst.1,
        if loose.is_empty() {
            String::new()
        } else {
            format!(
                "; NOT converged to a tenth of the tolerance at {}",
                loose.join(", ")
            )
        }
    );
    if !failed_refs.is_empty() {
        let _ = writeln!(s, "reference failed at: {}", failed_refs.join("; "));
    }
    let _ = writeln!(
        s,
        "{:24} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5}  largest setting accurate / stable at every row",
        "model + integrator", "acc", "inacc", "blow", "monit", "steps", "newtn", "other"
    );
    for &(model, method) in lines {
        let of: Vec<(&Cell, &CellResult)> = cells
            .iter()
            .zip(results)
            .filter(|(c, _)| c.model == model && c.method.name == method.name)
            .collect();
        let count = |f: &dyn Fn(Class) -> bool| of.iter().filter(|(_, r)| f(r.class)).count();
        let largest = |ok: &dyn Fn(Class) -> bool| -> String {
            let mut settings: Vec<f64> = of.iter().map(|(c, _)| c.setting).collect();
            settings.sort_by(|a, b| b.total_cmp(a));
            settings.dedup();
            settings
                .into_iter()
                .find(|&st| {
                    of.iter()
                        .filter(|(c, _)| c.setting == st)
                        .all(|(_, r)| ok(r.class))
                })
                .map_or("none".into(), |v| format!("{v:e}"))
        };
        let f = |k: Failure| count(&|c| c == Class::Failed(k));
        let _ = writeln!(
            s,
            "{:24} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5} {:>5}  {} / {}",
            format!("{} + {}", model_name(model), method.name),
            count(&|c| c == Class::Accurate),
            count(&|c| c == Class::Inaccurate),
            f(Failure::BlowUp),
            f(Failure::MonitorStop),
            f(Failure::StepLimit),
            f(Failure::Newton),
            f(Failure::Other) + count(&|c| c == Class::Unchecked),
            largest(&|c| c == Class::Accurate),
            largest(&|c| !c.is_failure()),
        );
    }
    let _ = writeln!(
        s,
        "{} runs in {:.1} s -> {}",
        cells.len() + points.len(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    s
}
