//! The public build API, in the style of `prost-build`: a `build.rs` names its `.body` files,
//! the builder parses, integrates, derives and emits each into `OUT_DIR/<file stem>.rs`, writing
//! a file only when its bytes changed (through a temporary name and a rename, so a failed build
//! never leaves half a file), and prints the `cargo:rerun-if-changed` lines.

use crate::emit::OpCount;
use crate::error::SourceError;
use crate::spec::{Family, Motion};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why generation failed.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// A problem in a `.body` file, with its position.
    #[error("{0}")]
    Source(#[from] SourceError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The derivation failed (a generator limitation, not a syntax error).
    #[error("{path}: derivation failed: {message}")]
    Derive { path: PathBuf, message: String },
    #[error("{path}: emission failed: {source}")]
    Emit {
        path: PathBuf,
        source: crate::emit::EmitError,
    },
    #[error(
        "OUT_DIR is not set and no out_dir was given (call Builder::out_dir outside build scripts)"
    )]
    NoOutDir,
}

/// What one body produced.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Module name (the file stem).
    pub module: String,
    /// The file written (or left unchanged).
    pub path: PathBuf,
    /// Whether the file's bytes changed.
    pub written: bool,
    /// Total operation count of the emitted functions.
    pub ops: OpCount,
    /// Wall time of parse + integrals + derivation + emission, seconds.
    pub seconds: f64,
}

/// Configures and runs generation.
#[derive(Clone, Debug, Default)]
pub struct Builder {
    bodies: Vec<(PathBuf, Option<usize>)>,
    out_dir: Option<PathBuf>,
    cargo_metadata: bool,
}

impl Builder {
    /// A builder that prints `cargo:` lines (as a build script wants).
    pub fn new() -> Self {
        Builder {
            bodies: Vec::new(),
            out_dir: None,
            cargo_metadata: true,
        }
    }

    /// Adds one `.body` file. Paths are used as given (relative paths keep generated headers
    /// free of machine-specific prefixes).
    pub fn body(mut self, path: impl Into<PathBuf>) -> Self {
        self.bodies.push((path.into(), None));
        self
    }

    /// Adds the body of `path` once per mode count in `modes`, as modules `<stem>_n<k>`: the
    /// same declaration with its field's mode count replaced (for convergence studies and
    /// benchmarks over the number of modes).
    pub fn body_with_modes(mut self, path: impl Into<PathBuf>, modes: &[usize]) -> Self {
        let path = path.into();
        for &k in modes {
            self.bodies.push((path.clone(), Some(k)));
        }
        self
    }

    /// Adds every `*.body` file directly in `dir`, sorted by name.
    pub fn bodies_in(mut self, dir: impl AsRef<Path>) -> Result<Self, BuildError> {
        let dir = dir.as_ref();
        let rd = std::fs::read_dir(dir).map_err(|source| BuildError::Io {
            path: dir.into(),
            source,
        })?;
        let mut found = Vec::new();
        for e in rd {
            let e = e.map_err(|source| BuildError::Io {
                path: dir.into(),
                source,
            })?;
            let p = e.path();
            if p.extension().is_some_and(|x| x == "body") {
                found.push(p);
            }
        }
        found.sort();
        self.bodies.extend(found.into_iter().map(|p| (p, None)));
        Ok(self)
    }

    /// Where generated files go (default: `$OUT_DIR`).
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (default: yes).
    pub fn cargo_metadata(mut self, on: bool) -> Self {
        self.cargo_metadata = on;
        self
    }

    /// Generates every body; stops at the first body that fails.
    pub fn generate(&self) -> Result<Vec<Generated>, BuildError> {
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(BuildError::NoOutDir)?,
        };
        std::fs::create_dir_all(&out_dir).map_err(|source| BuildError::Io {
            path: out_dir.clone(),
            source,
        })?;
        let mut out = Vec::with_capacity(self.bodies.len());
        for (path, modes) in &self.bodies {
            if self.cargo_metadata {
                println!("cargo:rerun-if-changed={}", path.display());
            }
            let start = Instant::now();
            let source = std::fs::read_to_string(path).map_err(|source| BuildError::Io {
                path: path.clone(),
                source,
            })?;
            let (code, ops) = generate_with_modes(path, &source, *modes)?;
            let module = match modes {
                Some(k) => format!("{}_n{k}", module_name(path)),
                None => module_name(path),
            };
            let target = out_dir.join(format!("{module}.rs"));
            let written = write_if_changed(&target, &code)?;
            out.push(Generated {
                module,
                path: target,
                written,
                ops,
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        Ok(out)
    }
}

/// The module name for a body file: its stem.
pub fn module_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().replace('-', "_"))
        .unwrap_or_else(|| "body".into())
}

/// A stable 64-bit FNV-1a hash (the header names the input by it; std's hasher is not stable
/// across releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Parses, integrates, derives and emits one body's source. Returns the file text.
pub fn generate_source(path: &Path, source: &str) -> Result<(String, OpCount), BuildError> {
    generate_with_modes(path, source, None)
}

/// [`generate_source`] with the field's mode count replaced by `modes` when given.
pub fn generate_with_modes(
    path: &Path,
    source: &str,
    modes: Option<usize>,
) -> Result<(String, OpCount), BuildError> {
    let mut spec = crate::dsl::parse_body(path, source)?;
    if let Some(k) = modes {
        for f in &mut spec.fields {
            f.family = match f.family {
                Family::FreeFreeBeam { .. } => Family::FreeFreeBeam { modes: k },
                Family::ClampedFreeBeam { .. } => Family::ClampedFreeBeam { modes: k },
                Family::Polynomial { .. } => Family::Polynomial { modes: k },
            };
        }
    }
    if spec.motion != Motion::Planar {
        return Err(SourceError::single(
            path,
            source,
            spec.name_span,
            "spatial bodies are not generated yet",
        )
        .into());
    }
    let body = crate::body::integrate(&spec, source)?;
    let load_names: Vec<String> = body.loads.iter().map(|l| l.name.clone()).collect();
    let model = crate::lagrange::derive_planar(&body, &load_names).map_err(|message| {
        BuildError::Derive {
            path: path.into(),
            message,
        }
    })?;
    let header = vec![
        format!(
            "@generated by quasiflex-codegen {} from {} (source fnv1a {:016x}). Do not edit.",
            env!("CARGO_PKG_VERSION"),
            path.display(),
            fnv1a(source.as_bytes())
        ),
        format!(
            "Body `{}`: {} elastic modes{}, {} loads.",
            spec.name,
            body.n_modes,
            if modes.is_some() {
                " (mode count set by the build script)"
            } else {
                ""
            },
            load_names.len()
        ),
    ];
    let g = crate::generate::emit_planar(&model, &body, &header).map_err(|source| {
        BuildError::Emit {
            path: path.into(),
            source,
        }
    })?;
    Ok((g.code, g.total))
}

/// Writes `text` to `target` unless it already holds exactly these bytes; through a temporary
/// file in the same folder and a rename, so readers never see half a file.
fn write_if_changed(target: &Path, text: &str) -> Result<bool, BuildError> {
    if std::fs::read(target).is_ok_and(|old| old == text.as_bytes()) {
        return Ok(false);
    }
    let tmp = target.with_extension("rs.tmp");
    std::fs::write(&tmp, text).map_err(|source| BuildError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, target).map_err(|source| BuildError::Io {
        path: target.into(),
        source,
    })?;
    Ok(true)
}
