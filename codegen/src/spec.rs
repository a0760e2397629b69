//! The declared body, as the DSL parser hands it on: names, numbers and expressions with the
//! source spans kept, so that every later stage (validation, quadrature) can point at the line
//! and column a problem comes from. Nothing here is evaluated or checked beyond syntax.

use std::path::PathBuf;

/// Largest number of modes a field may declare, in the file or through a variant: the one
/// limit shared by the parser, the variants and the integrals (generated matrices grow as
/// modes squared, the stiffness quadrature as modes cubed).
pub const MAX_MODES: usize = 64;

/// A place in a `.body` file: byte range (for excerpts) and 1-based line and column (for the
/// `file:line:col` prefix).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SrcSpan {
    pub start: usize,
    pub end: usize,
    pub line: usize,
    pub column: usize,
}

/// A scalar expression of the DSL: numbers, parameter names, the line coordinate, `+ - * /`,
/// unary minus, calls of known functions, and derivatives of a declared field (in
/// `strain_energy` only).
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarExpr {
    Num(f64, SrcSpan),
    /// A parameter or the line coordinate.
    Name(String, SrcSpan),
    Neg(Box<ScalarExpr>, SrcSpan),
    Bin(BinOp, Box<ScalarExpr>, Box<ScalarExpr>, SrcSpan),
    /// `sin`, `cos`, `sqrt`, `exp`, `powi(e, k)` (k an integer literal).
    Call(Func, Vec<ScalarExpr>, SrcSpan),
    /// `w` (order 0), `dx(w)` (1), `dx2(w)` (2): a field's value or x-derivative at the station.
    FieldDeriv {
        field: String,
        order: u8,
        span: SrcSpan,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    Sin,
    Cos,
    Sqrt,
    Exp,
    /// `powi(base, k)`: the second argument is an integer literal.
    Powi,
}

impl ScalarExpr {
    pub fn span(&self) -> SrcSpan {
        match self {
            ScalarExpr::Num(_, s)
            | ScalarExpr::Name(_, s)
            | ScalarExpr::Neg(_, s)
            | ScalarExpr::Bin(_, _, _, s)
            | ScalarExpr::Call(_, _, s) => *s,
            ScalarExpr::FieldDeriv { span, .. } => *span,
        }
    }
}

/// Rigid motion the body is declared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// Rigid coordinates Rx, Ry, theta (rotation about z); transverse fields along body y.
    Planar,
    /// Rigid coordinates R (3) and a unit quaternion (4); declared as a [`SpatialBodySpec`].
    Spatial,
}

/// Where the body-frame origin o sits.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// At the mass centre of the undeformed body (the line coordinate is shifted so).
    MassCenter,
    /// At the station `x = value` of the line coordinate (`origin: at(x = 0.0);`).
    At(ScalarExpr),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: String,
    /// May refer to earlier parameters.
    pub value: ScalarExpr,
    pub span: SrcSpan,
}

/// `line x in a .. b;`: a line body along body x, with its material coordinate named `var`.
#[derive(Clone, Debug, PartialEq)]
pub struct LineDomain {
    pub var: String,
    pub start: ScalarExpr,
    pub end: ScalarExpr,
    pub span: SrcSpan,
}

/// Families of admissible functions for a transverse field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// Elastic eigenfunctions of the uniform free-free beam on the line, mass-normalised.
    FreeFreeBeam { modes: usize },
    /// Eigenfunctions of the uniform beam clamped at the line's start, mass-normalised.
    ClampedFreeBeam { modes: usize },
    /// xi^2, ..., xi^(modes+1) with xi = (x - start)/(end - start); not normalised.
    Polynomial { modes: usize },
    /// `sin((2k − 1) π ξ / 2)`, k = 1..=modes, ξ = (x − start)/(end − start): the fixed–free
    /// rod's (torsion, axial) eigenfunctions of a uniform rod, not normalised.
    ClampedFreeRod { modes: usize },
    /// `table` / `table(modes = k)`: the first `k` (`None`: every) mode column of the field's
    /// kind in its appendage's `modal_table`, used as given (not normalised). Spatial
    /// appendages only.
    Table { modes: Option<usize> },
}

impl Family {
    /// The number of functions; for `table` without a count, 0 (the table decides, at
    /// integration).
    pub fn modes(&self) -> usize {
        match *self {
            Family::FreeFreeBeam { modes }
            | Family::ClampedFreeBeam { modes }
            | Family::Polynomial { modes }
            | Family::ClampedFreeRod { modes } => modes,
            Family::Table { modes } => modes.unwrap_or(0),
        }
    }

    /// The same family with `modes` admissible functions.
    pub fn with_modes(self, modes: usize) -> Family {
        match self {
            Family::FreeFreeBeam { .. } => Family::FreeFreeBeam { modes },
            Family::ClampedFreeBeam { .. } => Family::ClampedFreeBeam { modes },
            Family::Polynomial { .. } => Family::Polynomial { modes },
            Family::ClampedFreeRod { .. } => Family::ClampedFreeRod { modes },
            Family::Table { .. } => Family::Table { modes: Some(modes) },
        }
    }
}

/// What a field's coordinate moves: the line transversally along a body axis, the section
/// about the line's axis (torsion), or the line along its axis (axial).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FieldKind {
    /// `transverse(y)`: displacement along body `direction`.
    #[default]
    Transverse,
    /// `torsion`: rotation of the section about the line's axis (spatial appendages).
    Torsion,
    /// `axial`: displacement along the line's axis (spatial appendages).
    Axial,
}

/// `field w: transverse(y) = free_free_beam(modes = 4);`
#[derive(Clone, Debug, PartialEq)]
pub struct FieldSpec {
    pub name: String,
    /// The transverse direction; for torsion and axial fields the line's axis.
    pub direction: Axis,
    pub family: Family,
    pub span: SrcSpan,
    /// Transverse for every planar field.
    pub kind: FieldKind,
}

/// `hub { mass = .., inertia = .. }`: a rigid hub attached at the origin's station.
#[derive(Clone, Debug, PartialEq)]
pub struct Hub {
    pub mass: ScalarExpr,
    /// Rotary inertia about the hub's own axis (z for planar motion).
    pub inertia: ScalarExpr,
    pub span: SrcSpan,
}

/// `mass tip: point(mass = 0.5) at x = L;`: a point mass on the line at the material station
/// `at`, moving with the line there (X = at − x_o, displaced by Σφ_i(at)q_i). It has no rotary
/// inertia: one at a station would turn with the element (θ + Σφ_i'q_i), which the derivation
/// does not model (the hub's does not need it: it sits where the frame is attached).
#[derive(Clone, Debug, PartialEq)]
pub struct PointMass {
    pub name: String,
    pub mass: ScalarExpr,
    pub at: ScalarExpr,
    pub span: SrcSpan,
}

/// Direction of a point force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceDir {
    /// Follower force along body x / y (turns with the body frame).
    BodyX,
    BodyY,
    /// Force of fixed inertial direction X / Y.
    InertialX,
    InertialY,
    /// Spatial bodies only: follower force along body z, fixed inertial direction Z.
    BodyZ,
    InertialZ,
}

impl ForceDir {
    /// `(inertial, axis)`: whether the direction is fixed in the inertial frame, and which
    /// axis of its frame it is.
    pub fn parts(self) -> (bool, Axis) {
        match self {
            ForceDir::BodyX => (false, Axis::X),
            ForceDir::BodyY => (false, Axis::Y),
            ForceDir::BodyZ => (false, Axis::Z),
            ForceDir::InertialX => (true, Axis::X),
            ForceDir::InertialY => (true, Axis::Y),
            ForceDir::InertialZ => (true, Axis::Z),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum LoadKind {
    /// A couple about `axis`: on the body as a whole (`at: None`, no modal load), or applied at
    /// the material station `at`, where it also does work on the local rotation of the
    /// element (theory §3.2: `Q_i = φ_i'(x_P) τ` for in-plane bending).
    Torque { axis: Axis, at: Option<ScalarExpr> },
    /// A point force at the material station `at` (line coordinate); on a spatial body, of
    /// the appendage `on` (`force(body_z) at right(s = L)`).
    Force {
        dir: ForceDir,
        at: ScalarExpr,
        on: Option<(String, SrcSpan)>,
    },
    /// Spatial bodies only: uniform gravity `u · dir` on every mass of the body (`dir` an
    /// inertial direction), `gravity(inertial_z)`, magnitude in m/s².
    Gravity { dir: ForceDir },
}

/// `load name: torque(z);` or `load name: force(body_y) at x = L;`. Its magnitude is an input
/// of the generated functions (`u[k]`, in declaration order).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadSpec {
    pub name: String,
    pub kind: LoadKind,
    pub span: SrcSpan,
}

/// A body as declared in a `.body` file.
#[derive(Clone, Debug, PartialEq)]
pub struct BodySpec {
    pub name: String,
    pub name_span: SrcSpan,
    /// The path the file was read from, as given to the parser (used in generated headers).
    pub path: PathBuf,
    pub motion: Motion,
    pub origin: Origin,
    pub params: Vec<Param>,
    pub line: LineDomain,
    pub mass_per_length: ScalarExpr,
    pub fields: Vec<FieldSpec>,
    pub strain_energy: ScalarExpr,
    pub hub: Option<Hub>,
    /// Point masses in declaration order (names unique).
    pub point_masses: Vec<PointMass>,
    pub loads: Vec<LoadSpec>,
    /// Mode counts of the variants to generate besides the body itself (`variants: modes =
    /// [1, 2, 8];`): each in 1..=[`MAX_MODES`] and distinct; one equal to the body's own count
    /// is the body itself (the builder skips it). Empty when the item is absent.
    pub mode_variants: Vec<usize>,
    /// Where the `variants` item is (for errors about one variant), when given.
    pub mode_variants_span: Option<SrcSpan>,
    /// `orders: [..];`: the orders generated (all of them when the item is absent).
    pub orders: Orders,
    /// Where the `orders` item is, when given.
    pub orders_span: Option<SrcSpan>,
    /// `reference: modes = 32;`: one more module, `<stem>_n32`, with only the full model (the
    /// truncation reference of the other mode counts).
    pub reference: Option<Reference>,
    /// `stiffening: geometric;`: every module is also generated with geometric stiffening
    /// (theory §6.1), as `<module>_stiff`. Where the item is, when given.
    pub stiffening: Option<SrcSpan>,
}

impl BodySpec {
    /// The same body with every field's mode count set to `modes` (one variant). Everything
    /// else is kept, `mode_variants` included; `modes` is not checked here (the integrals
    /// refuse more than [`MAX_MODES`] at the field).
    pub fn with_modes(&self, modes: usize) -> BodySpec {
        let mut spec = self.clone();
        for f in &mut spec.fields {
            f.family = f.family.with_modes(modes);
        }
        spec
    }
}

/// `hub(mass = .., center = [..], inertia = [[..], [..], [..]])` of a spatial body: a rigid
/// part with its mass, its centre and its inertia tensor about that centre (declared
/// coordinates, symmetric).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialHub {
    pub mass: ScalarExpr,
    pub center: [ScalarExpr; 3],
    pub inertia: [[ScalarExpr; 3]; 3],
    pub span: SrcSpan,
}

/// `appendage right { root = [..]; direction = x; line s in 0.0 .. L; mass_per_length = ..;
/// polar_mass_moment = ..; field ..; strain_energy = ..; }`: a straight line body whose material
/// point at coordinate `s` sits at `root + (s − line.start) · direction` in declared coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Appendage {
    pub name: String,
    pub name_span: SrcSpan,
    pub root: [ScalarExpr; 3],
    /// The line's axis: a body axis and its sign (`direction = -x;` is `(X, -1.0)`).
    pub direction: (Axis, f64),
    pub line: LineDomain,
    pub mass_per_length: ScalarExpr,
    /// Polar mass moment of the section about the line's axis, kg m (theory §2.5); required by
    /// a torsion field, zero when absent.
    pub polar_mass_moment: Option<ScalarExpr>,
    /// Transverse fields along the two body axes across the line, torsion, axial.
    pub fields: Vec<FieldSpec>,
    pub strain_energy: ScalarExpr,
    /// `modal_table = "tables/appendage.csv";`: the masses, shapes and stiffness come from a
    /// modal table (`body::table`) and every field is `table`. The analytic items are then
    /// refused by the parser, and `mass_per_length` and `strain_energy` hold `0.0` at the
    /// table's path, which nothing reads (`polar_mass_moment` is `None`).
    pub modal_table: Option<ModalTableRef>,
    pub span: SrcSpan,
}

/// A modal table as named in the `.body` file.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalTableRef {
    /// The path as written, relative to the `.body` file's folder (or absolute).
    pub path: String,
    /// The string literal.
    pub span: SrcSpan,
}

impl ModalTableRef {
    /// The file it names, for a `.body` file at `body_path`: relative to that file's folder,
    /// with `..` after a named folder folded away (`bodies/variants/../tables/a.csv` is
    /// `bodies/tables/a.csv`).
    pub fn resolve(&self, body_path: &std::path::Path) -> PathBuf {
        use std::path::Component;
        let joined = body_path
            .parent()
            .unwrap_or(std::path::Path::new(""))
            .join(&self.path);
        let mut out: Vec<Component> = Vec::new();
        for c in joined.components() {
            match (c, out.last()) {
                (Component::CurDir, _) => {}
                (Component::ParentDir, Some(Component::Normal(_))) => {
                    out.pop();
                }
                _ => out.push(c),
            }
        }
        out.iter().collect()
    }
}

/// A body declared with `motion: spatial;`: an optional rigid hub and one or more appendages,
/// all positions in declared coordinates; the body frame's origin sits at `origin` (default
/// the declared origin), so the frame-fixed coordinates of a point are `declared − origin`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialBodySpec {
    pub name: String,
    pub name_span: SrcSpan,
    pub path: PathBuf,
    pub params: Vec<Param>,
    /// `origin: at([x, y, z]);`, when given.
    pub origin: Option<[ScalarExpr; 3]>,
    pub hub: Option<SpatialHub>,
    /// In declaration order: the elastic coordinates are numbered appendage by appendage,
    /// field by field within one, mode by mode within a field.
    pub appendages: Vec<Appendage>,
    pub loads: Vec<LoadSpec>,
    /// As [`BodySpec::mode_variants`]: every field of every appendage gets the count.
    pub mode_variants: Vec<usize>,
    pub mode_variants_span: Option<SrcSpan>,
    /// As [`BodySpec::orders`].
    pub orders: Orders,
    pub orders_span: Option<SrcSpan>,
    /// As [`BodySpec::reference`]: every field of every appendage gets the count.
    pub reference: Option<Reference>,
}

impl SpatialBodySpec {
    /// The modal tables its appendages read, resolved against its file's folder, in
    /// declaration order (what the build reruns on besides the `.body` file).
    pub fn tables(&self) -> Vec<PathBuf> {
        self.appendages
            .iter()
            .filter_map(|a| a.modal_table.as_ref().map(|t| t.resolve(&self.path)))
            .collect()
    }

    /// The same body with every field's mode count set to `modes`.
    pub fn with_modes(&self, modes: usize) -> SpatialBodySpec {
        let mut spec = self.clone();
        for ap in &mut spec.appendages {
            for f in &mut ap.fields {
                f.family = f.family.with_modes(modes);
            }
        }
        spec
    }
}

/// `reference: modes = N;`: a mode count larger than the body's own and every variant's (checked
/// by the parser), generated with the full model only ([`Orders::FULL`]): what the chart and the
/// planner measure the other mode counts' truncation against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reference {
    pub modes: usize,
    /// The item, from `reference` to the number.
    pub span: SrcSpan,
}

/// Which orders of the equations a module holds (`orders: [zero, first];` in a `.body`). The
/// glue implements the runtime's model traits for the orders present; `Body::simulate` of an
/// absent model is `SimulateError::NotGenerated`, and `Body::generated` tells which exist.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Orders {
    /// The zero order: the rigid model, and the operating point of the first order.
    pub zero: bool,
    /// The first order (with the zero order: the perturbation model).
    pub first: bool,
    /// The full nonlinear model (quasi and inertial coordinates, Schur solve, Jacobian).
    pub full: bool,
}

impl Orders {
    pub const ALL: Orders = Orders {
        zero: true,
        first: true,
        full: true,
    };

    /// The full model alone (a [`Reference`]'s module).
    pub const FULL: Orders = Orders {
        zero: false,
        first: false,
        full: true,
    };

    /// `zero, first` as written in an `orders:` item (for messages).
    pub fn list(&self) -> String {
        let names: Vec<&str> = [
            (self.zero, "zero"),
            (self.first, "first"),
            (self.full, "full"),
        ]
        .into_iter()
        .filter_map(|(on, n)| on.then_some(n))
        .collect();
        names.join(", ")
    }

    /// `zero`, `first`, `full` separated by commas; the first order needs the zero order.
    pub fn parse(list: &str) -> Result<Orders, String> {
        let mut o = Orders {
            zero: false,
            first: false,
            full: false,
        };
        for w in list.split(',').map(str::trim) {
            match w {
                "zero" => o.zero = true,
                "first" => o.first = true,
                "full" => o.full = true,
                _ => {
                    return Err(format!(
                        "unknown order `{w}`; expected `zero`, `first` or `full`"
                    ));
                }
            }
        }
        if o.first && !o.zero {
            return Err(
                "the first order is taken about the zero-order motion: list `zero` too".into(),
            );
        }
        if !(o.zero || o.full) {
            return Err("no order selected".into());
        }
        Ok(o)
    }
}

/// A parsed `.body` file of either motion kind.
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per file, moved once
pub enum Declared {
    Planar(BodySpec),
    Spatial(SpatialBodySpec),
}
