//! Scene parsing, validation and locations.
use super::*;

const VALID: &str = r#"
body = "planar_beam"
duration = 10.0          # s
output_interval = 0.01   # s
model = "perturbation"
[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12
[initial]
r = [0.0, 0.0]
theta = 0.0
v = [0.0, 0.0]
omega = 0.0
q = [0.0, 0.0, 0.0, 0.0]
p = [0.0, 0.0, 0.0, 0.0]
[loads.torque]
kind = "bang_bang"
amplitude = 5.0
start = 0.0
duration = 4.0
"#;

const LOADS: &[&str] = &["torque", "push"];

#[test]
fn valid_scene_parses_and_validates() {
    let s = Scene::from_toml_str(VALID, "scenes/a.toml").unwrap();
    assert_eq!(s.model, ModelKind::Perturbation);
    assert_eq!(s.integrator.dopri5().unwrap().rtol, 1e-9);
    s.validate("scenes/a.toml", 4, LOADS).unwrap();
    let loads = s.load_set(LOADS);
    assert_eq!(loads.profiles[1], LoadProfile::zero());
    let t = s.output_times();
    assert_eq!((t.len(), t[0], *t.last().unwrap()), (1001, 0.0, 10.0));
    assert_eq!(s.validity, ValidityThresholds::default());
}

#[test]
fn rk4_scene_parses() {
    let src = VALID.replace(
        "method = \"dopri5\"\nrtol = 1e-9\natol = 1e-12",
        "method = \"rk4\"\nstep = 1e-3",
    );
    let s = Scene::from_toml_str(&src, "b.toml").unwrap();
    assert_eq!(s.integrator.rk4().unwrap().h, 1e-3);
}

fn parse_err(src: &str) -> SceneError {
    let e = Scene::from_toml_str(src, "bad.toml").unwrap_err();
    eprintln!("{e}");
    e
}

#[test]
fn unknown_key_is_named() {
    let e = parse_err(&VALID.replace("theta = 0.0", "theta = 0.0\ntheat = 1.0"));
    assert_eq!(e.key(), Some("initial.theat"));
    assert!(e.to_string().contains("bad.toml:13:1:"), "{e}");
    assert!(e.to_string().contains("did you mean `theta`?"), "{e}");
    let e = parse_err(&format!("stray = 1\n{VALID}"));
    assert_eq!(e.key(), Some("stray"));
    // After `[loads.torque]`, TOML puts a trailing key into that table.
    let e = parse_err(&format!("{VALID}\nstray = 1\n"));
    assert_eq!(e.key(), Some("loads.torque.stray"));
    let e = parse_err(&VALID.replace("start = 0.0", "start = 0.0\nwidth = 1.0"));
    assert!(e.key().unwrap().contains("loads.torque"), "{e}");
    assert!(e.to_string().contains("width"), "{e}");
}

#[test]
fn wrong_type_is_named() {
    let e = parse_err(&VALID.replace("duration = 10.0", "duration = \"ten\""));
    assert_eq!(e.key(), Some("duration"));
    assert!(e.to_string().contains("bad.toml:3:12:"), "{e}");
    let e = parse_err(&VALID.replace("omega = 0.0", "omega = [1.0]"));
    assert_eq!(e.key(), Some("initial.omega"));
    let e = parse_err(&VALID.replace("model = \"perturbation\"", "model = \"rigd\""));
    assert_eq!(e.key(), Some("model"));
    let e = parse_err(&VALID.replace("r = [0.0, 0.0]", "r = [0.0, 0.0, 1.0]"));
    assert_eq!(e.key(), Some("initial.r"));
}

#[test]
fn wrong_sizes_and_values_are_named() {
    let s = Scene::from_toml_str(VALID, "a.toml").unwrap();
    let e = s.validate("a.toml", 3, LOADS).unwrap_err();
    assert_eq!(e.key(), Some("initial.q"));
    assert!(e.to_string().contains("expected 3 values"), "{e}");
    let e = s.validate("a.toml", 4, &["push"]).unwrap_err();
    assert_eq!(e.key(), Some("loads.torque"));
    assert!(e.to_string().contains("push"), "{e}");
    let e = parse_err(&VALID.replace("output_interval = 0.01", "output_interval = -1.0"));
    assert_eq!(e.key(), Some("output_interval"));
    let e = parse_err(&VALID.replace("duration = 4.0", "duration = 4.0\nramp = 3.0"));
    assert_eq!(e.key(), Some("loads.torque.ramp"));
}

const PULSE: &str = r#"
body = "planar_beam"
duration = 8.0
output_interval = 0.01
model = "rigid"
[integrator]
method = "rk4"
step = 1e-3
[initial]
[loads.push]
kind = "sine_pulse"
amplitude = 0.9
period = 4.0
start = 0.5
"#;

#[test]
fn sine_pulse_scene_reaches_its_load() {
    let s = Scene::from_toml_str(PULSE, "p.toml").unwrap();
    s.validate("p.toml", 4, LOADS).unwrap();
    let loads = s.load_set(LOADS);
    assert_eq!(loads.profiles[0], LoadProfile::zero());
    assert_eq!(loads.breakpoints(), vec![0.5, 4.5]);
    let mut u = [0.0; 2];
    crate::Loads::eval_into(&loads, 1.5, &mut u);
    assert_eq!(u, [0.0, 0.9]);
}

#[test]
fn errors_found_after_parsing_point_into_the_file() {
    let s = Scene::from_toml_str(VALID, "a.toml").unwrap();
    let e = s.validate("a.toml", 2, LOADS).unwrap_err();
    let at = e.location().unwrap();
    // `q = [...]` is line 15 of VALID (which starts with a newline); the value at col 5.
    assert_eq!((at.line, at.col, at.width), (15, 5, 20));
    assert_eq!(at.source_line, "q = [0.0, 0.0, 0.0, 0.0]");
    let e = s.validate("a.toml", 4, &["torqe", "push"]).unwrap_err();
    let at = e.location().unwrap();
    assert_eq!((at.line, at.col), (17, 8), "{e}");
    assert!(e.to_string().contains("did you mean `torqe`?"), "{e}");
    let e = s.validate("a.toml", 4, &["push"]).unwrap_err();
    assert!(
        e.to_string()
            .ends_with("its only load is `push`\n   |\n17 | [loads.torque]\n   |        ^^^^^^"),
        "{e}"
    );
    // Without a source (deserialised directly) the error still names file and key.
    let bare: Scene = toml::from_str(VALID).unwrap();
    let e = bare.validate("a.toml", 2, LOADS).unwrap_err();
    assert!(e.location().is_none());
    assert!(
        e.to_string()
            .starts_with("a.toml: `initial.q`: expected 2 values"),
        "{e}"
    );
    // Where a value was written is not part of the scene.
    let spaced = Scene::from_toml_str(&VALID.replace("\n[initial]", "\n\n[initial]"), "b").unwrap();
    assert_eq!(spaced, s);
    assert_eq!(bare, s);
}

#[test]
fn callers_locate_their_own_errors() {
    let s = Scene::from_toml_str(VALID, "a.toml").unwrap();
    let e = s.error_at("a.toml", "body", "unknown body `planar_beam`");
    let at = e.location().unwrap();
    assert_eq!((at.line, at.col, at.width), (2, 8, 13), "{e}");
    // A defaulted key is reported at its table.
    let e = s.error_at("a.toml", "validity.rotation", "too large");
    assert!(e.location().is_none(), "no [validity] table in VALID: {e}");
    let e = s.error_at("a.toml", "initial.q[9]", "x");
    assert_eq!(e.location().unwrap().line, 15);
}

#[test]
fn typos_are_one_edit_away() {
    assert_eq!(edit_distance("theat", "theta"), 1);
    assert_eq!(edit_distance("rk45", "rk4"), 1);
    assert_eq!(edit_distance("", "abc"), 3);
    assert_eq!(did_you_mean("Torque", &["push", "torque"]), Some("torque"));
    assert_eq!(did_you_mean("delay", &["amplitude", "start"]), None);
    assert_eq!(num(-1e-13), "-1e-13");
    assert_eq!(num(0.005), "0.005");
}

const SPATIAL: &str = r#"
body = "spatial_hub"
duration = 10.0
output_interval = 0.01
model = "full"
[integrator]
method = "dopri5"
rtol = 1e-9
atol = 1e-12
[initial]
r = [1.0, 2.0, 3.0]
v = [0.1, 0.0, 0.0]
omega = [0.01, 0.3, 0.02]
attitude = { axis = [0.0, 0.0, 2.0], angle = 0.5 }
q = [0.001, 0.0, 0.0, 0.0]
"#;

/// A body of either kind with four modes and [`LOADS`], for the motion checks (no spatial
/// body is generated yet).
fn fake_body(motion: crate::MotionKind) -> crate::BodyInfo {
    let spatial = motion == crate::MotionKind::Spatial;
    crate::BodyInfo {
        name: "fake",
        base: "fake",
        declared: "Fake",
        source: "fake.body",
        motion,
        n_modes: 4,
        rigid_coordinates: if spatial { 7 } else { 3 },
        rigid_velocities: if spatial { 6 } else { 3 },
        coordinates: &[],
        velocities: &[],
        loads: LOADS,
        length: 1.0,
        stations: &[],
        mode_shapes: &[],
        tip_modes: &[],
        mode_slopes: &[],
        first_frequency: 1.0,
        stiffening: false,
    }
}

#[test]
fn spatial_block_parses_and_maps_to_the_spatial_layout() {
    use crate::MotionKind::{Planar, Spatial};
    let s = Scene::from_toml_str(SPATIAL, "s.toml").unwrap();
    s.validate_body("s.toml", &fake_body(Spatial)).unwrap();
    let i = &s.initial;
    assert!(i.is_spatial());
    assert_eq!(i.omega_body.as_deref(), Some(&[0.01, 0.3, 0.02][..]));
    let (y, x) = spatial_initial(i, 4, &s.initial_q(4), &s.initial_p(4));
    let (c, sn) = (0.25f64.cos(), 0.25f64.sin());
    assert_eq!(
        y,
        vec![1.0, 2.0, 3.0, c, 0.0, 0.0, sn, 0.001, 0.0, 0.0, 0.0]
    );
    assert_eq!(x, vec![0.1, 0.0, 0.0, 0.01, 0.3, 0.02, 0.0, 0.0, 0.0, 0.0]);
    // A quaternion within the tolerance of unit norm is normalised; omitted keys are zero and
    // the identity.
    let src = SPATIAL
        .replace(
            "attitude = { axis = [0.0, 0.0, 2.0], angle = 0.5 }",
            "quaternion = [0.6, 0.0, 0.8000004, 0.0]",
        )
        .replace("r = [1.0, 2.0, 3.0]\n", "");
    let s = Scene::from_toml_str(&src, "s.toml").unwrap();
    let (y, _) = spatial_initial(&s.initial, 4, &s.initial_q(4), &[]);
    let n = y[3..7].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((n - 1.0).abs() < 2.0 * f64::EPSILON, "{n}");
    assert!((y[5] / y[3] - 0.8000004 / 0.6).abs() < 1e-15);
    assert_eq!(&y[..3], &[0.0; 3]);
    let empty = Scene::from_toml_str(&SPATIAL[..SPATIAL.find("r = [").unwrap()], "e.toml").unwrap();
    let (y, x) = spatial_initial(&empty.initial, 2, &[], &[]);
    assert_eq!(y, vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(x, vec![0.0; 8]);
    // An empty block fits either kind.
    empty.validate_body("e.toml", &fake_body(Spatial)).unwrap();
    empty.validate_body("e.toml", &fake_body(Planar)).unwrap();
}

#[test]
fn a_block_of_the_other_kind_is_refused_at_its_value() {
    use crate::MotionKind::{Planar, Spatial};
    let s = Scene::from_toml_str(SPATIAL, "s.toml").unwrap();
    let e = s.validate_body("s.toml", &fake_body(Planar)).unwrap_err();
    eprintln!("{e}");
    assert_eq!(e.key(), Some("initial.attitude"));
    assert_eq!(e.location().map(|l| (l.line, l.col)), Some((14, 12)), "{e}");
    assert!(e.to_string().contains("`spatial_hub` is planar"), "{e}");
    let no_attitude = SPATIAL.replace("attitude = { axis = [0.0, 0.0, 2.0], angle = 0.5 }\n", "");
    let s = Scene::from_toml_str(&no_attitude, "s.toml").unwrap();
    let e = s.validate_body("s.toml", &fake_body(Planar)).unwrap_err();
    assert_eq!(e.key(), Some("initial.omega"));
    assert!(e.to_string().contains("omega = 1.0"), "{e}");
    let only_r = no_attitude.replace("omega = [0.01, 0.3, 0.02]\n", "");
    let s = Scene::from_toml_str(&only_r, "s.toml").unwrap();
    let e = s.validate_body("s.toml", &fake_body(Planar)).unwrap_err();
    assert_eq!(e.key(), Some("initial.r"));
    assert!(
        e.to_string()
            .contains("expected 2 values `[x, y]` (the body `spatial_hub` is planar), got 3"),
        "{e}"
    );
    s.validate_body("s.toml", &fake_body(Spatial)).unwrap();

    // The planar scene on a spatial body: `theta` first, then a scalar `omega`, then `r`.
    let p = Scene::from_toml_str(VALID, "a.toml").unwrap();
    p.validate_body("a.toml", &fake_body(Planar)).unwrap();
    let e = p.validate_body("a.toml", &fake_body(Spatial)).unwrap_err();
    eprintln!("{e}");
    assert_eq!(e.key(), Some("initial.theta"));
    assert_eq!(e.location().map(|l| (l.line, l.col)), Some((12, 9)), "{e}");
    assert!(
        e.to_string().contains("quaternion = [e0, e1, e2, e3]"),
        "{e}"
    );
    let p = Scene::from_toml_str(&VALID.replace("theta = 0.0\n", ""), "a.toml").unwrap();
    let e = p.validate_body("a.toml", &fake_body(Spatial)).unwrap_err();
    assert_eq!(e.key(), Some("initial.omega"));
    assert!(e.to_string().contains("not a number"), "{e}");
    let p = Scene::from_toml_str(
        &VALID
            .replace("theta = 0.0\n", "")
            .replace("omega = 0.0\n", ""),
        "a.toml",
    )
    .unwrap();
    let e = p.validate_body("a.toml", &fake_body(Spatial)).unwrap_err();
    assert_eq!(e.key(), Some("initial.r"));
    assert_eq!(e.location().map(|l| l.line), Some(11), "{e}");
    // The body's sizes are checked too.
    let mut four = fake_body(Spatial);
    four.n_modes = 3;
    let s = Scene::from_toml_str(SPATIAL, "s.toml").unwrap();
    assert_eq!(
        s.validate_body("s.toml", &four).unwrap_err().key(),
        Some("initial.q")
    );
}

#[test]
fn motion_checks_without_a_source_go_by_the_values() {
    use crate::MotionKind::{Planar, Spatial};
    let bare: Scene = toml::from_str(SPATIAL).unwrap();
    bare.validate_motion("s.toml", Spatial).unwrap();
    let e = bare.validate_motion("s.toml", Planar).unwrap_err();
    assert!(
        e.location().is_none() && e.key() == Some("initial.attitude"),
        "{e}"
    );
    let bare: Scene = toml::from_str(VALID).unwrap();
    bare.validate_motion("a.toml", Planar).unwrap();
    // All zeros: nothing says planar but the two-component vectors, which are zero.
    bare.validate_motion("a.toml", Spatial).unwrap();
    let mut moving = bare.clone();
    moving.initial.omega = 1.0;
    assert_eq!(
        moving.validate_motion("a.toml", Spatial).unwrap_err().key(),
        Some("initial.omega")
    );
}

#[test]
fn initial_blocks_round_trip_through_toml() {
    for src in [VALID, SPATIAL] {
        let s = Scene::from_toml_str(src, "a.toml").unwrap();
        let text = toml::to_string(&s.initial).unwrap();
        let back: Initial = toml::from_str(&text).unwrap();
        assert_eq!(back, s.initial, "{text}");
    }
    // `omega` takes an integer as a number, as before.
    let s = Scene::from_toml_str(&VALID.replace("omega = 0.0", "omega = 2"), "a.toml").unwrap();
    assert_eq!((s.initial.omega, s.initial.omega_body.clone()), (2.0, None));
}

#[test]
fn a_quaternion_built_in_code_is_normalised_whatever_its_norm() {
    let i = Initial {
        quaternion: Some(vec![0.0, 0.0, 0.0, 2.0]),
        ..Initial::default()
    };
    assert_eq!(i.unit_quaternion(), [0.0, 0.0, 0.0, 1.0]);
    let zero = Initial {
        quaternion: Some(vec![0.0; 4]),
        ..Initial::default()
    };
    assert_eq!(zero.unit_quaternion(), crate::attitude::IDENTITY);
    let turn = Initial {
        attitude: Some(AxisAngle {
            axis: vec![1.0, 0.0, 0.0],
            angle: std::f64::consts::PI,
        }),
        ..Initial::default()
    };
    let e = turn.unit_quaternion();
    assert!(e[0].abs() < 1e-16 && (e[1] - 1.0).abs() < 1e-16, "{e:?}");
}
