//! `quasiflex run SCENE.toml`: integrate a scene and write its CSV.
//!
//! The scene names a body of the registry, the model (`rigid`, `perturbation`, `full`) and the
//! integrator. Every model's output is written in the full model's coordinates (the
//! perturbation solution reconstructed as `z0 + z1`, theory (P12); the rigid one with zero
//! deformation), so energy and momentum are always the exact functions of the full model
//! (theory §7.3). The CSV is written only after the run succeeded, through a temporary file and
//! a rename, so a failed run never leaves a half-written file.

use crate::record::{Recorder, Sink};
use anyhow::{Context, anyhow};
use quasiflex_runtime::scene::did_you_mean;
use quasiflex_runtime::{
    Body, Loads, ModelKind, Observation, Registry, Run, Scene, Scheme, Stats, Violation,
};
use std::fs;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Where to write the CSV (default: the scene's name with `.csv` beside it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also draw charts (attitude, tip, modes, drift, deformed shapes) as SVG and PNG into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// Reads and parses a scene file and finds its body in the registry.
pub fn load_scene(
    registry: &Registry,
    file: &Path,
) -> anyhow::Result<(Scene, &'static dyn Body, String)> {
    let path = file.display().to_string();
    let text = fs::read_to_string(file).with_context(|| format!("reading scene {path}"))?;
    let (scene, body) = scene_from_str(registry, &text, &path)?;
    Ok((scene, body, path))
}

/// Parses scene text (`path` names it in errors) and finds its body in the registry: every
/// check `run` makes before integrating, but the body's own ([`Scene::validate_body`], which
/// [`simulate`] makes). Errors about the scene are [`quasiflex_runtime::SceneError`]s.
pub fn scene_from_str(
    registry: &Registry,
    text: &str,
    path: &str,
) -> anyhow::Result<(Scene, &'static dyn Body)> {
    let scene = Scene::from_toml_str(text, path)?;
    if scene.stiffening
        && registry.get(&scene.body).is_some()
        && registry.get(&scene.module()).is_none()
    {
        return Err(scene
            .error_at(
                path,
                "stiffening",
                format!(
                    "the body `{}` has no variant with geometric stiffening: declare `stiffening: geometric;` in its .body file",
                    scene.body
                ),
            )
            .into());
    }
    let body = registry.get(&scene.module()).ok_or_else(|| {
        let names: Vec<&str> = registry.names().collect();
        let hint = did_you_mean(&scene.body, &names)
            .map_or(String::new(), |n| format!("did you mean `{n}`? "));
        scene.error_at(
            path,
            "body",
            format!(
                "unknown body `{}`; {hint}the bodies of this build are: {}",
                scene.body,
                names.join(", ")
            ),
        )
    })?;
    Ok((scene, body))
}

pub fn run(registry: &Registry, args: &RunArgs) -> anyhow::Result<()> {
    let (scene, body, path) = load_scene(registry, &args.scene)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.scene.with_extension("csv"));
    let start = Instant::now();
    let mut rec = Recorder::default();
    let sim = simulate(
        &scene,
        &path,
        body,
        scene.model,
        Scheme::Spec(scene.integrator),
        &mut rec,
    )?;
    let wall = start.elapsed();
    let result = rec.finish(body)?;
    write_atomic(&out, &result.csv).with_context(|| format!("writing {}", out.display()))?;
    if let Some(dir) = &args.plot {
        let written = crate::plots::write_run_plots(&scene, body, &rec, dir)?;
        eprintln!("charts: {} files in {}", written, dir.display());
    }
    for w in &sim.warnings {
        eprintln!("warning: {w}");
    }
    // Under loads energy and momentum change by the loads' work and impulse: those changes are
    // physics, not integration error, and are reported as such; only free motion has a drift.
    let conservation = if let Some((work, de)) = result.drive {
        format!(
            "driven: drive work = {work:.4e} J, E - E0 = {de:.4e} J (balance {:.1e} J, trapezoidal over outputs)",
            (work - de).abs()
        )
    } else if loaded(&scene, body) {
        let [e, p, h] = result.max_change;
        format!(
            "work of the loads max|E - E0| = {e:.1e} J, impulse max|P - P0| = {p:.1e} N s, \
             max|H - H0| = {h:.1e} N m s"
        )
    } else {
        let [e, p, h] = result.max_drift;
        format!("free motion, max drift E/P/H = {e:.1e}/{p:.1e}/{h:.1e} (relative)")
    };
    if let Some(t) = result.tip_past_tenth {
        eprintln!(
            "note: |tip| first exceeded ℓ/10 = {:.3} m at t = {t} s",
            0.1 * body.info().length
        );
    }
    let restarts = if sim.restarts.is_empty() {
        String::new()
    } else {
        format!(
            "re-linearised {} times (first at t = {} s), ",
            sim.restarts.len(),
            sim.restarts[0]
        )
    };
    // A spatial body's quaternion is renormalised after every step: how far it had drifted.
    let restarts = match body.info().motion {
        quasiflex_runtime::MotionKind::Spatial => {
            let e = sim.stats.max_norm_error;
            format!("{restarts}max| |e| - 1 | before projection = {e:.1e}, ")
        }
        quasiflex_runtime::MotionKind::Planar => restarts,
    };
    println!(
        "{} {}: t = {} s, {}, max|tip| = {:.3e} m, {conservation}, {restarts}steps = {} ({} rejected), \
         rhs = {}, wall = {:.1} ms -> {}",
        scene.body,
        format!("{:?}", scene.model).to_lowercase(),
        sim.t_end,
        result.final_state,
        result.max_tip,
        sim.stats.steps,
        sim.stats.rejected,
        sim.stats.rhs_evals,
        wall.as_secs_f64() * 1e3,
        out.display()
    );
    Ok(())
}

/// What a successful integration reports besides the recorded states.
#[derive(Debug)]
pub struct Simulation {
    pub t_end: f64,
    pub stats: Stats,
    /// Everything to tell the user: ignored input, then each validity crossing once.
    pub warnings: Vec<String>,
    /// The validity crossings (theory §6.1–6.2), each reason once at its first time.
    pub violations: Vec<Violation>,
    /// Times of the re-linearisations of a relinearising perturbation run, s.
    pub restarts: Vec<f64>,
}

/// Whether any of the scene's loads on `body` is non-zero at an output time (energy and
/// momentum then change by the loads' work and impulse).
pub(crate) fn loaded(scene: &Scene, body: &dyn Body) -> bool {
    let loads = scene.load_set(body.info().loads);
    let mut u = vec![0.0; loads.len()];
    scene.output_times().iter().any(|&t| {
        loads.eval_into(t, &mut u);
        u.iter().any(|v| *v != 0.0)
    })
}

/// Integrates `scene` on `body` with `model` and `scheme` (overriding the scene's own),
/// handing every output state to `sink`.
pub fn simulate<S: Sink>(
    scene: &Scene,
    path: &str,
    body: &dyn Body,
    model: ModelKind,
    scheme: Scheme,
    sink: &mut S,
) -> anyhow::Result<Simulation> {
    let info = body.info();
    scene.validate_body(path, info)?;
    let loads = scene.load_set(info.loads);
    let t_out = scene.output_times();
    let (y, x) = body.initial_state(
        &scene.initial,
        &scene.initial_q(info.n_modes),
        &scene.initial_p(info.n_modes),
    );
    let mut failure = None;
    let mut observer = |o: &Observation<'_>| match sink.record(body, o) {
        Ok(()) => ControlFlow::Continue(()),
        Err(e) => {
            failure = Some(e);
            ControlFlow::Break(())
        }
    };
    let run = Run {
        model,
        scheme,
        loads,
        y: &y,
        x: &x,
        t_out: &t_out,
        prescribed: scene.prescribed,
        validity: scene.validity,
    };
    let outcome = body
        .simulate(run, &mut observer)
        // Kept typed under the context: `stability` classes a failure by its variant.
        .map_err(|e| anyhow::Error::new(e).context(format!("{path}: integration failed")))?;
    if let Some(e) = failure {
        return Err(e);
    }
    let mut warnings: Vec<String> = outcome
        .warnings
        .iter()
        .map(|w| format!("{path}: {w}"))
        .collect();
    warnings.extend(outcome.violations.iter().map(|v| v.to_string()));
    Ok(Simulation {
        t_end: outcome.t_end,
        stats: outcome.stats,
        warnings,
        violations: outcome.violations,
        restarts: outcome.restarts,
    })
}

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, so
/// `path` is either the old file or the complete new one.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    Ok(written?)
}
