//! `quasiflex chart SCENE.toml --out DIR`: work–precision and error-versus-modes charts.
//!
//! Runs the scene for every model (rigid, perturbation, full) × integrator (RK4 over a ladder
//! of steps, Dormand–Prince over a ladder of tolerances, exponential RK4 over a ladder of steps,
//! the split RK4 + trapezoidal and RK4 + generalized-α (ρ∞ = 0.8) schemes of the perturbation
//! model over a ladder of steps, and the full model's implicit trapezoidal rule and
//! generalized-α (ρ∞ = 0.8) over a ladder of steps) × mode-count variant of the scene's body
//! (with the scene's stiffening), and measures each run against a reference: the full model of
//! the variant with the most modes whose full model is generated ([`reference_variant`]; the
//! `.body`'s `reference: modes = N;`, generated with the full model alone), exponential RK4 at
//! h = 1e-4 s. The reference is not charted ([`candidate_variants`]), so every mode count's
//! truncation error is measured against more modes; a body with a single variant is its own
//! reference and the summary says that truncation is not measured. The reference is checked
//! against h = 5e-5 s and against Dormand–Prince at rtol 1e-12, and both differences are
//! printed. On a spatial body the split schemes' ladder
//! stops at h = 1e-3 s ([`cases::SPATIAL_SPLIT_STEPS`]: their step costs five times the full
//! model's trapezoidal one there); every other case runs as on a planar body.
//!
//! Errors are maxima over the scene's output times: tip deflection (absolute, m, and relative
//! to the reference's largest |tip|; a spatial body's tip is its first appendage's end along
//! its first field's axis) and attitude (rad): `|θ − θ_ref|` in the plane, in space the angle
//! of the rotation between the run's and the reference's attitudes (from the quaternions,
//! [`measure::Attitude`]), which is zero only for equal attitudes. Cost is the median wall time
//! of `--repeats` runs, taken round-robin over a variant's cases so that load changes during
//! the chart do not favour one model, and the right-hand-side count.
//!
//! The mode axis (the CSV's `modes`) counts elastic coordinates over all fields; the summary and
//! the error-against-modes chart name the counts charted and the reference's. A planar body's
//! variants on the ladder 1, 2, 4, 8, 16 are charted; a spatial body's variants set every
//! field's count, torsion included (the spacecraft: `spacecraft_n1` 6, `spacecraft_n2` 12, the
//! declaration's 4 + 4 bending and 1 torsion mode per appendage 18), and all of them are
//! charted; the CSV's `body` names the variant.
//!
//! A run whose tip error exceeds ten times the largest |tip| (or whose attitude error exceeds
//! 1 rad) is reported as failed (diverged), with its errors in the reason.
//!
//! Writes `work_precision.csv`, `summary.md` (the mode counts and the reference; the cheapest
//! run per error band; at the most modes charted, the perturbation model against the full one
//! at ten times its own error, both measured against the full model with the same modes, and
//! the crossover: from which error on the perturbation model is the cheaper one; the truncation
//! error of each mode count), `work_precision.svg/.png` (tip error against
//! wall time at the body's own mode count), `work_precision_max_modes.svg/.png` (the same at the
//! most modes charted, where truncation hides least of the integrator error),
//! `work_precision_attitude[_max_modes].svg/.png` (the attitude error the same ways) and
//! `error_vs_modes.svg/.png`.

pub(crate) mod cases;
pub(crate) mod measure;
mod report;

use crate::plot::write_chart;
use crate::run::load_scene;
use anyhow::{Context, bail};
use cases::{CHECK_STEP, DP_CHECK_RTOL, MODE_LADDER, REF_STEP, cases, dopri, exp_rk4, model_name};
use measure::{Row, max_diff, measure, median, reference_trace, time_case};
use quasiflex_runtime::{Body, ModelKind, MotionKind, Registry};
use report::{Labels, Metric, Reference, error_vs_modes, summary, work_precision, write_csv};
use std::path::PathBuf;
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

/// The truncation reference of `body`'s declaration: of the mode-count variants with `body`'s
/// equations (its stiffening, [`Registry::variants_of`]), the one with the most modes whose
/// full model is generated (a `reference: modes = N;` module, where the `.body` declares one),
/// with its mode count. `None` if no variant has the full model.
pub(crate) fn reference_variant(
    registry: &Registry,
    body: &dyn Body,
) -> Option<(usize, &'static dyn Body)> {
    registry
        .variants_of(body)
        .into_iter()
        .filter(|b| b.generated(ModelKind::Full))
        .map(|b| (b.info().n_modes, b))
        .next_back()
}

/// The mode-count variants charted (or planned) for `body`, by mode count: every variant with
/// its equations but the [`reference_variant`], whose truncation error would be zero by
/// construction; a planar body's only on the ladder 1, 2, 4, 8, 16 (a spatial body's variants
/// set every field's count, so their coordinate counts, 6, 12, 18 for the spacecraft, are not on
/// it: all are charted). A body with a single variant is its own reference and its only
/// candidate: truncation is then not measured.
pub(crate) fn candidate_variants(
    registry: &Registry,
    body: &dyn Body,
) -> Vec<(usize, &'static dyn Body)> {
    let spatial = body.info().motion == MotionKind::Spatial;
    let family = registry.variants_of(body);
    let reference = match family.len() {
        1 => None,
        _ => reference_variant(registry, body).map(|(_, b)| b.info().name),
    };
    family
        .into_iter()
        .filter(|b| Some(b.info().name) != reference)
        .map(|b| (b.info().n_modes, b))
        .filter(|(n, _)| spatial || MODE_LADDER.contains(n))
        .collect()
}

pub fn run(registry: &Registry, args: &ChartArgs) -> anyhow::Result<()> {
    let started = Instant::now();
    let (mut scene, body, path) = load_scene(registry, &args.scene)?;
    let vars = candidate_variants(registry, body);
    if vars.is_empty() {
        bail!("{path}: no mode-count variants of `{}`", scene.body);
    }
    let Some((ref_modes, ref_kind)) = reference_variant(registry, body) else {
        bail!(
            "{path}: the chart's reference is a full model, which the `orders:` of every \
             variant of `{}` leave out",
            scene.body
        );
    };
    // The most modes charted: where the summary compares the models and the `_max_modes`
    // charts are drawn (the reference itself, if it is charted).
    let (top_modes, top_kind) = *vars.last().expect("non-empty");
    let truncation_measured = vars.iter().all(|(n, _)| *n < ref_modes);
    let own_modes = body.info().n_modes;
    let names: Vec<(usize, &str)> = vars.iter().map(|(n, b)| (*n, b.info().name)).collect();
    let labels = Labels::new(
        body.info().motion,
        &names,
        (ref_modes, ref_kind.info().name),
    );

    let att = labels.attitude;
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

    eprintln!(
        "reference: full model, {} ({ref_modes} {}), exponential RK4 h = {REF_STEP:e} s",
        ref_kind.info().name,
        labels.modes
    );
    let (reference, ref_wall) = reference_trace(&scene, &path, ref_kind, exp_rk4(REF_STEP))?;
    let (check, _) = reference_trace(&scene, &path, ref_kind, exp_rk4(CHECK_STEP))?;
    let (dp, _) = reference_trace(&scene, &path, ref_kind, dopri(DP_CHECK_RTOL))?;
    let ref_tip_change = max_diff(&reference.tip, &check.tip);
    let ref_theta_change = reference.attitude_error(&check);
    let dp_tip_diff = max_diff(&reference.tip, &dp.tip);
    let dp_theta_diff = reference.attitude_error(&dp);
    let tip_scale = reference.tip_scale();
    eprintln!(
        "reference: max|tip| = {tip_scale:.4e} m, {ref_wall:.2} s; h = {CHECK_STEP:e} s changes \
         it by {ref_tip_change:.2e} m at the tip ({:.2e} relative), {ref_theta_change:.2e} rad in {att}",
        ref_tip_change / tip_scale
    );

    // Same-mode references: the full model of each variant with the reference's integrator
    // (none for a variant whose `orders:` leave the full model out: its same-mode errors are
    // not measured).
    let mut same = Vec::new();
    for &(modes, vkind) in &vars {
        if modes == ref_modes {
            same.push(Some(None));
        } else if vkind.generated(ModelKind::Full) {
            same.push(Some(Some(
                reference_trace(&scene, &path, vkind, exp_rk4(REF_STEP))?.0,
            )));
        } else {
            same.push(None);
        }
    }

    let all = cases(body.info().motion);
    let total = all.len() * vars.len();
    let mut rows = Vec::new();
    let mut k = 0;
    for (&(modes, vkind), same) in vars.iter().zip(&same) {
        let same = same.as_ref().map(|s| s.as_ref().unwrap_or(&reference));
        let first_row = rows.len();
        // A body built with only some `orders:` runs only those models.
        for &case in all.iter().filter(|c| vkind.generated(c.model)) {
            k += 1;
            let result = measure(&scene, &path, vkind, case, &reference, same, tip_scale);
            match &result {
                Ok(m) => eprintln!(
                    "[{k:3}/{total}] {:12} {:6} {:7.0e} n={modes:2}: tip {:.2e} (rel {:.1e}), {att} {:.2e}, {:.2e} s, {} rhs",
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
                body: vkind.info().name,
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
    // The criterion is on the tip error, the one the work-precision charts show; attitude
    // errors of the full model reach round-off (~1e-14 rad on θ ≈ 1 rad), where no reference
    // is tighter.
    let converged = ref_tip_change < 0.1 * smallest;
    println!(
        "reference check: Dormand–Prince rtol {DP_CHECK_RTOL:e} differs from the reference by \
         {dp_tip_diff:.2e} m at the tip ({:.2e} relative) and {dp_theta_diff:.2e} rad in {att}",
        dp_tip_diff / tip_scale
    );
    println!(
        "reference convergence: h {REF_STEP:e} -> {CHECK_STEP:e} s changes tip by {ref_tip_change:.2e} m \
         (smallest tip error charted {smallest:.2e} m, ratio {:.3}) and {att} by {ref_theta_change:.2e} rad \
         (smallest {att} error {smallest_theta:.2e} rad, ratio {:.3}): {}",
        ref_tip_change / smallest,
        ref_theta_change / smallest_theta,
        if converged {
            "tip converged (ratio < 0.1)"
        } else {
            "tip NOT converged: the smallest tip errors are reference error"
        }
    );

    write_csv(&args.out.join("work_precision.csv"), &rows)?;
    let summary = summary(
        &rows,
        top_modes,
        &Reference {
            modes: ref_modes,
            name: ref_kind.info().name,
            candidates: vars.iter().map(|(n, _)| *n).collect(),
            truncation_measured,
        },
        &labels,
    );
    print!("{summary}");
    crate::run::write_atomic(&args.out.join("summary.md"), summary.as_bytes())?;
    let title_scene = args
        .scene
        .file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    for (stem, metric) in [
        ("work_precision", Metric::Tip),
        ("work_precision_attitude", Metric::Attitude),
    ] {
        let chart = |modes, name| work_precision(&rows, modes, name, &title_scene, metric, &labels);
        write_chart(&chart(own_modes, body.info().name), &args.out.join(stem))?;
        write_chart(
            &chart(top_modes, top_kind.info().name),
            &args.out.join(format!("{stem}_max_modes")),
        )?;
    }
    write_chart(
        &error_vs_modes(&rows, &title_scene, ref_modes, &labels),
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

#[cfg(test)]
mod tests {
    use super::*;
    use quasiflex_bodies::REGISTRY;

    fn named(v: &[(usize, &'static dyn Body)]) -> Vec<(usize, &'static str)> {
        v.iter().map(|(n, b)| (*n, b.info().name)).collect()
    }

    /// The reference is the declared `reference:` module, with more modes than every
    /// candidate, and the candidates have the scene body's stiffening (the registry holds a
    /// stiffened and an unstiffened module at each of the spin arm's counts).
    #[test]
    fn the_reference_has_more_modes_than_every_candidate() {
        for (body, reference, candidates) in [
            (
                "planar_beam",
                (32, "planar_beam_n32"),
                &[
                    (1, "planar_beam_n1"),
                    (2, "planar_beam_n2"),
                    (4, "planar_beam"),
                    (8, "planar_beam_n8"),
                    (16, "planar_beam_n16"),
                ][..],
            ),
            (
                "spin_arm",
                (16, "spin_arm_n16"),
                &[(2, "spin_arm_n2"), (4, "spin_arm"), (8, "spin_arm_n8")][..],
            ),
            (
                "spin_arm_stiff",
                (16, "spin_arm_n16_stiff"),
                &[
                    (2, "spin_arm_n2_stiff"),
                    (4, "spin_arm_stiff"),
                    (8, "spin_arm_n8_stiff"),
                ][..],
            ),
            // A single variant is its own reference and its only candidate.
            ("spinner", (4, "spinner"), &[(4, "spinner")][..]),
        ] {
            let b = REGISTRY.get(body).unwrap();
            let r = reference_variant(&REGISTRY, b).unwrap();
            assert_eq!((r.0, r.1.info().name), reference, "{body}");
            assert_eq!(
                named(&candidate_variants(&REGISTRY, b)),
                candidates,
                "{body}"
            );
        }
        for &b in REGISTRY.bodies() {
            let (n, r) = reference_variant(&REGISTRY, b).unwrap();
            let c = candidate_variants(&REGISTRY, b);
            assert!(r.generated(ModelKind::Full), "{}", b.info().name);
            if c.len() > 1 {
                assert!(c.iter().all(|(k, _)| *k < n), "{}", b.info().name);
            }
            for (_, v) in c.iter().chain([&(n, r)]) {
                assert_eq!(
                    v.info().stiffening,
                    b.info().stiffening,
                    "{}: {}",
                    b.info().name,
                    v.info().name
                );
            }
        }
    }
}
