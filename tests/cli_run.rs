//! `quasiflex run` end to end: the shipped slew scene writes a complete CSV; a bad scene fails
//! with the offending key named and leaves no CSV behind.
use std::path::Path;
use std::process::Command;

fn quasiflex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_quasiflex"))
}

fn scene(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
        .display()
        .to_string()
}

#[test]
fn slew_scene_writes_a_complete_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("slew.csv");
    let run = quasiflex()
        .args(["run", &scene("slew.toml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(
        stdout.contains("steps =") && stdout.contains("max|tip|"),
        "{stdout}"
    );

    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..4], ["t", "Rx", "Ry", "theta"]);
    for col in [
        "q_3",
        "omega",
        "p_0",
        "tip_deflection",
        "energy",
        "energy_drift",
    ] {
        assert!(header.contains(&col), "{header:?}");
    }
    assert_eq!(*header.last().unwrap(), "angular_momentum_drift");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 6 s at 0.01 s, both ends included.
    assert_eq!(rows.len(), 601);
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert!(r.iter().all(|v| v.is_finite()), "{r:?}");
    }
    let last = rows.last().unwrap();
    assert_eq!(last[0], 6.0);
    // Rest to rest through ~1 rad.
    assert!((last[3] - 1.0).abs() < 1e-3, "theta = {}", last[3]);
    assert!(last[10].abs() < 1e-6, "omega = {}", last[10]);
    // No temporary file left beside the output.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn unknown_key_is_named_and_no_csv_is_left() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scene("slew.toml"))
        .unwrap()
        .replace("omega = 0.0", "omega = 0.0\nomgea = 1.0");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let out = dir.path().join("bad.csv");
    let run = quasiflex()
        .arg("run")
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(stderr.contains("initial.omgea"), "{stderr}");
    assert!(stderr.contains("bad.toml"), "{stderr}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only the scene"
    );
}

#[test]
fn numerical_failure_reports_time_and_leaves_no_csv() {
    // RK4 at 0.01 s on the end-origin beam, whose stiffest polynomial mode is far beyond the
    // stability limit: the state blows up.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scene("spin.toml"))
        .unwrap()
        .replace("\"planar_beam\"", "\"planar_beam_end\"")
        .replace(
            "method = \"dopri5\"\nrtol = 1e-10\natol = 1e-13",
            "method = \"rk4\"\nstep = 0.01",
        );
    assert!(text.contains("rk4"));
    let bad = dir.path().join("blowup.toml");
    std::fs::write(&bad, text).unwrap();
    let run = quasiflex().arg("run").arg(&bad).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(stderr.contains("at t = "), "{stderr}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "{stderr}"
    );
}

#[test]
fn unknown_body_and_wrong_mode_count_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(scene("spin.toml")).unwrap();
    for (edit, key) in [
        (src.replace("\"planar_beam\"", "\"planar_bean\""), "`body`"),
        (
            src.replace("q = [0.005, 0.0, 0.0, 0.0]", "q = [0.005]"),
            "initial.q",
        ),
    ] {
        let bad = dir.path().join("s.toml");
        std::fs::write(&bad, edit).unwrap();
        let run = quasiflex().arg("run").arg(&bad).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success() && stderr.contains(key), "{stderr}");
    }
}

/// A DSL error reaches the user as `file:line:col: error: …` with an excerpt, and a non-zero
/// exit, from every command that reads a body.
#[test]
fn body_errors_name_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.body");
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/bodies/planar_beam.body"
    ))
    .unwrap()
    .replace("free_free_beam(modes = 4)", "free_beam(modes = 4)");
    std::fs::write(&bad, &src).unwrap();
    let (line, col) = src
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("free_beam(").map(|c| (i + 1, c + 1)))
        .unwrap();
    for cmd in ["expand", "check"] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_quasiflex"))
            .arg(cmd)
            .arg(&bad)
            .output()
            .unwrap();
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        let want = format!(
            "{}:{line}:{col}: error: unknown family `free_beam`",
            bad.display()
        );
        assert!(err.starts_with(&want), "{cmd}: {err}");
        assert!(err.contains("^^^^^^^^^"), "{cmd}: excerpt missing: {err}");
    }
}

/// Under loads the summary reports the loads' work and impulse, not a drift; free motion
/// reports its drift (relative), which for the full model at rtol 1e-10 is small.
#[test]
fn summary_names_work_and_impulse_under_loads_and_drift_in_free_motion() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str| {
        let out = quasiflex()
            .args(["run", &scene(name), "--out"])
            .arg(dir.path().join("x.csv"))
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let slew = run("slew.toml");
    assert!(slew.contains("work of the loads max|E - E0| = "), "{slew}");
    assert!(!slew.contains("drift"), "{slew}");
    let spin = run("spin.toml");
    let drift = spin
        .split("free motion, max drift E/P/H = ")
        .nth(1)
        .unwrap_or_else(|| panic!("{spin}"));
    let e: f64 = drift.split('/').next().unwrap().parse().unwrap();
    assert!(e > 0.0 && e < 1e-7, "energy drift {e}: {spin}");
}

/// `check` compares the planar equations (17)–(23); a spatial body is refused, with where its
/// own witness runs, and no panic.
#[test]
fn check_refuses_a_spatial_body_and_names_its_witness() {
    let out = quasiflex()
        .arg("check")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/bodies/spacecraft.body"
        ))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("`Spacecraft` is spatial") && err.contains("--test spatial_full"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
