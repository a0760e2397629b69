//! `quasiflex stability` end to end on small grids: RK4's stability limit h·ω_max = 2√2 on the
//! slew beam, the classes of a load sweep, byte-identical CSVs across runs, clear errors on
//! scenes a sweep does not fit, and no partial output from a failed or interrupted run.

use clap::Parser;
use quasiflex::stability::StabilityArgs;
use quasiflex_runtime::{Body, Registry};
use std::path::Path;
use std::process::Command;

const PNG: &[u8] = b"\x89PNG\r\n\x1a\n";

/// The slew of `scenes/slew.toml` (torque amplitude `torque`), `duration` s, output every
/// `interval` s.
fn slew(duration: f64, interval: f64, torque: f64) -> String {
    format!(
        r#"
body = "planar_beam"
duration = {duration:e}
output_interval = {interval:e}
model = "perturbation"

[integrator]
method = "exp_rk4"
step = 5e-3

[initial]
theta = 0.0
omega = 0.0

[loads.torque]
kind = "bang_bang"
amplitude = {torque:e}
duration = 4.0
"#
    )
}

fn quasiflex(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quasiflex"))
        .args(args)
        .output()
        .expect("running quasiflex")
}

fn ok(args: &[&str]) -> String {
    let out = quasiflex(args);
    assert!(
        out.status.success(),
        "quasiflex {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The CSV's rows as maps from column name to value.
fn rows(csv: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            header
                .iter()
                .cloned()
                .zip(rec.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

/// The free-free beam's k-th non-zero root of cos x cosh x = 1, by bisection on
/// ((k + ½)π ± 0.3): the roots lie within 0.02 of (k + ½)π.
fn free_free_root(k: usize) -> f64 {
    let f = |x: f64| x.cos() * x.cosh() - 1.0;
    let c = (k as f64 + 0.5) * std::f64::consts::PI;
    let (mut a, mut b) = (c - 0.3, c + 0.3);
    assert!(f(a) * f(b) < 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(a) * f(m) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn rk4_fails_beyond_its_limit_and_is_stable_at_half_of_it() {
    // planar_beam.body: L = 2 m, ρA = 2.7 kg/m, EI = 700 N m², 4 free-free modes; its
    // stiffest mode is ω4 = (β4 L)² √(EI / (ρA L⁴)) (the generated constants give these
    // eigenvalues to 1e-8).
    let omega_max = free_free_root(4).powi(2) * (700.0f64 / (2.7 * 2.0f64.powi(4))).sqrt();
    assert!((omega_max - 804.5).abs() < 0.5, "{omega_max}");
    let limit = 2.0 * 2.0f64.sqrt() / omega_max;
    // Fixed steps cut each output interval into whole steps: with the interval 1.5 × the
    // limit, one step per interval is h·ω_max = 1.5 · 2√2, three steps exactly half the limit.
    let interval = 1.5 * limit;
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(1.0, interval, 0.9)).unwrap();
    let out = dir.path().join("map");
    let steps = format!("{:e},{:e}", interval, interval / 3.0);
    let stdout = ok(&[
        "stability",
        scene.to_str().unwrap(),
        "--sweep",
        "step",
        "--integrators",
        "rk4",
        "--models",
        "perturbation,full",
        "--steps",
        &steps,
        "--out",
        out.to_str().unwrap(),
    ]);
    let rows = rows(&out.join("stability.csv"));
    assert_eq!(rows.len(), 4, "{stdout}");
    for r in &rows {
        let h: f64 = r["setting"].parse().unwrap();
        let hw = h * omega_max;
        if hw > 2.0 * 2.0f64.sqrt() * 1.1 {
            assert_eq!(r["class"], "blow-up", "{r:?}");
            let t: f64 = r["failure_time_s"].parse().unwrap();
            assert!(t > 0.0 && t <= 1.0, "{r:?}");
            assert!(!r["reason"].is_empty(), "{r:?}");
        } else {
            assert!((hw - 2.0f64.sqrt()).abs() < 1e-9, "h·ω_max = {hw}");
            assert_eq!(r["class"], "accurate", "{r:?}");
            let e: f64 = r["error"].parse().unwrap();
            assert!(e < 1e-2, "{r:?}");
        }
    }
    assert!(stdout.contains("perturbation + rk4"), "{stdout}");
    let svg = std::fs::read_to_string(out.join("maps.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("blow-up"), "legend");
    assert_eq!(&std::fs::read(out.join("maps.png")).unwrap()[..8], PNG);
}

#[test]
fn the_rk4_boundary_moves_with_the_mode_count() {
    // ω_max of the 8- and 16-mode variants (closed form, as above): 2870 and 10 816 rad/s.
    let scale = (700.0f64 / (2.7 * 2.0f64.powi(4))).sqrt();
    let (w8, w16) = (
        free_free_root(8).powi(2) * scale,
        free_free_root(16).powi(2) * scale,
    );
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(0.5, 0.01, 0.9)).unwrap();
    let out = dir.path().join("map");
    ok(&[
        "stability",
        scene.to_str().unwrap(),
        "--sweep",
        "modes",
        "--values",
        "8,16",
        "--integrators",
        "rk4",
        "--models",
        "full",
        "--steps",
        "5e-4,2.5e-4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let rows = rows(&out.join("stability.csv"));
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let h: f64 = r["setting"].parse().unwrap();
        let w = if r["parameter"] == "8" { w8 } else { w16 };
        assert_eq!(r["body"], format!("planar_beam_n{}", r["parameter"]));
        // 5e-4 s is 1.9 × the 16-mode limit and 0.51 × the 8-mode one; 2.5e-4 s is below both.
        let expect = if h * w > 2.0 * 2.0f64.sqrt() {
            "blow-up"
        } else {
            "accurate"
        };
        assert_eq!(r["class"], expect, "h·ω_max = {}: {r:?}", h * w);
    }
    assert!(rows.iter().any(|r| r["class"] == "blow-up"));
}

#[test]
fn load_sweep_drives_the_perturbation_model_out_and_the_csv_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(2.0, 0.01, 0.9)).unwrap();
    let run = |out: &Path| {
        ok(&[
            "stability",
            scene.to_str().unwrap(),
            "--sweep",
            "load",
            "--values",
            "1,1e4",
            "--integrators",
            "exp_rk4,dopri5",
            "--models",
            "perturbation,full",
            "--steps",
            "5e-3",
            "--rtols",
            "1e-8",
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run(&a);
    run(&b);
    let csv = std::fs::read(a.join("stability.csv")).unwrap();
    assert_eq!(csv, std::fs::read(b.join("stability.csv")).unwrap());
    let rows = rows(&a.join("stability.csv"));
    // 2 values × 2 models × (one step + one tolerance), in grid order.
    assert_eq!(rows.len(), 8);
    for r in &rows {
        let (scale, model) = (r["parameter"].as_str(), r["model"].as_str());
        match (scale, model) {
            // The slew itself: every run reproduces the reference.
            ("1", _) => assert_eq!(r["class"], "accurate", "{r:?}"),
            // 9 kN m on a 2 m beam: the linearised deformation overflows.
            ("10000", "perturbation") => {
                assert_eq!(r["class"], "blow-up", "{r:?}");
                assert!(r["reason"].contains("non-finite"), "{r:?}");
                let t: f64 = r["failure_time_s"].parse().unwrap();
                assert!(t > 0.0 && t < 2.0, "{r:?}");
            }
            ("10000", "full") => assert!(
                r["class"] == "accurate" || r["class"] == "inaccurate",
                "{r:?}"
            ),
            _ => panic!("unexpected row {r:?}"),
        }
    }
    // A map per model and integrator, and the overview.
    for stem in [
        "maps",
        "map_perturbation_exp_rk4",
        "map_perturbation_dopri5",
        "map_full_exp_rk4",
        "map_full_dopri5",
    ] {
        let svg = std::fs::read_to_string(a.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg"), "{stem}");
        assert!(svg.contains("load scale"), "{stem}: axis label");
        assert_eq!(
            &std::fs::read(a.join(format!("{stem}.png"))).unwrap()[..8],
            PNG
        );
    }
    let names: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains("tmp")), "{names:?}");
}

/// The spin-up of `scenes/spinup_6.toml`, shortened: `law` is the hub's `[prescribed]` theta.
fn spinup(law: &str) -> String {
    format!(
        r#"
body = "spin_arm"
duration = 1.0
output_interval = 0.01
model = "perturbation"

[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12

[initial]

[prescribed]
theta = {law}
r = "fixed"
"#
    )
}

#[test]
fn a_spin_sweep_sets_the_prescribed_law_and_runs_the_models_that_take_it() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("spinup.toml");
    std::fs::write(
        &scene,
        spinup(r#"{ law = "spin_up", rate = 6.0, ramp = 0.5 }"#),
    )
    .unwrap();
    let out = dir.path().join("map");
    let stdout = ok(&[
        "stability",
        scene.to_str().unwrap(),
        "--sweep",
        "spin",
        "--integrators",
        "exp_rk4,split",
        "--steps",
        "1e-2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let rows = rows(&out.join("stability.csv"));
    // The default rates are 1/6 … 5/3 of the scene's 6 rad/s; the rigid model and the split
    // scheme do not take prescribed motion and are left out.
    let rates: Vec<&str> = rows.iter().map(|r| r["parameter"].as_str()).collect();
    assert_eq!(
        rates,
        [
            "1", "1", "2", "2", "3", "3", "4", "4", "6", "6", "8", "8", "10", "10"
        ],
        "{stdout}"
    );
    assert!(
        rows.iter()
            .all(|r| r["integrator"] == "exp_rk4" && r["model"] != "rigid")
    );
    // A hub held fixed has no rate to sweep: the error points at the law.
    std::fs::write(&scene, spinup(r#"{ law = "fixed" }"#)).unwrap();
    let o = quasiflex(&[
        "stability",
        scene.to_str().unwrap(),
        "--sweep",
        "spin",
        "--out",
        dir.path().join("fixed").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("spinup.toml:") && err.contains("prescribed.theta") && err.contains("fixed"),
        "{err}"
    );
    assert!(files(&dir.path().join("fixed")).is_empty());
}

/// The files in `dir` (none if it does not exist).
fn files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir).map_or(Vec::new(), |d| {
        d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    })
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: StabilityArgs,
}

#[test]
fn sweeps_that_do_not_fit_the_scene_are_refused_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // No loads: nothing to scale; the error points into the file.
    let free = dir.path().join("free.toml");
    let text = slew(1.0, 0.01, 0.9);
    let text = &text[..text.find("[loads.torque]").unwrap()];
    std::fs::write(&free, text).unwrap();
    let o = quasiflex(&[
        "stability",
        free.to_str().unwrap(),
        "--sweep",
        "load",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("free.toml:") && err.contains("`--sweep load`") && err.contains("has none"),
        "{err}"
    );
    // An unknown sweep is clap's error, with the choices.
    let o = quasiflex(&[
        "stability",
        free.to_str().unwrap(),
        "--sweep",
        "speed",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("step, spin, modes, load"),
        "{err}"
    );
    // A mode sweep of a body with one variant: a registry holding only `planar_beam`.
    let beam: &'static dyn Body = quasiflex_bodies::REGISTRY.get("planar_beam").unwrap();
    let one = Registry::new(Box::leak(vec![beam].into_boxed_slice()));
    let cli = Cli::parse_from([
        "stability",
        free.to_str().unwrap(),
        "--sweep",
        "modes",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = format!(
        "{:#}",
        quasiflex::stability::run(&one, &cli.args).unwrap_err()
    );
    assert!(
        err.contains("free.toml:") && err.contains("has one (4 modes"),
        "{err}"
    );
    assert!(files(&out).is_empty(), "{:?}", files(&out));
}

#[test]
fn a_failed_or_interrupted_run_leaves_no_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(1.0, 0.01, 0.9)).unwrap();
    // A directory where the CSV goes: the run fails after computing, and renames nothing.
    let out = dir.path().join("blocked");
    std::fs::create_dir_all(out.join("stability.csv").join("x")).unwrap();
    let o = quasiflex(&[
        "stability",
        scene.to_str().unwrap(),
        "--sweep",
        "step",
        "--integrators",
        "exp_rk4",
        "--steps",
        "1e-2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("stability.csv"),
        "{err}"
    );
    assert_eq!(files(&out), ["stability.csv"], "staging left behind");

    // Killed while computing (the default grid of a mode sweep on the whole 6 s slew runs
    // for half a minute): nothing is written before every cell has run.
    let long = dir.path().join("slew6.toml");
    std::fs::write(&long, slew(6.0, 0.01, 0.9)).unwrap();
    let out = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_quasiflex"))
        .args([
            "stability",
            long.to_str().unwrap(),
            "--sweep",
            "modes",
            "--out",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once it has computed for a while (its own CPU time, not a wall-clock guess that a
    // slow or a fast machine gets wrong), or as soon as it has ended.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while cpu_seconds(child.id()).is_some_and(|s| s < 0.5)
        && child.try_wait().unwrap().is_none()
        && std::time::Instant::now() < deadline
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run finished before it was killed");
    assert!(files(&out).is_empty(), "{:?}", files(&out));
}

/// User plus system CPU time of process `pid`, s, from `/proc/<pid>/stat` (fields 14 and 15, in
/// clock ticks of 1/100 s on Linux); `None` once the process is gone.
fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces: count fields after its closing parenthesis.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
    Some((ticks(11)? + ticks(12)?) / 100.0)
}
