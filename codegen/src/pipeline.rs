//! The one path from a `.body` file to generated Rust, as stage types:
//!
//! ```text
//! Source ─parse─▶ Parsed ─(with_modes)─▶ Parsed ─integrate─▶ Integrated ─derive─▶ Derived ─emit─▶ Emitted
//! ```
//!
//! The builder, `quasiflex expand` and `quasiflex check` all go through here, so a body is
//! parsed, integrated and derived the same way wherever it is used, and the mode-count override
//! of a variant exists once.

use crate::body::{BodyIntegrals, SpatialIntegrals};
use crate::builder::BuildError;
use crate::emit::OpCount;
use crate::error::SourceError;
use crate::generate::Orders;
use crate::glue::Naming;
use crate::lagrange::{PlanarModel, SpatialModel};
use crate::spec::{BodySpec, Declared, Motion, SpatialBodySpec};
use std::path::{Path, PathBuf};

/// A `.body` file's text and the path it is reported (and named in generated headers) under.
#[derive(Clone, Debug)]
pub struct Source {
    pub path: PathBuf,
    pub text: String,
}

/// The declaration, parsed; `modes` is the mode count a variant sets (`None`: as declared),
/// `stiffened` whether this variant carries geometric stiffening (theory §6.1).
#[derive(Clone, Debug)]
pub struct Parsed {
    pub source: Source,
    pub spec: BodySpec,
    pub modes: Option<usize>,
    pub stiffened: bool,
}

/// With its body integrals (theory (S1).
#[derive(Clone, Debug)]
pub struct Integrated {
    pub parsed: Parsed,
    pub integrals: BodyIntegrals,
}

/// With its derived equations (full, zero and first order, both coordinate forms).
#[derive(Debug)]
pub struct Derived {
    pub integrated: Integrated,
    pub model: PlanarModel,
}

/// The generated module's text.
#[derive(Clone, Debug)]
pub struct Emitted {
    pub naming: Naming,
    pub code: String,
    /// Total operation count of the emitted functions.
    pub ops: OpCount,
    /// Per emitted function: operations after and before sharing, and bytes.
    pub functions: Vec<crate::emit::FnStats>,
}

/// The module name of a body file: its stem (`-` becomes `_`).
pub fn module_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().replace('-', "_"))
        .unwrap_or_else(|| "body".into())
}

/// A stable 64-bit FNV-1a hash (the header names the input by it; std's hasher is not stable
/// across releases).
pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Source {
    /// Reads `path`.
    pub fn read(path: impl Into<PathBuf>) -> Result<Self, BuildError> {
        let path = path.into();
        let text = std::fs::read_to_string(&path).map_err(|source| BuildError::Io {
            path: path.clone(),
            source,
        })?;
        Ok(Source { path, text })
    }

    /// Text already in memory.
    pub fn new(path: impl Into<PathBuf>, text: impl Into<String>) -> Self {
        Source {
            path: path.into(),
            text: text.into(),
        }
    }

    /// Parses the declaration (every syntax and name error at once).
    pub fn parse(self) -> Result<Parsed, BuildError> {
        let spec = crate::dsl::parse_body(&self.path, &self.text)?;
        Ok(Parsed {
            source: self,
            spec,
            modes: None,
            stiffened: false,
        })
    }
}

impl Parsed {
    /// The variant of this declaration with every field's mode count set to `k` (`None`: the
    /// declaration itself).
    pub fn with_modes(mut self, k: Option<usize>) -> Self {
        self.modes = k;
        self
    }

    /// The variant with geometric stiffening (`true`) or without (the declaration itself). A
    /// body that does not declare `stiffening: geometric;` is refused at integration.
    pub fn with_stiffening(mut self, stiffened: bool) -> Self {
        self.stiffened = stiffened;
        self
    }

    /// Registry and type names of the module this declaration generates.
    pub fn naming(&self) -> Naming {
        let base = module_name(&self.source.path);
        let (mut module, mut type_name) = match self.modes {
            Some(k) => (format!("{base}_n{k}"), format!("{}N{k}", self.spec.name)),
            None => (base.clone(), self.spec.name.clone()),
        };
        if self.stiffened {
            module.push_str("_stiff");
            type_name.push_str("Stiff");
        }
        Naming {
            module,
            base,
            type_name,
            source: self.source.path.display().to_string(),
            stiffened: self.stiffened,
        }
    }

    /// Body integrals by quadrature (every out-of-range value at once).
    pub fn integrate(self) -> Result<Integrated, BuildError> {
        if self.spec.motion != Motion::Planar {
            return Err(SourceError::single(
                &self.source.path,
                &self.source.text,
                self.spec.name_span,
                "spatial bodies are not generated yet",
            )
            .into());
        }
        let mut integrals = match (self.modes, self.spec.reference) {
            (Some(k), Some(r)) if r.modes == k => {
                crate::body::integrate(&self.spec.with_modes(k), &self.source.text)
                    .map_err(|e| in_reference(e, r))?
            }
            (Some(k), _) => crate::body::integrate_variant(&self.spec, k, &self.source.text)?,
            (None, _) => crate::body::integrate(&self.spec, &self.source.text)?,
        };
        if self.stiffened {
            let at = self.spec.stiffening.unwrap_or(self.spec.name_span);
            let refuse = |message: &str| -> BuildError {
                SourceError::single(&self.source.path, &self.source.text, at, message).into()
            };
            if self.spec.stiffening.is_none() {
                return Err(refuse(
                    "a stiffened variant was asked for, but the body does not declare \
                     `stiffening: geometric;`",
                ));
            }
            integrals.foreshortening = Some(integrals.foreshortening().map_err(|m| refuse(&m))?);
        }
        Ok(Integrated {
            parsed: self,
            integrals,
        })
    }
}

impl Integrated {
    /// Lagrange's equations, the perturbation split and the structured solves.
    pub fn derive(self) -> Result<Derived, BuildError> {
        let names: Vec<String> = self
            .integrals
            .loads
            .iter()
            .map(|l| l.name.clone())
            .collect();
        let model = crate::lagrange::derive_planar(&self.integrals, &names).map_err(|message| {
            BuildError::Derive {
                path: self.parsed.source.path.clone(),
                message,
            }
        })?;
        Ok(Derived {
            integrated: self,
            model,
        })
    }
}

impl Derived {
    /// The declaration.
    pub fn spec(&self) -> &BodySpec {
        &self.integrated.parsed.spec
    }

    /// The body integrals.
    pub fn integrals(&self) -> &BodyIntegrals {
        &self.integrated.integrals
    }

    /// The derived equations as readable text (what `quasiflex expand` prints first).
    pub fn describe(&self) -> String {
        crate::generate::describe_planar(&self.model, self.integrals())
    }

    /// The generated module: equations, constants and runtime glue.
    pub fn emit(&self) -> Result<Emitted, BuildError> {
        self.emit_orders(self.integrated.parsed.spec.orders)
    }

    /// [`Derived::emit`] with `orders` in place of the ones the `.body` declares.
    pub fn emit_orders(&self, orders: Orders) -> Result<Emitted, BuildError> {
        let parsed = &self.integrated.parsed;
        let (path, text) = (&parsed.source.path, &parsed.source.text);
        let body = self.integrals();
        let naming = parsed.naming();
        let header = vec![
            format!(
                "@generated by quasiflex-codegen {} from {} (source fnv1a {:016x}). Do not edit.",
                env!("CARGO_PKG_VERSION"),
                path.display(),
                fnv1a(text.as_bytes())
            ),
            format!(
                "Body `{}`: {} elastic modes{}{}, {} loads.",
                parsed.spec.name,
                body.n_modes,
                if parsed.modes.is_some() {
                    " (a mode-count variant)"
                } else {
                    ""
                },
                if parsed.stiffened {
                    ", geometric stiffening"
                } else {
                    ""
                },
                body.loads.len()
            ),
        ];
        let g = crate::generate::emit_planar(&self.model, body, &header, &naming, orders).map_err(
            |source| BuildError::Emit {
                path: path.clone(),
                source,
            },
        )?;
        Ok(Emitted {
            naming,
            code: g.code,
            ops: g.total,
            functions: g.functions,
        })
    }
}

/// An error of the reference's integrals, each message saying so (the spans point at the
/// body's own declaration).
fn in_reference(mut e: SourceError, r: crate::spec::Reference) -> SourceError {
    for d in &mut e.diagnostics {
        d.message = format!(
            "in the reference with {} modes (at {}:{}): {}",
            r.modes, r.span.line, r.span.column, d.message
        );
    }
    e
}

/// The whole pipeline up to the derived equations, for one body file (or its variant with
/// `modes` modes).
pub fn derive(source: Source, modes: Option<usize>) -> Result<Derived, BuildError> {
    source.parse()?.with_modes(modes).integrate()?.derive()
}

/// [`derive`] for the variant with geometric stiffening.
pub fn derive_stiffened(source: Source, modes: Option<usize>) -> Result<Derived, BuildError> {
    source
        .parse()?
        .with_modes(modes)
        .with_stiffening(true)
        .integrate()?
        .derive()
}

/// The spatial path through the same stages: a `motion: spatial;` declaration, its variant
/// with `modes` modes per field (`None`: as declared), integrals, derivation and the module.
#[derive(Debug)]
pub struct SpatialDerived {
    pub source: Source,
    pub spec: SpatialBodySpec,
    pub modes: Option<usize>,
    pub integrals: SpatialIntegrals,
    pub model: SpatialModel,
}

impl Source {
    /// Parses a declaration of either motion kind.
    pub fn parse_declared(&self) -> Result<Declared, BuildError> {
        Ok(crate::dsl::parse_declared(&self.path, &self.text)?)
    }
}

/// Integrates and derives a spatial declaration (or its variant with `modes` per field).
pub fn derive_spatial(
    source: Source,
    spec: SpatialBodySpec,
    modes: Option<usize>,
) -> Result<SpatialDerived, BuildError> {
    let variant = match modes {
        Some(k) => spec.with_modes(k),
        None => spec.clone(),
    };
    let integrals = crate::body::integrate_spatial(&variant, &source.text).map_err(|mut e| {
        if let (Some(k), Some(r)) = (modes, spec.reference)
            && r.modes == k
        {
            return in_reference(e, r);
        }
        if let Some(k) = modes {
            for d in &mut e.diagnostics {
                d.message = format!("in the variant with {k} modes: {}", d.message);
            }
        }
        e
    })?;
    let names: Vec<String> = integrals.loads.iter().map(|l| l.name.clone()).collect();
    let model = crate::lagrange::derive_spatial(&integrals, &names).map_err(|message| {
        BuildError::Derive {
            path: source.path.clone(),
            message,
        }
    })?;
    Ok(SpatialDerived {
        source,
        spec,
        modes,
        integrals,
        model,
    })
}

impl SpatialDerived {
    /// Registry and type names, as for planar bodies (`<stem>_n<k>`, `<Name>N<k>`).
    pub fn naming(&self) -> Naming {
        let base = module_name(&self.source.path);
        let (module, type_name) = match self.modes {
            Some(k) => (format!("{base}_n{k}"), format!("{}N{k}", self.spec.name)),
            None => (base.clone(), self.spec.name.clone()),
        };
        Naming {
            module,
            base,
            type_name,
            source: self.source.path.display().to_string(),
            stiffened: false,
        }
    }

    /// The generated module.
    pub fn emit(&self) -> Result<Emitted, BuildError> {
        self.emit_orders(self.spec.orders)
    }

    /// [`SpatialDerived::emit`] with `orders` in place of the ones the `.body` declares.
    pub fn emit_orders(&self, orders: Orders) -> Result<Emitted, BuildError> {
        let naming = self.naming();
        let mut header = vec![
            format!(
                "@generated by quasiflex-codegen {} from {} (source fnv1a {:016x}). Do not edit.",
                env!("CARGO_PKG_VERSION"),
                self.source.path.display(),
                fnv1a(self.source.text.as_bytes())
            ),
            format!(
                "Spatial body `{}`: {} elastic coordinates{}, {} loads.",
                self.spec.name,
                self.integrals.n_modes,
                if self.modes.is_some() {
                    " (a mode-count variant)"
                } else {
                    ""
                },
                self.integrals.loads.len()
            ),
        ];
        for t in &self.integrals.tables {
            header.push(format!(
                "Appendage `{}` from the modal table {} (fnv1a {:016x}).",
                t.appendage,
                t.path.display(),
                t.fnv1a
            ));
        }
        let g =
            crate::generate::emit_spatial(&self.model, &self.integrals, &header, &naming, orders)
                .map_err(|source| BuildError::Emit {
                path: self.source.path.clone(),
                source,
            })?;
        Ok(Emitted {
            naming,
            code: g.code,
            ops: g.total,
            functions: g.functions,
        })
    }
}
