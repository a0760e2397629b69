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
    // At the reference's mode count, the full model's error falls with the tolerance.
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
            .map(|r| (r[setting].parse().unwrap(), r[tip].parse().unwrap()))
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
