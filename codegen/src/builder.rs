//! The public build API, in the style of `prost-build`: a `build.rs` names `.body` files or
//! folders of them, the builder runs each through the [`crate::pipeline`] into
//! `OUT_DIR/<module>.rs`, writes a registry file that declares every module and a
//! `REGISTRY` of their bodies, and prints the `cargo:rerun-if-changed` lines.
//!
//! Files are written only when their bytes changed, through a temporary name and a rename, so a
//! failed build never leaves half a file. Every failing body of one build is reported, not only
//! the first; nothing is written unless all succeed.

use crate::emit::OpCount;
use crate::error::SourceError;
use crate::pipeline::{Emitted, Source, module_name};
use crate::spec::{Declared, Orders, Reference, SrcSpan};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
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
    /// Two bodies would generate the same module.
    #[error("{first} and {second} both generate the module `{module}`; rename one of the files")]
    DuplicateModule {
        module: String,
        first: PathBuf,
        second: PathBuf,
    },
    /// A variant was asked for a body the build does not have.
    #[error(
        "mode-count variants were given for `{stem}`, but no body file `{stem}.body` is in this build"
    )]
    UnknownVariantBody { stem: String },
    /// Orders or a reference were given for a body the build does not have.
    #[error("{what} were given for `{stem}`, but no body file `{stem}.body` is in this build")]
    UnknownBody { stem: String, what: &'static str },
    #[error(
        "OUT_DIR is not set and no out_dir was given (call Builder::out_dir outside build scripts)"
    )]
    NoOutDir,
    /// Several bodies failed; each error in full.
    #[error("{}", ManyErrors(.0))]
    Many(Vec<BuildError>),
}

struct ManyErrors<'a>(&'a [BuildError]);

impl fmt::Display for ManyErrors<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} bodies failed to generate:", self.0.len())?;
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

/// What one body (or variant) produced.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Module name (the file stem, `_n<k>` for a variant).
    pub module: String,
    /// The body type's name.
    pub type_name: String,
    /// The file written (or left unchanged).
    pub path: PathBuf,
    /// Whether the file's bytes changed.
    pub written: bool,
    /// Total operation count of the emitted functions.
    pub ops: OpCount,
    /// Wall time of parse + integrals + derivation + emission, seconds.
    pub seconds: f64,
}

/// The default name of the registry file that [`Builder::generate`] writes.
pub const REGISTRY_FILE: &str = "quasiflex_bodies.rs";

/// Configures and runs generation.
#[derive(Clone, Debug)]
pub struct Builder {
    files: Vec<PathBuf>,
    dirs: Vec<PathBuf>,
    variants: BTreeMap<String, Vec<usize>>,
    orders: BTreeMap<String, Orders>,
    references: BTreeMap<String, usize>,
    out_dir: Option<PathBuf>,
    registry_file: String,
    cargo_metadata: bool,
}

impl Default for Builder {
    fn default() -> Self {
        Self::new()
    }
}

impl Builder {
    /// A builder that prints `cargo:` lines (as a build script wants).
    pub fn new() -> Self {
        Builder {
            files: Vec::new(),
            dirs: Vec::new(),
            variants: BTreeMap::new(),
            orders: BTreeMap::new(),
            references: BTreeMap::new(),
            out_dir: None,
            registry_file: REGISTRY_FILE.into(),
            cargo_metadata: true,
        }
    }

    /// Adds one `.body` file. Paths are used as given (relative paths keep generated headers
    /// free of machine-specific prefixes).
    pub fn body(mut self, path: impl Into<PathBuf>) -> Self {
        self.files.push(path.into());
        self
    }

    /// Adds every `*.body` file directly in `dir` (sorted by name), found when
    /// [`Builder::generate`] runs; a body added to the folder later reruns the build.
    pub fn bodies_in(mut self, dir: impl Into<PathBuf>) -> Self {
        self.dirs.push(dir.into());
        self
    }

    /// Also generates the body of the file stem `stem` once per mode count in `modes`, as
    /// modules `<stem>_n<k>`: the same declaration with its fields' mode count replaced (for
    /// convergence studies and charts over the number of modes). A `.body` file can declare
    /// its own with `variants: modes = [..];`.
    pub fn variants(mut self, stem: &str, modes: &[usize]) -> Self {
        self.variants
            .entry(stem.to_string())
            .or_default()
            .extend_from_slice(modes);
        self
    }

    /// Generates only `orders` of the body of the file stem `stem` and of its variants (the
    /// builder's `orders: [..];`; its reference keeps the full model alone). If the file
    /// declares `orders:` too, the two must agree: a build that says two things is refused at
    /// the file's item rather than one of them silently winning.
    pub fn orders(mut self, stem: &str, orders: Orders) -> Self {
        self.orders.insert(stem.to_string(), orders);
        self
    }

    /// Also generates the body of the file stem `stem` with `modes` modes in every field and
    /// the full model only, as the module `<stem>_n<modes>`: the builder's `reference: modes =
    /// N;`, under the same rules (more modes than the body's own and every variant's; if the
    /// file declares a reference too, they must agree).
    pub fn reference(mut self, stem: &str, modes: usize) -> Self {
        self.references.insert(stem.to_string(), modes);
        self
    }

    /// Adds the body of `path` and its variants with `modes` modes.
    pub fn body_with_modes(self, path: impl Into<PathBuf>, modes: &[usize]) -> Self {
        let path = path.into();
        let stem = module_name(&path);
        let b = if self.files.contains(&path) {
            self
        } else {
            self.body(path)
        };
        b.variants(&stem, modes)
    }

    /// Where generated files go (default: `$OUT_DIR`).
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// The registry file's name in the output folder (default [`REGISTRY_FILE`], what
    /// `quasiflex_runtime::include_bodies!()` includes).
    pub fn registry_file(mut self, name: impl Into<String>) -> Self {
        self.registry_file = name.into();
        self
    }

    /// Whether to print `cargo:rerun-if-changed` lines (default: yes).
    pub fn cargo_metadata(mut self, on: bool) -> Self {
        self.cargo_metadata = on;
        self
    }

    /// The body files of this build: the named files, then each folder's `*.body` sorted.
    fn body_files(&self) -> Result<Vec<PathBuf>, BuildError> {
        let mut files = self.files.clone();
        for dir in &self.dirs {
            let io = |source| BuildError::Io {
                path: dir.clone(),
                source,
            };
            let mut found = Vec::new();
            for e in std::fs::read_dir(dir).map_err(io)? {
                let p = e.map_err(io)?.path();
                if p.extension().is_some_and(|x| x == "body") && p.is_file() {
                    // `./x.body` reads as `x.body` in headers and messages.
                    found.push(p.strip_prefix(".").map(Path::to_path_buf).unwrap_or(p));
                }
            }
            found.sort();
            files.extend(found.into_iter().filter(|p| !self.files.contains(p)));
        }
        Ok(files)
    }

    /// Every path [`Builder::generate`] prints as `cargo:rerun-if-changed`, in its order: the
    /// folders, then each body file followed by the modal tables it names (resolved against
    /// its folder, [`crate::spec::ModalTableRef::resolve`]). A body that does not parse names
    /// no table; its own line reruns the build once it is edited.
    pub fn rerun_paths(&self) -> Result<Vec<PathBuf>, BuildError> {
        let mut out = self.dirs.clone();
        for path in self.body_files()? {
            let tables = match std::fs::read_to_string(&path)
                .ok()
                .and_then(|text| crate::dsl::parse_declared(&path, &text).ok())
            {
                Some(Declared::Spatial(spec)) => spec.tables(),
                _ => Vec::new(),
            };
            out.push(path);
            out.extend(tables);
        }
        Ok(out)
    }

    /// Generates every body and variant, then the registry. Reports every body that failed.
    pub fn generate(&self) -> Result<Vec<Generated>, BuildError> {
        let out_dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(BuildError::NoOutDir)?,
        };
        if self.cargo_metadata {
            for dir in &self.dirs {
                println!("cargo:rerun-if-changed={}", dir.display());
            }
            for path in self.rerun_paths()?.iter().skip(self.dirs.len()) {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
        let files = self.body_files()?;
        let known = |stem: &String| files.iter().any(|p| module_name(p) == *stem);
        if let Some(stem) = self.variants.keys().find(|s| !known(s)) {
            return Err(BuildError::UnknownVariantBody { stem: stem.clone() });
        }
        for (what, mut stems) in [
            (
                "orders",
                Box::new(self.orders.keys()) as Box<dyn Iterator<Item = &String>>,
            ),
            ("a reference", Box::new(self.references.keys())),
        ] {
            if let Some(stem) = stems.find(|s| !known(s)) {
                return Err(BuildError::UnknownBody {
                    stem: stem.clone(),
                    what,
                });
            }
        }
        let mut errors = Vec::new();
        // Each module, its generation time and whether it is a reference.
        let mut emitted: Vec<(Emitted, f64, bool)> = Vec::new();
        let mut modules: BTreeMap<String, PathBuf> = BTreeMap::new();
        for (path, result) in files.iter().zip(self.generate_files(&files)) {
            match result {
                Ok(mut e) => {
                    for (m, ..) in &e {
                        let module = m.naming.module.clone();
                        if let Some(first) = modules.insert(module.clone(), path.clone()) {
                            errors.push(BuildError::DuplicateModule {
                                module,
                                first,
                                second: path.clone(),
                            });
                        }
                    }
                    emitted.append(&mut e);
                }
                Err(e) => errors.push(e),
            }
        }
        match errors.len() {
            0 => {}
            1 => return Err(errors.remove(0)),
            _ => return Err(BuildError::Many(errors)),
        }
        std::fs::create_dir_all(&out_dir).map_err(|source| BuildError::Io {
            path: out_dir.clone(),
            source,
        })?;
        let mut out = Vec::with_capacity(emitted.len());
        let mut references = BTreeSet::new();
        for (e, seconds, reference) in &emitted {
            if *reference {
                references.insert(e.naming.module.clone());
            }
            let target = out_dir.join(format!("{}.rs", e.naming.module));
            let written = write_if_changed(&target, &e.code)?;
            out.push(Generated {
                module: e.naming.module.clone(),
                type_name: e.naming.type_name.clone(),
                path: target,
                written,
                ops: e.ops,
                seconds: *seconds,
            });
        }
        let registry = registry_source(
            &emitted.iter().map(|(e, _, _)| e).collect::<Vec<_>>(),
            &references,
        );
        write_if_changed(&out_dir.join(&self.registry_file), &registry)?;
        Ok(out)
    }

    /// Every body file generated on as many threads as the machine has (a file at a time,
    /// the next file to whichever thread is free), the results in the files' order: the
    /// output does not depend on the threads.
    #[allow(clippy::type_complexity)]
    fn generate_files(
        &self,
        files: &[PathBuf],
    ) -> Vec<Result<Vec<(Emitted, f64, bool)>, BuildError>> {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(files.len())
            .max(1);
        let next = std::sync::atomic::AtomicUsize::new(0);
        let mut done: Vec<(usize, Result<Vec<(Emitted, f64, bool)>, BuildError>)> =
            std::thread::scope(|scope| {
                let workers: Vec<_> = (0..threads)
                    .map(|_| {
                        scope.spawn(|| {
                            let mut mine = Vec::new();
                            loop {
                                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                                let Some(path) = files.get(i) else {
                                    return mine;
                                };
                                mine.push((i, self.generate_file(path)));
                            }
                        })
                    })
                    .collect();
                workers
                    .into_iter()
                    .flat_map(|w| w.join().expect("a generator thread panicked"))
                    .collect()
            });
        done.sort_by_key(|(i, _)| *i);
        done.into_iter().map(|(_, r)| r).collect()
    }

    /// One body file and its variants (declared in the file or given to the builder).
    fn generate_file(&self, path: &Path) -> Result<Vec<(Emitted, f64, bool)>, BuildError> {
        let start = Instant::now();
        let source = Source::read(path)?;
        if let Declared::Spatial(mut spec) = source.parse_declared()? {
            let own: Vec<_> = spec
                .appendages
                .iter()
                .flat_map(|a| &a.fields)
                .map(|f| (f.name.clone(), f.family.modes(), f.span))
                .collect();
            self.settle(
                &source,
                &own,
                &spec.mode_variants,
                spec.name_span,
                (&mut spec.orders, spec.orders_span),
                &mut spec.reference,
            )?;
            return self.generate_spatial(path, source, spec, start);
        }
        let mut parsed = source.parse()?;
        let spec = &mut parsed.spec;
        let own: Vec<_> = spec
            .fields
            .iter()
            .map(|f| (f.name.clone(), f.family.modes(), f.span))
            .collect();
        self.settle(
            &parsed.source,
            &own,
            &spec.mode_variants,
            spec.name_span,
            (&mut spec.orders, spec.orders_span),
            &mut spec.reference,
        )?;
        let mut counts: Vec<Option<usize>> = vec![None];
        let declared = parsed.spec.mode_variants.iter().copied();
        let given = self
            .variants
            .get(&module_name(path))
            .into_iter()
            .flatten()
            .copied();
        // A count equal to the declaration's own is the body itself, not another module.
        let own = parsed.spec.fields.first().map(|f| f.family.modes());
        for k in declared.chain(given) {
            if Some(k) != own && !counts.contains(&Some(k)) {
                counts.push(Some(k));
            }
        }
        let stiffness: &[bool] = if parsed.spec.stiffening.is_some() {
            &[false, true]
        } else {
            &[false]
        };
        let mut out = Vec::new();
        let mut first = true;
        // The body and its variants with their orders, then the reference with the full
        // model alone (each also stiffened, when declared).
        let reference = parsed.spec.reference.map(|r| (Some(r.modes), true));
        for ((k, is_ref), stiff) in counts
            .into_iter()
            .map(|k| (k, false))
            .chain(reference)
            .flat_map(|k| stiffness.iter().map(move |&s| (k, s)))
        {
            let t = if first { start } else { Instant::now() };
            first = false;
            let derived = parsed
                .clone()
                .with_modes(k)
                .with_stiffening(stiff)
                .integrate()?
                .derive()?;
            let e = if is_ref {
                derived.emit_orders(Orders::FULL)?
            } else {
                derived.emit()?
            };
            out.push((e, t.elapsed().as_secs_f64(), is_ref));
        }
        Ok(out)
    }

    /// Applies the builder's orders and reference for this body to its declaration, refusing
    /// at the file's item what disagrees with it, and checks the reference against the
    /// builder's variants (the parser checked it against the file's). `own` are the fields'
    /// names, counts and spans, `variants` the file's.
    fn settle(
        &self,
        source: &Source,
        own: &[(String, usize, SrcSpan)],
        variants: &[usize],
        name_span: SrcSpan,
        (orders, orders_span): (&mut Orders, Option<SrcSpan>),
        reference: &mut Option<Reference>,
    ) -> Result<(), BuildError> {
        let stem = module_name(&source.path);
        let refuse = |span: SrcSpan, message: String| -> BuildError {
            SourceError::single(&source.path, &source.text, span, message).into()
        };
        if let Some(&want) = self.orders.get(&stem) {
            match orders_span {
                Some(span) if *orders != want => {
                    return Err(refuse(
                        span,
                        format!(
                            "the build script asks for `orders: [{}]` for `{stem}` \
                             (Builder::orders), but this file declares `orders: [{}]`; they \
                             must agree: give the orders in one place",
                            want.list(),
                            orders.list()
                        ),
                    ));
                }
                Some(_) => {}
                None => *orders = want,
            }
        }
        if let Some(&n) = self.references.get(&stem) {
            match *reference {
                Some(r) if r.modes != n => {
                    return Err(refuse(
                        r.span,
                        format!(
                            "the build script asks for a reference with {n} modes for `{stem}` \
                             (Builder::reference), but this file declares {}; they must agree: \
                             give the reference in one place",
                            r.modes
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    let total: usize = own.iter().map(|f| f.1).sum();
                    if let Some((name, k, span)) = own
                        .iter()
                        .find(|(_, k, _)| n < *k || n * own.len() <= total)
                    {
                        return Err(refuse(
                            *span,
                            format!(
                                "the build script asks for a reference with {n} modes for \
                                 `{stem}` (Builder::reference), but the field `{name}` has {k} \
                                 (the body {total} in all); the reference must have more modes \
                                 than the body and every variant"
                            ),
                        ));
                    }
                    if let Some(k) = variants.iter().find(|&&k| n <= k) {
                        return Err(refuse(
                            name_span,
                            format!(
                                "the build script asks for a reference with {n} modes for \
                                 `{stem}` (Builder::reference), but the file lists variant {k}; \
                                 the reference must have more modes than every other"
                            ),
                        ));
                    }
                    *reference = Some(Reference {
                        modes: n,
                        span: name_span,
                    });
                }
            }
        }
        if let Some(r) = *reference
            && let Some(k) = self
                .variants
                .get(&stem)
                .into_iter()
                .flatten()
                .find(|&&k| r.modes <= k)
        {
            return Err(refuse(
                r.span,
                format!(
                    "the reference's {} modes must exceed every other mode count, but the build \
                     script asks for variant {k} (Builder::variants)",
                    r.modes
                ),
            ));
        }
        Ok(())
    }
}

impl Builder {
    /// A spatial body file and its mode-count variants.
    fn generate_spatial(
        &self,
        path: &Path,
        source: Source,
        spec: crate::spec::SpatialBodySpec,
        start: Instant,
    ) -> Result<Vec<(Emitted, f64, bool)>, BuildError> {
        let mut counts: Vec<Option<usize>> = vec![None];
        let given = self
            .variants
            .get(&module_name(path))
            .into_iter()
            .flatten()
            .copied();
        for k in spec.mode_variants.iter().copied().chain(given) {
            if !counts.contains(&Some(k)) {
                counts.push(Some(k));
            }
        }
        let mut out = Vec::new();
        let reference = spec.reference.map(|r| (Some(r.modes), true));
        let all = counts.into_iter().map(|k| (k, false)).chain(reference);
        for (i, (k, is_ref)) in all.enumerate() {
            let t = if i == 0 { start } else { Instant::now() };
            let derived = crate::pipeline::derive_spatial(source.clone(), spec.clone(), k)?;
            let e = if is_ref {
                derived.emit_orders(Orders::FULL)?
            } else {
                derived.emit()?
            };
            out.push((e, t.elapsed().as_secs_f64(), is_ref));
        }
        Ok(out)
    }
}

/// The registry file: one module per generated body (including its file, which sits beside the
/// registry), and `REGISTRY`, every body by registry name in generation order.
fn registry_source(emitted: &[&Emitted], references: &BTreeSet<String>) -> String {
    let mut s = format!(
        "// @generated by quasiflex-codegen {}: the bodies of this build. Do not edit.\n",
        env!("CARGO_PKG_VERSION")
    );
    for e in emitted {
        let n = &e.naming;
        s.push_str(&format!(
            "\n#[doc = \"The body `{}` generated from `{}`{}.\"]\npub mod {} {{\n    include!(\"{}.rs\");\n}}\n",
            n.type_name,
            n.source.replace('\\', "/"),
            match (
                references.contains(&n.module),
                n.module.trim_end_matches("_stiff") != n.base,
                n.stiffened,
            ) {
                (true, _, true) => {
                    " with more modes, the full model only (the truncation reference), and \
                     geometric stiffening"
                }
                (true, _, false) => " with more modes, the full model only (the truncation reference)",
                (false, true, true) => " with another mode count and geometric stiffening",
                (false, true, false) => " with another mode count",
                (false, false, true) => " with geometric stiffening",
                (false, false, false) => "",
            },
            n.module,
            n.module
        ));
    }
    s.push_str("\n/// Every body of this build, by registry name (module name).\n");
    s.push_str("pub static REGISTRY: ::quasiflex_runtime::Registry = ::quasiflex_runtime::Registry::new(&[\n");
    for e in emitted {
        s.push_str(&format!(
            "    &{}::{},\n",
            e.naming.module, e.naming.type_name
        ));
    }
    s.push_str("]);\n");
    s
}

/// Parses, integrates, derives and emits one body's source. Returns the file text.
pub fn generate_source(path: &Path, source: &str) -> Result<(String, OpCount), BuildError> {
    generate_with_modes(path, source, None)
}

/// [`generate_source`] with the fields' mode count replaced by `modes` when given.
pub fn generate_with_modes(
    path: &Path,
    source: &str,
    modes: Option<usize>,
) -> Result<(String, OpCount), BuildError> {
    let source = Source::new(path, source);
    let e = match source.parse_declared()? {
        Declared::Spatial(spec) => crate::pipeline::derive_spatial(source, spec, modes)?.emit()?,
        Declared::Planar(_) => source
            .parse()?
            .with_modes(modes)
            .integrate()?
            .derive()?
            .emit()?,
    };
    Ok((e.code, e.ops))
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
