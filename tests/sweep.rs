//! `quasiflex sweep` as it runs on a cluster: separate processes, each a shard, merged into the
//! bytes of the unsharded run; 1 and 2 threads give the same bytes; a sweep killed (SIGKILL)
//! or interrupted (SIGINT) half-way leaves no file under its name and resumes to the bytes of
//! the uninterrupted one; bad `--vary` arguments are located errors before any case runs. The
//! rows carry real figures: the rest-to-rest slew's final angle, and RK4's failures exactly
//! where h·ω_max passes 2√2.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// `scenes/slew.toml` lasting `duration` s (at rest, a bang-bang torque of `torque` N m over
/// 4 s: the rigid slew ends at rest at θ = torque · 2² / (2 · 1.8 kg m²) = torque / 0.9 rad).
fn slew(duration: f64, torque: f64) -> String {
    format!(
        r#"# a rest-to-rest slew
body = "planar_beam"
duration = {duration:?}
output_interval = 0.01
model = "perturbation"

[integrator]
method = "exp_rk4"
step = 5e-3

[initial]
theta = 0.0
omega = 0.0

[loads.torque]
kind = "bang_bang"
amplitude = {torque:?}
duration = 4.0
"#
    )
}

/// The grid of the sharding and thread tests: 6 torques × 3 mode counts × 2 integrators.
const GRID: [&str; 6] = [
    "--vary",
    "torque.amplitude=0.45..1.8:6",
    "--vary",
    "modes=2,4,8",
    "--vary",
    "integrator.method=exp_rk4,rk4",
];

fn quasiflex(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quasiflex"));
    c.args(args);
    c
}

fn output(args: &[&str]) -> Output {
    quasiflex(args).output().expect("running quasiflex")
}

fn ok(args: &[&str]) -> String {
    let out = output(args);
    assert!(
        out.status.success(),
        "quasiflex {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stderr).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `sweep SCENE GRID... --out OUT` and any further arguments.
fn sweep_args<'a>(
    scene: &'a Path,
    grid: &[&'a str],
    out: &'a Path,
    more: &[&'a str],
) -> Vec<&'a str> {
    let mut a = vec!["sweep", s(scene)];
    a.extend_from_slice(grid);
    a.extend_from_slice(&["--out", s(out)]);
    a.extend_from_slice(more);
    a
}

/// The CSV's rows as maps from column name to value.
fn rows(bytes: &[u8]) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_reader(bytes);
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

/// The free-free beam's k-th non-zero root of cos x cosh x = 1 (bisection about (k + ½)π).
fn free_free_root(k: usize) -> f64 {
    let f = |x: f64| x.cos() * x.cosh() - 1.0;
    let c = (k as f64 + 0.5) * std::f64::consts::PI;
    let (mut a, mut b) = (c - 0.3, c + 0.3);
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
fn four_shard_processes_merge_into_the_unsharded_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(6.0, 0.9)).unwrap();
    let whole = dir.path().join("whole.csv");
    ok(&sweep_args(&scene, &GRID, &whole, &["--jobs", "2"]));
    let bytes = std::fs::read(&whole).unwrap();
    let rows = rows(&bytes);
    assert_eq!(rows.len(), 36);

    // planar_beam.body: L = 2 m, ρA = 2.7 kg/m, EI = 700 N m²; its n-mode variant's stiffest
    // mode is the n-th free-free one, ω_n = (β_n L)² √(EI / (ρA L⁴)). RK4 at h = 5 ms is stable
    // while h ω_max < 2√2: with 2 modes (ω = 248 rad/s), not with 4 (805) or 8.
    let scale = (700.0f64 / (2.7 * 2.0f64.powi(4))).sqrt();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["case"], i.to_string());
        // The last --vary varies fastest.
        let torque = 0.45 + 0.27 * (i / 6) as f64;
        let modes = [2, 4, 8][(i / 2) % 3];
        let method = ["exp_rk4", "rk4"][i % 2];
        let a: f64 = r["loads.torque.amplitude"].parse().unwrap();
        assert!((a - torque).abs() < 1e-12, "{r:?}");
        assert_eq!(r["modes"], modes.to_string());
        assert_eq!(r["integrator.method"], method);
        let hw = 5e-3 * free_free_root(modes).powi(2) * scale;
        if method == "rk4" && hw > 2.0 * 2.0f64.sqrt() {
            assert_eq!(r["status"], "failed", "h·ω_max = {hw}: {r:?}");
            let t: f64 = r["failed_at"].parse().unwrap();
            assert!(t > 0.0 && t < 6.0, "{r:?}");
            assert!(r["reason"].contains("non-finite"), "{r:?}");
            assert_eq!(r["steps"], "");
        } else {
            assert_eq!(r["status"], "ok", "h·ω_max = {hw}: {r:?}");
            assert_eq!(r["t_end"], "6");
            // The perturbation model's rigid slew: rest to rest at torque / 0.9 rad.
            let theta: f64 = r["final_theta"].parse().unwrap();
            assert!((theta - torque / 0.9).abs() < 1e-9, "{r:?}");
            let steps: usize = r["steps"].parse().unwrap();
            assert_eq!(steps, 1200);
            let tip: f64 = r["max_tip"].parse().unwrap();
            assert!(tip > 0.0 && tip < 1e-4, "{r:?}");
            // Loaded: the energy changes by the work, there is no drift to report; rest to
            // rest, the work is zero.
            let de: f64 = r["energy_change"].parse().unwrap();
            assert!(de.abs() < 1e-12, "{r:?}");
            assert_eq!(r["energy_drift"], "");
        }
    }

    // Four processes at once, as a job array runs them.
    let shards: Vec<PathBuf> = (0..4)
        .map(|k| dir.path().join(format!("shard{k}.csv")))
        .collect();
    let specs: Vec<String> = (0..4).map(|k| format!("{k}/4")).collect();
    let children: Vec<Child> = (0..4)
        .map(|k| {
            quasiflex(&sweep_args(
                &scene,
                &GRID,
                &shards[k],
                &["--shard", &specs[k], "--jobs", "1"],
            ))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for c in children {
        let out = c.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for (k, sh) in shards.iter().enumerate() {
        let text = std::fs::read_to_string(sh).unwrap();
        assert!(text.starts_with(&format!("# quasiflex sweep shard {k}/4 of 36 cases, grid ")));
        // Round-robin: 9 cases each, those with index % 4 == k.
        assert_eq!(text.lines().count(), 2 + 9);
    }
    let merged = dir.path().join("merged.csv");
    let mut args = vec!["sweep", "--merge", s(&merged)];
    args.extend(shards.iter().rev().map(|p| s(p)));
    ok(&args);
    assert_eq!(std::fs::read(&merged).unwrap(), bytes, "merged ≠ unsharded");

    // Incomplete, repeated and foreign shards are refused, and nothing is written.
    let refused = |shards: &[&Path], what: &str| {
        let out_file = dir.path().join("refused.csv");
        let mut args = vec!["sweep", "--merge", s(&out_file)];
        args.extend(shards.iter().map(|p| s(p)));
        let out = output(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(what), "{what}: {err}");
        assert!(!out_file.exists());
    };
    refused(&[&shards[0], &shards[1], &shards[3]], "2/4 missing");
    refused(
        &[&shards[0], &shards[1], &shards[1], &shards[2]],
        "are both shard 1/4",
    );
    refused(&[&whole], "not a shard file");
    let other = dir.path().join("other.csv");
    let mut grid = GRID;
    grid[1] = "torque.amplitude=0.45..1.8:7";
    ok(&sweep_args(&scene, &grid, &other, &["--shard", "3/4"]));
    refused(
        &[&shards[0], &shards[1], &shards[2], &other],
        "is not of the same sweep",
    );
    // A shard cut short (rows lost) is incomplete.
    let cut = dir.path().join("cut.csv");
    let text = std::fs::read_to_string(&shards[2]).unwrap();
    let keep: Vec<&str> = text.split_inclusive('\n').take(6).collect();
    std::fs::write(&cut, keep.concat()).unwrap();
    refused(&[&shards[0], &shards[1], &cut, &shards[3]], "5 missing");
}

#[test]
fn one_and_two_threads_write_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(6.0, 0.9)).unwrap();
    let one = dir.path().join("one.csv");
    let two = dir.path().join("two.csv");
    let env = dir.path().join("env.csv");
    ok(&sweep_args(&scene, &GRID, &one, &["--jobs", "1"]));
    ok(&sweep_args(&scene, &GRID, &two, &["--jobs", "2"]));
    let out = quasiflex(&sweep_args(&scene, &GRID, &env, &[]))
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("on 1 thread"));
    let bytes = std::fs::read(&one).unwrap();
    assert_eq!(rows(&bytes).len(), 36);
    assert_eq!(std::fs::read(&two).unwrap(), bytes);
    assert_eq!(std::fs::read(&env).unwrap(), bytes);
}

/// A grid slow enough to stop half-way on one thread: 40 slews of 60 s at 8 modes.
const SLOW: [&str; 4] = [
    "--vary",
    "torque.amplitude=0.5..2.0:40",
    "--vary",
    "modes=8",
];

/// Starts the slow sweep into `out` on one thread (with `more` arguments) and waits until its
/// journal holds more than `rows` rows.
fn start_and_wait(scene: &Path, out: &Path, rows: usize, more: &[&str]) -> Child {
    let mut args = vec!["--jobs", "1"];
    args.extend_from_slice(more);
    let mut child = quasiflex(&sweep_args(scene, &SLOW, out, &args))
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let journal = PathBuf::from(format!("{}.partial", out.display()));
    loop {
        let lines =
            std::fs::read(&journal).map_or(0, |b| b.iter().filter(|c| **c == b'\n').count());
        if lines > rows {
            return child;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it could be stopped"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// The journal's rows after its header line.
fn journal_rows(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(format!("{}.partial", out.display())).unwrap();
    let mut lines = text.split_inclusive('\n');
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("# quasiflex sweep journal, grid ")
    );
    lines.map(String::from).collect()
}

/// Resumes the slow sweep into `out` (on two threads, where it was stopped on one): it runs
/// only what the journal lacks and writes `reference`'s bytes; the journal is gone afterwards.
fn resume(scene: &Path, out: &Path, journalled: usize, reference: &[u8]) {
    let err = ok(&sweep_args(scene, &SLOW, out, &["--resume", "--jobs", "2"]));
    assert!(
        err.contains(&format!("resuming: {journalled} of 40 cases")),
        "{err}"
    );
    assert!(
        err.contains(&format!("{} run now", 40 - journalled)),
        "{err}"
    );
    assert_eq!(
        std::fs::read(out).unwrap(),
        reference,
        "resumed ≠ uninterrupted"
    );
    assert!(!Path::new(&format!("{}.partial", out.display())).exists());
}

/// The names in `dir` other than the scene.
fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "slew.toml" && n != "reference.csv")
        .collect();
    v.sort();
    v
}

#[test]
fn killed_and_interrupted_sweeps_resume_to_the_uninterrupted_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    std::fs::write(&scene, slew(60.0, 0.9)).unwrap();
    let reference = dir.path().join("reference.csv");
    ok(&sweep_args(&scene, &SLOW, &reference, &["--jobs", "2"]));
    let reference = std::fs::read(&reference).unwrap();
    let ref_text = String::from_utf8(reference.clone()).unwrap();
    let ref_lines: Vec<&str> = ref_text.split_inclusive('\n').skip(1).collect();
    assert_eq!(ref_lines.len(), 40);

    // SIGKILL: whatever the journal holds is whole rows of the uninterrupted run.
    let out = dir.path().join("sweep.csv");
    let mut child = start_and_wait(&scene, &out, 3, &[]);
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(files_in(dir.path()), ["sweep.csv.partial"]);
    let journalled = journal_rows(&out);
    assert!((3..40).contains(&journalled.len()), "{}", journalled.len());
    for l in &journalled {
        assert!(ref_lines.contains(&l.as_str()), "{l}");
    }
    // A torn last line, as a kill during a write leaves: half the next row, no line break.
    let next = ref_lines[journalled.len()];
    let mut f = std::fs::OpenOptions::new()
        .append(true)
        .open(format!("{}.partial", out.display()))
        .unwrap();
    std::io::Write::write_all(&mut f, &next.as_bytes()[..next.len() / 2]).unwrap();
    drop(f);
    // Without --resume the journal is not overwritten.
    let refused = output(&sweep_args(&scene, &SLOW, &out, &[]));
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    // A resumed run cuts the torn line off before it appends: killed again, its journal is
    // still whole rows of the uninterrupted run.
    let mut child = start_and_wait(&scene, &out, journalled.len() + 2, &["--resume"]);
    child.kill().unwrap();
    child.wait().unwrap();
    let journalled = journal_rows(&out);
    assert!(journalled.len() < 40, "{}", journalled.len());
    for l in &journalled {
        assert!(ref_lines.contains(&l.as_str()), "{l}");
    }
    resume(&scene, &out, journalled.len(), &reference);

    // SIGINT (Ctrl-C) and SIGTERM (a scheduler's stop): a clean stop with status 130, the
    // journal and nothing under the final name.
    for (signal, name) in [("-INT", "interrupted"), ("-TERM", "terminated")] {
        let out = dir.path().join(format!("{name}.csv"));
        let child = start_and_wait(&scene, &out, 3, &[]);
        let status = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let stopped = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&stopped.stderr);
        assert_eq!(stopped.status.code(), Some(130), "{signal}: {err}");
        assert!(err.contains("interrupted: "), "{err}");
        let left: Vec<String> = files_in(dir.path())
            .into_iter()
            .filter(|f| f.starts_with(name))
            .collect();
        assert_eq!(left, [format!("{name}.csv.partial")]);
        let journalled = journal_rows(&out);
        assert!((3..40).contains(&journalled.len()), "{}", journalled.len());
        assert!(
            err.contains(&format!("{} of 40 cases", journalled.len())),
            "{err}"
        );
        resume(&scene, &out, journalled.len(), &reference);
    }
    // A journal of another grid is not resumed.
    let out = dir.path().join("foreign.csv");
    let mut child = start_and_wait(&scene, &out, 1, &[]);
    child.kill().unwrap();
    child.wait().unwrap();
    let other = output(&sweep_args(
        &scene,
        &[
            "--vary",
            "torque.amplitude=0.5..2.0:41",
            "--vary",
            "modes=8",
        ],
        &out,
        &["--resume"],
    ));
    let err = String::from_utf8_lossy(&other.stderr);
    assert!(
        !other.status.success() && err.contains("is the journal of another sweep"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_vary_arguments_are_located_errors_before_any_case_runs() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("slew.toml");
    let text = slew(6.0, 0.9);
    std::fs::write(&scene, &text).unwrap();
    let line_of = |key: &str| 1 + text.lines().position(|l| l.starts_with(key)).unwrap();
    let out = dir.path().join("out.csv");
    let refused = |vary: &str, wants: &[&str]| {
        let out_run = output(&["sweep", s(&scene), "--vary", vary, "--out", s(&out)]);
        let err = String::from_utf8_lossy(&out_run.stderr).into_owned();
        assert!(!out_run.status.success(), "{vary}: {err}");
        assert!(err.contains(s(&scene)), "{vary}: names the scene: {err}");
        for w in wants {
            assert!(err.contains(w), "{vary}: `{w}` in {err}");
        }
        // Refused before any case ran: no journal, no output.
        assert_eq!(files_in(dir.path()), Vec::<String>::new(), "{vary}");
    };
    refused(
        "torqe.amplitude=1,2",
        &[
            "--vary torqe.amplitude=1,2",
            "unknown key `torqe.amplitude`",
            "did you mean `torque.amplitude`",
        ],
    );
    refused(
        "torque.amplitude=0.5..x:3",
        &["column 23", "`x` is not a finite number"],
    );
    refused("torque.amplitude=1..2", &["without a count"]);
    refused("duration", &["--vary duration", "expected KEY=a..b:N"]);
    // A value of the wrong type, at the key in the file, naming the argument; the first value
    // is good, so no case may run before the second is checked.
    let at = format!("slew.toml:{}:13", line_of("amplitude"));
    refused(
        "torque.amplitude=1,abc",
        &[
            &at,
            "invalid type: string \"abc\", expected a number",
            "--vary torque.amplitude=1,abc",
        ],
    );
    let at = format!("slew.toml:{}:1", line_of("[loads.torque]"));
    refused(
        "loads.torque.amplitde=1",
        &[&at, "unknown key `amplitde`", "did you mean `amplitude`"],
    );
    let at = format!("slew.toml:{}:8", line_of("body"));
    refused(
        "modes=2,3",
        &[&at, "no 3-mode variant", "it has 1, 2, 4, 8, 16"],
    );
    refused("modes=2.5", &["a mode count is a whole number"]);
    refused(
        "initial.theta.x=1",
        &["`initial.theta` is a float, not a table"],
    );
    // Values that interact: a duration under the output interval, at `output_interval`.
    let at = format!("slew.toml:{}:", line_of("output_interval"));
    refused(
        "duration=6,0.001",
        &[&at, "longer than the run", "case 1: duration = 0.001"],
    );
    // Two loads with an amplitude: the short form must name one.
    std::fs::write(
        &scene,
        format!("{text}\n[loads.push]\nkind = \"sine_pulse\"\namplitude = 0.0\nperiod = 2.0\n"),
    )
    .unwrap();
    refused(
        "amplitude=1",
        &[
            "`amplitude` is ambiguous",
            "`loads.push.amplitude`, `loads.torque.amplitude`",
        ],
    );
}

#[test]
fn a_spatial_sweep_reports_the_attitude_and_the_free_drift() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/torque_free.toml");
    let out = dir.path().join("spin.csv");
    let grid = [
        "--vary",
        "initial.omega=[0.01,0.3,0.02],[0.0,0.0,0.3]",
        "--vary",
        "duration=20",
    ];
    ok(&sweep_args(&scene, &grid, &out, &[]));
    let rows = rows(&std::fs::read(&out).unwrap());
    assert_eq!(rows.len(), 2);
    let e = |r: &BTreeMap<String, String>| -> [f64; 4] {
        std::array::from_fn(|k| r[&format!("final_e{k}")].parse().unwrap())
    };
    for r in &rows {
        assert_eq!(r["status"], "ok", "{r:?}");
        assert_eq!(r["t_end"], "20");
        // Torque-free: the energy is an invariant, and its drift is reported.
        let drift: f64 = r["energy_drift"].parse().unwrap();
        assert!(drift < 1e-12, "{r:?}");
        let norm: f64 = e(r).iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() < 1e-12, "{r:?}");
    }
    // A spin of 0.3 rad/s about the body z axis for 20 s: e = (cos 3, 0, 0, sin 3).
    assert_eq!(rows[1]["initial.omega"], "[0.0, 0.0, 0.3]");
    let [e0, e1, e2, e3] = e(&rows[1]);
    assert!((e0 - 3f64.cos()).abs() < 1e-10 && (e3 - 3f64.sin()).abs() < 1e-10);
    assert!(e1.abs() < 1e-12 && e2.abs() < 1e-12, "{:?}", rows[1]);
}
