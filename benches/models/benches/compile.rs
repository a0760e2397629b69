//! Release compile time of a generated module on its own: the crate a user's build would
//! compile, one `.body` file's module against the prebuilt `quasiflex-runtime`.
//!
//! Setup (outside the timing): generate the module with `quasiflex_codegen::generate_source`,
//! write a scratch crate under `target/compile-bench/<body>/` whose only dependency is the
//! runtime, and build it once so that its dependencies are compiled. Each sample then touches
//! the module and times `cargo build --release` of that crate, i.e. rustc on the generated code
//! plus cargo's own start (about 0.1 s). `#![deny(warnings)]` in the scratch crate also checks
//! that the module compiles without warnings. The release profile is the workspace's.
//!
//! `cargo bench -p quasiflex-bench --bench compile`

use divan::Bencher;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

/// Writes the scratch crate for `body` (a file of `bodies/`) and builds it once; returns its
/// manifest and its generated source file.
fn scratch(body: &str) -> (PathBuf, PathBuf) {
    let root = root().canonicalize().expect("workspace root");
    let path = root.join("bodies").join(body);
    let source = std::fs::read_to_string(&path).expect("read body");
    let (code, _) = quasiflex_codegen::generate_source(&path, &source).expect("generate");
    let stem = body.trim_end_matches(".body");
    let dir = root.join("target/compile-bench").join(stem);
    std::fs::create_dir_all(dir.join("src")).expect("scratch dir");
    let runtime = root.join("runtime");
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"compile-bench-{}\"\nversion = \"0.0.0\"\nedition = \"2024\"\n\
             publish = false\n\n[dependencies]\nquasiflex-runtime = {{ path = {:?} }}\n\n\
             [workspace]\n\n[profile.release]\ndebug = \"line-tables-only\"\n",
            stem.replace('_', "-"),
            runtime.display().to_string()
        ),
    )
    .expect("manifest");
    std::fs::write(
        dir.join("src/lib.rs"),
        "//! One generated module, compiled alone.\n#![deny(warnings)]\npub mod body;\n",
    )
    .expect("lib.rs");
    let module = dir.join("src/body.rs");
    std::fs::write(&module, code).expect("module");
    let manifest = dir.join("Cargo.toml");
    build(&manifest);
    (manifest, module)
}

fn build(manifest: &Path) {
    let target = root().join("target/compile-bench/target");
    let status = cargo()
        .args(["build", "--release", "--quiet", "--manifest-path"])
        .arg(manifest)
        .arg("--target-dir")
        .arg(target)
        .status()
        .expect("run cargo");
    assert!(status.success(), "the generated crate did not build");
}

/// Touches the module so that cargo rebuilds the crate (and only it).
fn touch(module: &Path) {
    let f = std::fs::File::options()
        .append(true)
        .open(module)
        .expect("open module");
    f.set_modified(std::time::SystemTime::now())
        .expect("touch module");
}

#[divan::bench(args = ["spacecraft.body", "spacecraft_offset.body", "planar_beam.body"], sample_count = 3, sample_size = 1)]
fn release_build(bencher: Bencher, body: &str) {
    let (manifest, module) = scratch(body);
    bencher
        .with_inputs(|| touch(&module))
        .bench_values(|()| build(&manifest));
}

fn main() {
    divan::main();
}
