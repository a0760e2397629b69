//! The corpus of wrong bodies in `tests/bad/bodies/` (workspace root): every file is refused,
//! by the parser or by the integrals (of the body or of a variant it declares), and its full message (each problem at `file:line:col`,
//! what is wrong and what would be right, with the excerpt) is pinned as a snapshot.
//! `INSTA_UPDATE=always cargo test -p quasiflex-codegen --test bad_bodies` rewrites them;
//! review the diff as a user would read the messages.

use quasiflex_codegen::spec::Declared;
use quasiflex_codegen::{body, dsl};
use std::path::{Path, PathBuf};

/// The corpus as paths relative to the workspace root, sorted (machine-independent names in
/// the messages, stable snapshot order).
fn corpus() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let dir = Path::new("tests/bad/bodies");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
        .expect("tests/bad/bodies exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "body"))
        .map(|p| dir.join(p.file_name().expect("a file name")))
        .collect();
    files.sort();
    files
}

/// The rendered error of one file, or None if it is accepted.
fn refusal(rel: &Path) -> Option<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let src = std::fs::read_to_string(root.join(rel)).expect("readable body");
    // A body is refused if it, or one of the variants it asks for, cannot be built. Spatial
    // bodies are judged by the parser only here (every one in the corpus is a parse error).
    let err = match dsl::parse_declared(rel, &src) {
        Err(e) => e,
        Ok(Declared::Spatial(spec)) => body::integrate_spatial(&spec, &src).err()?,
        Ok(Declared::Planar(spec)) => match body::integrate(&spec, &src) {
            Err(e) => e,
            Ok(_) => spec
                .mode_variants
                .iter()
                .find_map(|&k| body::integrate_variant(&spec, k, &src).err())?,
        },
    };
    assert!(
        !err.diagnostics.is_empty(),
        "{}: an error without diagnostics",
        rel.display()
    );
    Some(err.to_string())
}

#[test]
fn every_bad_body_is_refused_with_its_place() {
    let files = corpus();
    assert!(files.len() >= 30, "only {} bad bodies", files.len());
    let mut accepted = Vec::new();
    for rel in &files {
        let Some(msg) = refusal(rel) else {
            accepted.push(rel.display().to_string());
            continue;
        };
        // Every problem is introduced by `path:line:col: error: `.
        let head = format!("{}:", rel.display());
        let heads: Vec<&str> = msg.lines().filter(|l| l.starts_with(&head)).collect();
        assert!(!heads.is_empty(), "{msg}");
        for h in heads {
            let rest = &h[head.len()..];
            let mut parts = rest.splitn(3, ':');
            let line = parts.next().and_then(|s| s.parse::<usize>().ok());
            let col = parts.next().and_then(|s| s.parse::<usize>().ok());
            assert!(
                line.is_some_and(|l| l >= 1) && col.is_some_and(|c| c >= 1),
                "no line:col in {h:?}"
            );
            assert!(
                parts.next().is_some_and(|s| s.starts_with(" error: ")),
                "{h:?}"
            );
        }
        let stem = rel
            .file_stem()
            .expect("a stem")
            .to_string_lossy()
            .into_owned();
        insta::assert_snapshot!(stem, msg);
    }
    assert!(accepted.is_empty(), "accepted bad bodies: {accepted:?}");
}
