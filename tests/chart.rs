//! `quasiflex chart` and `quasiflex run --plot` end to end on a short slew.

use std::path::Path;
use std::process::Command;

const PNG: &[u8] = b"\x89PNG\r\n\x1a\n";

/// One second of the shipped slew (the torque's first half).
const SCENE: &str = r#"
body = "planar_beam"
duration = 1.0
output_interval = 0.01
model = "perturbation"

[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12

[initial]
theta = 0.0
omega = 0.0

[loads.torque]
kind = "bang_bang"
amplitude = 0.9
duration = 4.0
"#;

fn quasiflex(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_quasiflex"))
        .args(args)
        .output()
        .expect("running quasiflex");
    assert!(
        out.status.success(),
        "quasiflex {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn check_images(stem: &Path) {
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    assert!(svg.starts_with("<svg"), "{}", stem.display());
    let png = std::fs::read(stem.with_extension("png")).unwrap();
    assert_eq!(&png[..8], PNG, "{}", stem.display());
}

#[test]
fn chart_writes_csv_and_charts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew1.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.path().join("chart");
    let o = quasiflex(&[
        "chart",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--repeats",
        "1",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("reference convergence"), "{stdout}");
    // The winners and the perturbation-against-full comparison: every band row names a run of
    // each model, and the comparison rows end in a finite positive wall-time ratio.
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(stdout.contains(&summary), "summary.md is what was printed");
    assert!(
        summary
            .contains("modes 1, 2, 4, 8, 16; reference: 32 modes, full model (`planar_beam_n32`"),
        "{summary}"
    );
    let band_rows: Vec<&str> = summary.lines().filter(|l| l.starts_with("| 1e-")).collect();
    assert_eq!(band_rows.len(), 7, "{summary}");
    assert!(band_rows[0].contains("perturbation + ") && band_rows[0].contains("full + "));
    for what in ["| tip (m) | ", "| θ (rad) | "] {
        let row = summary.lines().find(|l| l.starts_with(what)).expect(what);
        let ratio: f64 = row
            .trim_end_matches(" |")
            .rsplit("| ")
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(ratio.is_finite() && ratio > 0.0, "{row}");
    }

    let mut rdr = csv::Reader::from_path(out.join("work_precision.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (method, integ, setting, modes) = (
        col("method"),
        col("integrator"),
        col("setting"),
        col("modes"),
    );
    let (tip, theta, status) = (col("tip_error_m"), col("attitude_error_rad"), col("status"));
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    for (m, i) in [
        ("rigid", "rk4"),
        ("rigid", "dopri5"),
        ("rigid", "exp_rk4"),
        ("perturbation", "rk4"),
        ("perturbation", "dopri5"),
        ("perturbation", "exp_rk4"),
        ("perturbation", "split"),
        ("full", "rk4"),
        ("full", "dopri5"),
        ("full", "exp_rk4"),
        ("perturbation", "split_alpha_0.8"),
        ("full", "trapezoidal"),
        ("full", "gen_alpha_0.8"),
    ] {
        assert!(
            rows.iter()
                .any(|r| &r[method] == m && &r[integ] == i && &r[status] == "ok"),
            "no successful {m} + {i} run"
        );
    }
    for r in &rows {
        if &r[status] == "ok" {
            let (t, a): (f64, f64) = (r[tip].parse().unwrap(), r[theta].parse().unwrap());
            assert!(t.is_finite() && a.is_finite(), "{r:?}");
        } else {
            assert_eq!(&r[status], "failed");
            assert!(!r[col("reason")].is_empty());
        }
    }
    // At the most modes charted, the full model's error against the full model with the same
    // modes falls with the tolerance (against the 32-mode reference, truncation would hide it).
    let same = col("tip_error_same_modes_m");
    let n_max = rows
        .iter()
        .map(|r| r[modes].parse::<usize>().unwrap())
        .max()
        .unwrap();
    let full_runs = |with: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| {
                &r[method] == "full"
                    && &r[integ] == with
                    && &r[status] == "ok"
                    && r[modes].parse::<usize>().unwrap() == n_max
            })
            .map(|r| (r[setting].parse().unwrap(), r[same].parse().unwrap()))
            .collect()
    };
    // Exponential RK4 runs at every step of its ladder (the stiff modes are in its linear
    // part), and halving the coarsest step gains more than order 3 would (measured 19×; finer
    // steps reach the round-off floor near 1e-16 m).
    let full_exp = full_runs("exp_rk4");
    assert_eq!(full_exp.len(), 4, "{full_exp:?}");
    assert!(
        full_exp[1].1 < full_exp[0].1 / 8.0 && full_exp[3].1 < 1e-2 * full_exp[0].1,
        "exp_rk4 error did not fall as h⁴: {full_exp:?}"
    );
    let full_dp = full_runs("dopri5");
    assert!(full_dp.len() >= 4, "{full_dp:?}");
    let (loose, tight) = (full_dp[0].1, full_dp.last().unwrap().1);
    assert!(tight < 1e-3 * loose, "{full_dp:?}");
    for w in full_dp.windows(2) {
        assert!(
            w[1].1 < 2.0 * w[0].1,
            "error rose with a tighter tolerance: {full_dp:?}"
        );
    }

    for stem in [
        "work_precision",
        "work_precision_max_modes",
        "error_vs_modes",
    ] {
        check_images(&out.join(stem));
    }
}

#[test]
fn run_plot_writes_charts() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew1.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let plots = dir.path().join("plots");
    let csv = dir.path().join("out.csv");
    quasiflex(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert!(csv.exists());
    for stem in ["attitude", "tip", "modes", "drift", "shapes"] {
        check_images(&plots.join(stem));
    }
    let shapes = std::fs::read_to_string(plots.join("shapes.svg")).unwrap();
    assert!(
        shapes.contains("t = 1.00 s") && shapes.contains('×'),
        "shape legend or factor missing"
    );
}

/// Half a second of the spacecraft's slew, started tilted and tumbling slowly, so that the
/// attitudes of two runs differ by rotations about no fixed axis.
const SPATIAL_SCENE: &str = r#"
body = "spacecraft"
duration = 0.5
output_interval = 0.05
model = "perturbation"

[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12

[initial]
omega = [0.02, -0.01, 0.0]
attitude = { axis = [1.0, 0.0, 0.0], angle = 0.5 }

[loads.slew]
kind = "sine_pulse"
amplitude = 2.12603
period = 40.0
"#;

/// The unit quaternions `e0..e3` at every output time of a `quasiflex run` CSV.
fn quaternions(csv_path: &Path) -> Vec<[f64; 4]> {
    let mut rdr = csv::Reader::from_path(csv_path).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col: Vec<usize> = ["e0", "e1", "e2", "e3"]
        .iter()
        .map(|n| h.iter().position(|c| c == *n).unwrap())
        .collect();
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            std::array::from_fn(|k| r[col[k]].parse().unwrap())
        })
        .collect()
}

#[test]
fn spatial_chart_measures_rotation_angles_and_writes_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("tilted.toml");
    std::fs::write(&scene, SPATIAL_SCENE).unwrap();
    let out = dir.path().join("chart");
    let o = quasiflex(&[
        "chart",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--repeats",
        "1",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for row in [
        "| rotation angle between attitudes (rad) | ",
        "| crossover at 18 coordinates |",
    ] {
        assert!(summary.contains(row), "{row} missing:\n{summary}");
    }
    assert!(stdout.contains("rad in attitude"), "{stdout}");

    let mut rdr = csv::Reader::from_path(out.join("work_precision.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    // Every variant (elastic coordinates over all fields: every field's count set to 1, 2, and
    // the declaration's 4 + 4 bending and 1 torsion per appendage) × every case: RK4 6, DP 8,
    // exp RK4 4 steps for each of three models, the split schemes 4 steps each (the spatial
    // ladder), the full implicit schemes 6 each.
    let per_variant = 3 * (6 + 8 + 4) + 2 * 4 + 2 * 6;
    assert_eq!(rows.len(), 3 * per_variant);
    for (body, n) in [
        ("spacecraft_n1", "6"),
        ("spacecraft_n2", "12"),
        ("spacecraft", "18"),
    ] {
        let of: Vec<&csv::StringRecord> = rows.iter().filter(|r| &r[col("body")] == body).collect();
        assert_eq!(of.len(), per_variant, "{body}");
        assert!(of.iter().all(|r| &r[col("modes")] == n), "{body}");
        // Every scheme runs spatial bodies (the split ones too, quaternion projected).
        for r in &of {
            assert_eq!(&r[col("status")], "ok", "{r:?}");
        }
        let splits = of
            .iter()
            .filter(|r| &r[col("integrator")] == "split")
            .map(|r| r[col("setting")].parse::<f64>().unwrap())
            .collect::<Vec<_>>();
        assert_eq!(splits, [1e-2, 5e-3, 2e-3, 1e-3], "{body}");
    }

    // The rigid model's attitude error at 18 coordinates, recomputed from two `quasiflex run`
    // CSVs (the reference's integrator on the full model, and the rigid run) with another
    // formula for the angle between unit quaternions: 4 asin(min |a ∓ b| / 2).
    let run = |model: &str, integrator: &str, name: &str| {
        let text = SPATIAL_SCENE
            .replace("model = \"perturbation\"", &format!("model = \"{model}\""))
            .replace("method = \"dopri5\"\nrtol = 1e-9\natol = 1e-12", integrator);
        let s = dir.path().join(format!("{name}.toml"));
        std::fs::write(&s, text).unwrap();
        let csv = dir.path().join(format!("{name}.csv"));
        quasiflex(&["run", s.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
        quaternions(&csv)
    };
    let reference = run("full", "method = \"exp_rk4\"\nstep = 1e-4", "reference");
    let rigid = run("rigid", "method = \"rk4\"\nstep = 1e-2", "rigid");
    assert_eq!(reference.len(), 11);
    let chord_angle = |a: &[f64; 4], b: &[f64; 4]| {
        let d = |s: f64| {
            (0..4)
                .map(|k| (a[k] - s * b[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        4.0 * (d(1.0).min(d(-1.0)) / 2.0).asin()
    };
    let expected = reference
        .iter()
        .zip(&rigid)
        .map(|(a, b)| chord_angle(a, b))
        .fold(0.0, f64::max);
    // The angle from the identity would not do: its difference is far smaller here.
    let from_identity = |e: &[f64; 4]| chord_angle(&[1.0, 0.0, 0.0, 0.0], e);
    let scalar = reference
        .iter()
        .zip(&rigid)
        .map(|(a, b)| (from_identity(a) - from_identity(b)).abs())
        .fold(0.0, f64::max);
    assert!(scalar < 0.5 * expected, "{scalar} vs {expected}");
    let charted: f64 = rows
        .iter()
        .find(|r| {
            &r[col("body")] == "spacecraft"
                && &r[col("method")] == "rigid"
                && &r[col("integrator")] == "rk4"
                && r[col("setting")].parse::<f64>().unwrap() == 1e-2
        })
        .unwrap()[col("attitude_error_rad")]
    .parse()
    .unwrap();
    assert!(
        (charted - expected).abs() <= 1e-5 * expected,
        "chart {charted} vs {expected}"
    );
}

/// The tip deflection at every output time of a `quasiflex run` CSV.
fn tips(csv_path: &Path) -> Vec<f64> {
    let mut rdr = csv::Reader::from_path(csv_path).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = h.iter().position(|c| c == "tip_deflection").unwrap();
    rdr.records()
        .map(|r| r.unwrap()[col].parse().unwrap())
        .collect()
}

/// Truncation against the 32-mode reference (`reference: modes = 32;`, the full model alone):
/// the full model with 16 modes is not the reference, so its tip error is not zero, and it is
/// smaller than the 8-mode model's. Each run with the chart's reference integrator
/// (exponential RK4, h = 1e-4 s), whose own error is far below these.
#[test]
fn sixteen_modes_are_measured_against_thirty_two() {
    let dir = tempfile::tempdir().unwrap();
    let run = |body: &str| {
        let text = SCENE
            .replace("body = \"planar_beam\"", &format!("body = \"{body}\""))
            .replace("model = \"perturbation\"", "model = \"full\"")
            .replace(
                "method = \"dopri5\"\nrtol = 1e-9\natol = 1e-12",
                "method = \"exp_rk4\"\nstep = 1e-4",
            );
        let s = dir.path().join(format!("{body}.toml"));
        std::fs::write(&s, text).unwrap();
        let csv = dir.path().join(format!("{body}.csv"));
        quasiflex(&["run", s.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
        tips(&csv)
    };
    let reference = run("planar_beam_n32");
    let scale = reference.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    let error = |body: &str| {
        let t = run(body);
        assert_eq!(t.len(), reference.len());
        t.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (e8, e16) = (error("planar_beam_n8"), error("planar_beam_n16"));
    eprintln!(
        "tip truncation against 32 modes: 8 modes {e8:.3e} m ({:.3e}), 16 modes {e16:.3e} m ({:.3e}); max|tip| {scale:.3e} m",
        e8 / scale,
        e16 / scale
    );
    assert!(scale > 1e-6, "{scale}");
    assert!(e16 > 0.0 && e16 < e8, "{e16} vs {e8}");
}

/// The reference module has the full model alone: the perturbation and rigid models of
/// `planar_beam_n32` are `SimulateError::NotGenerated`, typed, before any step.
#[test]
fn the_full_only_reference_refuses_the_other_models() {
    use quasiflex_runtime::{ModelKind, Scene, Scheme, SimulateError};
    let body = quasiflex_bodies::REGISTRY.get("planar_beam_n32").unwrap();
    let scene = Scene::from_toml_str(SCENE, "slew1.toml").unwrap();
    for model in [ModelKind::Perturbation, ModelKind::Rigid] {
        let mut rec = quasiflex::record::Recorder::default();
        let e = quasiflex::run::simulate(
            &scene,
            "slew1.toml",
            body,
            model,
            Scheme::Spec(scene.integrator),
            &mut rec,
        )
        .unwrap_err();
        let typed = e.downcast_ref::<SimulateError>();
        assert!(
            matches!(typed, Some(SimulateError::NotGenerated(m)) if *m == model),
            "{model:?}: {e:#}"
        );
    }
    assert!(body.generated(ModelKind::Full));
}

/// A body with a single variant is its own reference (today's behaviour), and the summary says
/// that truncation is not measured.
#[test]
fn a_single_variant_chart_says_truncation_is_not_measured() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("arm.toml");
    std::fs::write(
        &scene,
        r#"
body = "arm_planar"
duration = 0.1
output_interval = 0.01
model = "perturbation"

[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12

[initial]
theta = 0.0
omega = 0.0

[loads.motor]
kind = "constant"
value = 0.2
"#,
    )
    .unwrap();
    let out = dir.path().join("chart");
    quasiflex(&[
        "chart",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--repeats",
        "1",
    ]);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("modes 4; reference: 4 modes, full model (`arm_planar`")
            && summary.contains("the truncation of the mode count is not measured"),
        "{summary}"
    );
}
