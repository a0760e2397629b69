//! `quasiflex plan` end to end: the choice on the shipped scenes, its verification against the
//! chart's reference, and the written scene that `quasiflex run` accepts.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn quasiflex(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quasiflex"))
        .args(args)
        .output()
        .expect("running quasiflex")
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

/// Plans `scene` and returns the written scene as TOML and the printed report; panics unless
/// the plan (and its verification, with `verify`) succeeded.
fn plan(scene: &str, tol: &str, on: &str, verify: bool) -> (toml::Table, String, PathBuf) {
    let dir = tempfile::tempdir().unwrap().keep();
    let out = dir.join("plan.toml");
    let mut args = vec![
        "plan",
        scene,
        "--tol",
        tol,
        "--on",
        on,
        "--out",
        out.to_str().unwrap(),
    ];
    if verify {
        args.push("--verify");
    }
    let o = quasiflex(&args);
    let report = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "plan {args:?} failed:\n{report}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    (text.parse().unwrap(), report, out)
}

fn get<'a>(t: &'a toml::Table, key: &str) -> &'a toml::Value {
    t.get(key).unwrap_or_else(|| panic!("no `{key}` in {t:#?}"))
}

/// The measured (tip, attitude) errors on the `verified` line.
fn verified(report: &str) -> (f64, f64) {
    let line = report
        .lines()
        .find(|l| l.starts_with("verified"))
        .unwrap_or_else(|| panic!("no verified line in\n{report}"));
    let after = |what: &str| -> f64 {
        let rest = &line[line.find(what).unwrap() + what.len()..];
        rest.split_whitespace().next().unwrap().parse().unwrap()
    };
    assert!(line.ends_with("within TOL"), "{line}");
    (after("tip error "), after("attitude error "))
}

/// The gentle planar slew: its attitude needs no elasticity at all (in mean axes the bending
/// moves θ by 2.5e-10 rad), its tip to 1 µm needs the 8-mode variant (4 modes leave 1.2e-6 m).
#[test]
fn slew_plans_the_smallest_model_each_tolerance_needs() {
    let slew = scene("slew.toml");
    for (tol, on) in [("1e-6", "attitude"), ("1e-3", "tip")] {
        let (t, report, _) = plan(&slew, tol, on, true);
        assert_eq!(get(&t, "model").as_str(), Some("rigid"), "{report}");
        let (tip, att) = verified(&report);
        match on {
            "attitude" => assert!(att <= 1e-6 && att > 1e-9, "{att}"),
            _ => assert!((tip - 2.52e-5).abs() < 1e-7, "rigid: the whole tip, {tip}"),
        }
    }
    let (t, report, out) = plan(&slew, "1e-6", "tip", true);
    assert_eq!(get(&t, "body").as_str(), Some("planar_beam_n8"), "{report}");
    assert_ne!(get(&t, "model").as_str(), Some("rigid"));
    let (tip, _) = verified(&report);
    assert!(tip <= 1e-6 && tip > 1e-7, "{tip}");
    // The written scene keeps the user's comments and runs.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# Written by `quasiflex plan"), "{text}");
    assert!(
        text.contains("# Rest-to-rest slew of the mass-centre beam"),
        "{text}"
    );
    let csv = out.with_extension("csv");
    let o = quasiflex(&["run", out.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The spin-up to 6 rad/s passes the first cantilever frequency (3.80 rad/s): the plan keeps
/// geometric stiffening, and with every rigid coordinate prescribed the perturbation model is
/// exact, so the model error is the truncation alone.
#[test]
fn spin_up_keeps_stiffening() {
    let (t, report, _) = plan(&scene("spinup_6.toml"), "1e-3", "tip", true);
    assert_eq!(get(&t, "stiffening").as_bool(), Some(true), "{report}");
    assert!(report.contains("Ω/ω1 = 1.580"), "{report}");
    let (tip, att) = verified(&report);
    assert!(tip <= 1e-3, "{tip}");
    assert_eq!(att, 0.0, "the hub angle is prescribed");
}

/// The spacecraft's 30° slew to 1 µm at the tip: 6 coordinates leave 7.9e-6 m, 12 leave
/// 2.4e-7 m; the perturbation model with 12 is cheaper than the full one (the chart: 21 ms
/// against 2.4 times that with RK4).
#[test]
fn spacecraft_slew_plans_the_perturbation_model_with_few_modes() {
    let (t, report, out) = plan(&scene("spacecraft_slew.toml"), "1e-6", "tip", false);
    assert_eq!(get(&t, "model").as_str(), Some("perturbation"), "{report}");
    assert_eq!(get(&t, "body").as_str(), Some("spacecraft_n2"), "{report}");
    let csv = out.with_extension("csv");
    let o = quasiflex(&["run", out.to_str().unwrap(), "--out", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The other choices of the planner's table (docs/guide/results.md): a loose tolerance or a rigid-body measure needs no
/// elastic model at all; the spacecraft's attitude to 1 µrad needs its fewest coordinates; the
/// spin-up's prescribed attitude its fewest modes (still stiffened).
#[test]
fn the_other_planned_choices() {
    let expect = |scene_name: &str, tol: &str, on: &str, body: &str, model: Option<&str>| {
        let (t, report, _) = plan(&scene(scene_name), tol, on, false);
        assert_eq!(get(&t, "body").as_str(), Some(body), "{report}");
        match model {
            Some(m) => assert_eq!(get(&t, "model").as_str(), Some(m), "{report}"),
            None => assert_ne!(get(&t, "model").as_str(), Some("rigid"), "{report}"),
        }
        t
    };
    expect(
        "slew.toml",
        "1e-3",
        "attitude",
        "planar_beam_n1",
        Some("rigid"),
    );
    expect(
        "spacecraft_slew.toml",
        "1e-3",
        "tip",
        "spacecraft_n1",
        Some("rigid"),
    );
    expect(
        "spacecraft_slew.toml",
        "1e-3",
        "attitude",
        "spacecraft_n1",
        Some("rigid"),
    );
    expect(
        "spacecraft_slew.toml",
        "1e-6",
        "attitude",
        "spacecraft_n1",
        None,
    );
    let t = expect("spinup_6.toml", "1e-3", "attitude", "spin_arm_n2", None);
    assert_eq!(get(&t, "stiffening").as_bool(), Some(true));
    // No candidate reaches 1 µm on the spin-up: 8 modes leave 6.4e-6 m against 16.
    let o = quasiflex(&[
        "plan",
        &scene("spinup_6.toml"),
        "--tol",
        "1e-6",
        "--on",
        "tip",
    ]);
    assert!(!o.status.success());
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(report.contains("8: tip 6.4e-6 m"), "{report}");
}

#[test]
fn plan_refuses_what_it_cannot_meet_or_read() {
    let slew = scene("slew.toml");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never.toml");
    let o = quasiflex(&[
        "plan",
        &slew,
        "--tol",
        "1e-12",
        "--on",
        "tip",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("no candidate's estimated error is within 1e-12"),
        "{err}"
    );
    assert!(!out.exists(), "no scene is written without a choice");
    for bad in ["0", "-1", "nan"] {
        let o = quasiflex(&["plan", &slew, &format!("--tol={bad}")]);
        assert!(!o.status.success());
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("--tol must be a positive number"),
            "{bad}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // A deformed start cannot be compared across mode counts.
    let deformed = dir.path().join("deformed.toml");
    let text = std::fs::read_to_string(&slew)
        .unwrap()
        .replace("omega = 0.0", "omega = 0.0\nq = [1e-4]");
    std::fs::write(&deformed, text).unwrap();
    let o = quasiflex(&["plan", deformed.to_str().unwrap(), "--tol", "1e-3"]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("must start undeformed"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
