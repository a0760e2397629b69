//! The corpus of wrong modal tables in `tests/bad/tables/` (workspace root): each `.body` file
//! reads a table of its own (or names a missing one); every one is refused by the integrals,
//! each problem at `file:line:col` of the table (or of the `.body` file where the body and the
//! table disagree), its full message pinned as a snapshot. The same body with a correct table
//! is accepted, so each refusal is its table's mistake.
//! `INSTA_UPDATE=always cargo test -p quasiflex-codegen --test bad_tables` rewrites them.

use quasiflex_codegen::body::integrate_spatial_in;
use quasiflex_codegen::spec::Declared;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn refusal(rel: &Path, src: &str, dir: &Path) -> Option<(PathBuf, String)> {
    let spec = match quasiflex_codegen::dsl::parse_declared(rel, src) {
        Ok(Declared::Spatial(spec)) => spec,
        Ok(Declared::Planar(_)) => panic!("{}: planar", rel.display()),
        Err(e) => panic!("{}: the body itself does not parse: {e}", rel.display()),
    };
    let e = integrate_spatial_in(&spec, src, dir).err()?;
    assert!(
        !e.diagnostics.is_empty(),
        "{}: no diagnostics",
        rel.display()
    );
    Some((e.path.clone(), e.to_string()))
}

#[test]
fn every_bad_table_is_refused_at_its_place() {
    let dir = Path::new("tests/bad/tables");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "body"))
        .map(|p| dir.join(p.file_name().unwrap()))
        .collect();
    files.sort();
    assert!(files.len() >= 20, "only {} bad tables", files.len());
    let mut accepted = Vec::new();
    let mut in_table = 0;
    for rel in &files {
        let src = std::fs::read_to_string(root().join(rel)).unwrap();
        let Some((path, msg)) = refusal(rel, &src, &root()) else {
            accepted.push(rel.display().to_string());
            continue;
        };
        // Every problem at `path:line:col: error: ` of the file the error is about, itself
        // machine-independent (relative to the workspace root).
        assert!(path.is_relative(), "{}", path.display());
        let head = format!("{}:", path.display());
        let heads: Vec<&str> = msg.lines().filter(|l| l.starts_with(&head)).collect();
        assert!(!heads.is_empty(), "{msg}");
        for h in heads {
            let mut parts = h[head.len()..].splitn(3, ':');
            let line = parts.next().and_then(|s| s.parse::<usize>().ok());
            let col = parts.next().and_then(|s| s.parse::<usize>().ok());
            assert!(
                line.is_some_and(|l| l >= 1) && col.is_some_and(|c| c >= 1),
                "{h:?}"
            );
            assert!(
                parts.next().is_some_and(|s| s.starts_with(" error: ")),
                "{h:?}"
            );
        }
        if path.extension().is_some_and(|x| x == "csv") {
            in_table += 1;
        }
        let stem = rel.file_stem().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(stem, msg);
    }
    assert!(accepted.is_empty(), "accepted bad tables: {accepted:?}");
    assert!(
        in_table >= 15,
        "only {in_table} refusals located in a table"
    );
}

/// The corpus's body with the table its cases spoil is accepted: 5 nodes, 2 y modes and a
/// torsion mode, K = diag(ω² m_k).
#[test]
fn the_unspoilt_table_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let table = "# A 2 m boom at 5 nodes.\n\
                 s, mass, polar_mass_moment, transverse_y, transverse_y, torsion\n\
                 frequency_hz, , , 1.2, 7.5, 20.0\n\
                 0.0, 0.25, 0.01, 0.0, 0.0, 0.0\n\
                 0.5, 0.5, 0.02, 0.05, 0.3, 0.38\n\
                 1.0, 0.5, 0.02, 0.2, 0.6, 0.71\n\
                 1.5, 0.5, 0.02, 0.42, 0.2, 0.92\n\
                 2.0, 0.25, 0.01, 0.7, -0.6, 1.0\n";
    std::fs::write(dir.path().join("good.csv"), table).unwrap();
    let src = std::fs::read_to_string(root().join("tests/bad/tables/ragged.body"))
        .unwrap()
        .replace("ragged.csv", "good.csv");
    let rel = Path::new("good.body");
    assert!(refusal(rel, &src, dir.path()).is_none());
    let Declared::Spatial(spec) = quasiflex_codegen::dsl::parse_declared(rel, &src).unwrap() else {
        panic!()
    };
    let b = integrate_spatial_in(&spec, &src, dir.path()).unwrap();
    assert_eq!(b.n_modes, 3);
    let two_pi = 2.0 * std::f64::consts::PI;
    let m_t = 0.02 * (0.38f64.powi(2) + 0.71f64.powi(2) + 0.92f64.powi(2)) + 0.01;
    let want = (two_pi * 20.0).powi(2) * m_t;
    assert!(
        (b.k[2][2] - want).abs() < 1e-12 * want,
        "{} vs {want}",
        b.k[2][2]
    );
    assert!((b.m - 12.0).abs() < 1e-12);
    // The tip force's shapes are the last node's values.
    match &b.loads[0].kind {
        quasiflex_codegen::body::SpatialLoadKind::Force { phi, .. } => {
            assert_eq!(phi, &vec![0.7, -0.6, 0.0])
        }
        k => panic!("{k:?}"),
    }
}
