//! The corpus of wrong scene files (`tests/bad/scenes/` at the workspace root, checked against a
//! fictitious planar body, and `tests/bad/spatial_scenes/`, against a fictitious spatial one):
//! each holds one mistake and must be refused with a message that names the file, `line:col`,
//! what is wrong and what would be right. The messages are pinned, one snapshot per file.

use quasiflex_runtime::{BodyInfo, MotionKind, Scene};
use std::path::{Path, PathBuf};

/// A fictitious body for the checks that need one.
const N_MODES: usize = 4;
const LOADS: &[&str] = &["torque", "push"];

/// The fictitious body of either motion kind: `tests/bad/scenes/` is checked against the
/// planar one, `tests/bad/spatial_scenes/` against the spatial one.
fn fictitious(motion: MotionKind) -> BodyInfo {
    let spatial = motion == MotionKind::Spatial;
    BodyInfo {
        name: "fictitious",
        base: "fictitious",
        declared: "Fictitious",
        source: "fictitious.body",
        motion,
        n_modes: N_MODES,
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

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the runtime crate sits in the workspace")
        .to_path_buf()
}

/// The scene at `rel` (relative to the workspace root, so messages do not depend on the
/// machine), parsed and checked against the fictitious body of that motion kind.
fn check(rel: &str, motion: MotionKind) -> Result<Scene, String> {
    let text = std::fs::read_to_string(workspace().join(rel)).map_err(|e| e.to_string())?;
    let scene = Scene::from_toml_str(&text, rel).map_err(|e| e.to_string())?;
    scene
        .validate_body(rel, &fictitious(motion))
        .map_err(|e| e.to_string())?;
    Ok(scene)
}

fn check_with(rel: &str, n_modes: usize, loads: &[&str]) -> Result<Scene, String> {
    let text = std::fs::read_to_string(workspace().join(rel)).map_err(|e| e.to_string())?;
    let scene = Scene::from_toml_str(&text, rel).map_err(|e| e.to_string())?;
    scene
        .validate(rel, n_modes, loads)
        .map_err(|e| e.to_string())?;
    Ok(scene)
}

fn toml_files(dir: &str) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(workspace().join(dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| format!("{dir}/{n}"))
        .collect();
    files.sort();
    files
}

/// Every scene of `dir` is refused by the fictitious body of `motion`, each message located
/// and pinned (snapshot names: the file stems, unique over both folders).
fn refused_with_location(dir: &str, motion: MotionKind, at_least: usize) {
    let files = toml_files(dir);
    assert!(files.len() >= at_least, "only {} bad scenes", files.len());
    let mut accepted = Vec::new();
    for rel in &files {
        match check(rel, motion) {
            Ok(_) => accepted.push(rel.clone()),
            Err(message) => {
                // Every message points into its file: `path:line:col: …`.
                let at = message.strip_prefix(&format!("{rel}:")).unwrap_or_else(|| {
                    panic!("{rel}: message does not start with the path: {message}")
                });
                let mut parts = at.splitn(3, ':');
                let line: usize = parts.next().unwrap().parse().unwrap_or(0);
                let col: usize = parts.next().unwrap_or("").parse().unwrap_or(0);
                assert!(line > 0 && col > 0, "{rel}: no line:col in {message}");
                let name = Path::new(rel).file_stem().unwrap().to_str().unwrap();
                insta::assert_snapshot!(name, message);
            }
        }
    }
    assert!(accepted.is_empty(), "accepted: {accepted:?}");
}

#[test]
fn every_bad_scene_is_refused_with_its_location() {
    refused_with_location("tests/bad/scenes", MotionKind::Planar, 15);
}

/// Scenes wrong for a spatial body only (a planar block, a planar-sized vector).
#[test]
fn every_bad_spatial_scene_is_refused_with_its_location() {
    refused_with_location("tests/bad/spatial_scenes", MotionKind::Spatial, 4);
}

/// The corpus is wrong only where it means to be: the shipped scenes pass the same checks.
#[test]
fn shipped_scenes_are_accepted() {
    let files = toml_files("scenes");
    assert!(!files.is_empty());
    let mut spatial = 0;
    for rel in &files {
        let text = std::fs::read_to_string(workspace().join(rel)).unwrap();
        let scene = Scene::from_toml_str(&text, rel).unwrap_or_else(|e| panic!("{e}"));
        if scene.initial.is_spatial() {
            // The fictitious body is planar: a spatial scene (its own mode count and loads)
            // is checked for its kind only, which a planar body must refuse.
            scene
                .validate_motion(rel, MotionKind::Spatial)
                .unwrap_or_else(|e| panic!("{e}"));
            assert!(
                scene.validate_motion(rel, MotionKind::Planar).is_err(),
                "{rel}"
            );
            spatial += 1;
            continue;
        }
        // The shipped end-origin beam's second load is a thrust (`planar_beam_end.body`).
        check_with(rel, N_MODES, &["torque", "push", "thrust"]).unwrap_or_else(|e| panic!("{e}"));
        scene
            .validate_motion(rel, MotionKind::Planar)
            .unwrap_or_else(|e| panic!("{e}"));
    }
    eprintln!("{} shipped scenes, {spatial} of them spatial", files.len());
}

proptest::proptest! {
    /// No edit of a shipped scene makes the checks panic: every outcome is a scene or an error
    /// (whose location, when given, is inside the file).
    #[test]
    fn edited_scenes_never_panic(
        at in 0usize..2000,
        cut in 0usize..4,
        insert in "[\\[\\]=\"#.,a-z0-9 \n]{0,3}",
    ) {
        let text = std::fs::read_to_string(workspace().join("scenes/spin.toml")).unwrap();
        let mut at = at.min(text.len());
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let mut end = (at + cut).min(text.len());
        while !text.is_char_boundary(end) {
            end += 1;
        }
        let edited = format!("{}{insert}{}", &text[..at], &text[end..]);
        match Scene::from_toml_str(&edited, "e.toml") {
            Ok(scene) => {
                let _ = scene.validate("e.toml", N_MODES, LOADS);
            }
            Err(e) => {
                if let Some(l) = e.location() {
                    proptest::prop_assert!(l.line <= edited.lines().count().max(1) + 1, "{e}");
                }
                let _ = e.to_string();
            }
        }
    }
}
