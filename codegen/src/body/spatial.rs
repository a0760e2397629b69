//! Body integrals of a spatial body (theory §2.1, 2.5): a rigid hub with a full inertia tensor
//! and straight appendages, each a line along a body axis with transverse fields along the two
//! axes across it, torsion about it and axial motion along it. Every appendage is sampled by
//! composite Gauss–Legendre quadrature into mass points (`s0`, mass, the translational mode
//! value of each elastic coordinate) and rotary points (the section's polar mass moment about
//! the line's axis and the torsion value of each coordinate); the integrals the derivation
//! needs are moments over those points, `∫ X^a Y^b Z^c Π φ_k dm` and `∫ D^a Π ψ_k dJ_p`, with
//! the hub's exact moments added.
// Index loops over modes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use super::eval::{Diags, EvalError, Scope, diag, eval, negative_hint, shown};
use super::integrate::on_line;
use super::strain::not_positive_definite;
use super::table::{self, ModalTable, TableStiffness};
use super::{QUADRATIC_TOL, STRUCTURAL_ZERO, quadrature_plan};
use crate::error::SourceError;
use crate::modes::{ModeSet, ModeValues};
use crate::quadrature::GaussLegendre;
use crate::spec::{
    Appendage, Axis, Family, FieldKind, LoadKind, MAX_MODES, ModalTableRef, ScalarExpr,
    SpatialBodySpec,
};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A mass point of an appendage: body-frame position of the undeformed point, its mass, and
/// the value of each elastic coordinate's shape there (`u = Σ phi[k] dir[k] q_k`, with
/// [`SpatialIntegrals::mode_dirs`]; zero for another appendage's coordinates and for torsion).
#[derive(Clone, Debug, PartialEq)]
pub struct SpatialPoint {
    pub s0: [f64; 3],
    pub mass: f64,
    pub phi: Vec<f64>,
}

/// A section's polar mass moment about the line's axis (times its quadrature weight, kg m²)
/// and its torsion `ψ = Σ psi[k] q_k` (theory §2.5: rotary inertia about the beam axis only).
#[derive(Clone, Debug, PartialEq)]
pub struct RotaryPoint {
    pub jp: f64,
    pub axis: [f64; 3],
    pub psi: Vec<f64>,
}

/// The hub: mass, centre (body frame) and inertia tensor about its centre.
#[derive(Clone, Debug, PartialEq)]
pub struct RigidHub {
    pub mass: f64,
    pub center: [f64; 3],
    pub inertia: [[f64; 3]; 3],
}

/// One field of an appendage as integrated.
#[derive(Clone, Debug)]
pub struct FieldInfo {
    pub name: String,
    pub kind: FieldKind,
    /// The body-frame direction of the displacement (the line's axis for torsion: the axis
    /// of the section's rotation).
    pub dir: [f64; 3],
    /// Its elastic coordinates.
    pub coords: Range<usize>,
    /// The shapes as integrated (line coordinate), beam modes mass-normalised.
    pub modes: ModeSet,
}

/// An appendage as integrated.
#[derive(Clone, Debug)]
pub struct AppendageInfo {
    pub name: String,
    /// Body-frame position of the line's start and the line's unit axis.
    pub root: [f64; 3],
    pub axis: [f64; 3],
    /// The line `[a, b]` in its own coordinate.
    pub line: (f64, f64),
    pub fields: Vec<FieldInfo>,
}

impl AppendageInfo {
    /// Body-frame position of the undeformed point at line coordinate `s`.
    pub fn point(&self, s: f64) -> [f64; 3] {
        let t = s - self.line.0;
        [0, 1, 2].map(|c| self.root[c] + t * self.axis[c])
    }

    /// `(translational φ_k, torsional ψ_k)` of every elastic coordinate (`n` of them) at `s`.
    pub fn shapes(&self, s: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let (mut phi, mut psi) = (vec![0.0; n], vec![0.0; n]);
        for f in &self.fields {
            let v = f.modes.eval(s);
            let slot = if f.kind == FieldKind::Torsion {
                &mut psi
            } else {
                &mut phi
            };
            for (k, val) in f.coords.clone().zip(v.phi) {
                slot[k] = val;
            }
        }
        (phi, psi)
    }
}

/// What a declared load of a spatial body needs.
#[derive(Clone, Debug, PartialEq)]
pub enum SpatialLoadKind {
    /// A couple `u · axis` on the body frame (body components).
    Torque { axis: [f64; 3] },
    /// A point force `u · dir` (body components, or inertial when `inertial`) at the material
    /// point `s0` of an appendage, whose coordinates' shapes there are `phi`.
    Force {
        inertial: bool,
        dir: [f64; 3],
        s0: [f64; 3],
        phi: Vec<f64>,
    },
    /// Uniform gravity `u · dir`, inertial components, on every mass.
    Gravity { dir: [f64; 3] },
}

#[derive(Clone, Debug, PartialEq)]
pub struct SpatialLoad {
    pub name: String,
    pub kind: SpatialLoadKind,
}

/// The integrals of a spatial body.
#[derive(Clone, Debug)]
pub struct SpatialIntegrals {
    pub name: String,
    pub n_modes: usize,
    pub params: Vec<(String, f64)>,
    pub points: Vec<SpatialPoint>,
    pub rotary: Vec<RotaryPoint>,
    pub hub: Option<RigidHub>,
    /// Body-frame direction of each elastic coordinate's displacement (zero for torsion).
    pub mode_dirs: Vec<[f64; 3]>,
    /// Names of the elastic coordinates, `<field>_<k>`.
    pub coord_names: Vec<String>,
    pub appendages: Vec<AppendageInfo>,
    pub k: Vec<Vec<f64>>,
    pub loads: Vec<SpatialLoad>,
    /// Mass, first moment and inertia tensor about the origin of the undeformed body.
    pub m: f64,
    pub s_o: [f64; 3],
    pub inertia_o: [[f64; 3]; 3],
    /// Modal mass `∫ φ_kφ_l dir_k·dir_l dm + ∫ ψ_kψ_l dJ_p`.
    pub m_qq: Vec<Vec<f64>>,
    /// The modal tables read, in appendage order.
    pub tables: Vec<TableSource>,
}

/// A modal table an appendage was built from: the appendage, the file (as named in messages:
/// relative to where the `.body` path is) and the FNV-1a hash of its bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct TableSource {
    pub appendage: String,
    pub path: PathBuf,
    pub fnv1a: u64,
}

/// Largest distance of any part from the body frame's origin, m.
const MAX_EXTENT: f64 = 1e6;

/// The displacement direction of field `f` on an appendage along `axis`, and its `count`
/// coordinates' directions (torsion's are zero: it turns sections, it does not move points) and
/// names.
fn field_coordinates(
    f: &crate::spec::FieldSpec,
    axis: [f64; 3],
    count: usize,
    mode_dirs: &mut Vec<[f64; 3]>,
    coord_names: &mut Vec<String>,
) -> [f64; 3] {
    let dir = match f.kind {
        FieldKind::Transverse => axis_vec(f.direction),
        FieldKind::Torsion | FieldKind::Axial => axis,
    };
    for i in 0..count {
        mode_dirs.push(if f.kind == FieldKind::Torsion {
            [0.0; 3]
        } else {
            dir
        });
        coord_names.push(format!("{}_{i}", f.name));
    }
    dir
}

fn axis_vec(axis: Axis) -> [f64; 3] {
    match axis {
        Axis::X => [1.0, 0.0, 0.0],
        Axis::Y => [0.0, 1.0, 0.0],
        Axis::Z => [0.0, 0.0, 1.0],
    }
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn with_zero(value: f64, scale: f64) -> f64 {
    if value.abs() <= STRUCTURAL_ZERO * scale {
        0.0
    } else {
        value
    }
}

impl SpatialIntegrals {
    /// `∫ X^e0 Y^e1 Z^e2 Π_{k∈modes} φ_k dm` over the appendages' points and the hub (whose
    /// moments are exact to second degree: `m`, `m c`, `m c cᵀ + ½ tr(J) I − J`). Cancellation
    /// to round-off is an exact zero. `Err` for a hub moment above second degree, which no
    /// kinetic energy needs.
    pub fn moment(&self, e: [u32; 3], modes: &[usize]) -> Result<f64, String> {
        let (mut value, mut scale) = (0.0, 0.0);
        for p in &self.points {
            let mut f = p.mass;
            for c in 0..3 {
                f *= p.s0[c].powi(e[c] as i32);
            }
            for &k in modes {
                f *= p.phi[k];
            }
            value += f;
            scale += f.abs();
        }
        if let (Some(h), true) = (&self.hub, modes.is_empty()) {
            let deg: u32 = e.iter().sum();
            let mut idx = Vec::new();
            for c in 0..3 {
                for _ in 0..e[c] {
                    idx.push(c);
                }
            }
            let f = match deg {
                0 => h.mass,
                1 => h.mass * h.center[idx[0]],
                2 => {
                    let (i, j) = (idx[0], idx[1]);
                    let tr = h.inertia[0][0] + h.inertia[1][1] + h.inertia[2][2];
                    let q = if i == j { 0.5 * tr } else { 0.0 } - h.inertia[i][j];
                    h.mass * h.center[i] * h.center[j] + q
                }
                _ => return Err(format!("a hub moment of degree {deg} is not tabulated")),
            };
            value += f;
            scale += f.abs();
        }
        Ok(with_zero(value, scale))
    }

    /// `∫ D^e0 … Π_{k∈modes} ψ_k dJ_p` over the rotary points (`D` the section's axis).
    pub fn rot_moment(&self, e: [u32; 3], modes: &[usize]) -> f64 {
        let (mut value, mut scale) = (0.0, 0.0);
        for r in &self.rotary {
            let mut f = r.jp;
            for c in 0..3 {
                f *= r.axis[c].powi(e[c] as i32);
            }
            for &k in modes {
                f *= r.psi[k];
            }
            value += f;
            scale += f.abs();
        }
        with_zero(value, scale)
    }

    /// Characteristic length ℓ of the deflection ratio: the longest appendage.
    pub fn length(&self) -> f64 {
        self.appendages
            .iter()
            .map(|a| a.line.1 - a.line.0)
            .fold(0.0, f64::max)
    }
}

/// The Hessian of an appendage's strain-energy density in the `3·nf` slots (w, w', w'') of its
/// `nf` fields at station `s`, by polarisation, with the same quadratic-form checks as the
/// planar one (`e(0) = 0`, `e(2v) = 4e(v)`, `e(g) = ½gᵀHg`).
fn strain_hessian(
    expr: &ScalarExpr,
    base: &Scope,
    names: &[&str],
    s: f64,
) -> Result<Vec<Vec<f64>>, EvalError> {
    let nv = 3 * names.len();
    let e = |v: &[f64]| {
        let fields: Vec<(&str, [f64; 3])> = names
            .iter()
            .enumerate()
            .map(|(f, n)| (*n, [v[3 * f], v[3 * f + 1], v[3 * f + 2]]))
            .collect();
        eval(
            expr,
            &Scope {
                fields: &fields,
                ..base.at(s)
            },
        )
    };
    let unit = |k: usize| {
        let mut v = vec![0.0; nv];
        v[k] = 1.0;
        v
    };
    let e0 = e(&vec![0.0; nv])?;
    let mut eu = Vec::with_capacity(nv);
    for k in 0..nv {
        eu.push(e(&unit(k))?);
    }
    let mut h = vec![vec![0.0; nv]; nv];
    let mut probes: Vec<(Vec<f64>, f64)> = (0..nv).map(|k| (unit(k), eu[k])).collect();
    for k in 0..nv {
        h[k][k] = 2.0 * eu[k];
        for l in k + 1..nv {
            let mut v = unit(k);
            v[l] = 1.0;
            let ev = e(&v)?;
            h[k][l] = ev - eu[k] - eu[l];
            h[l][k] = h[k][l];
            probes.push((v, ev));
        }
    }
    let g: Vec<f64> = (0..nv).map(|k| 0.7 - 0.37 * k as f64).collect();
    let eg = e(&g)?;
    probes.push((g.clone(), eg));
    let scale = probes.iter().fold(0.0f64, |s, (_, ev)| s.max(ev.abs()));
    let tol = QUADRATIC_TOL * scale;
    let mut quadratic = e0.abs() <= tol;
    for (v, ev) in &probes {
        let v2: Vec<f64> = v.iter().map(|x| 2.0 * x).collect();
        quadratic &= (e(&v2)? - 4.0 * ev).abs() <= 4.0 * tol;
    }
    let mut form = 0.0;
    for k in 0..nv {
        for l in 0..nv {
            form += 0.5 * g[k] * h[k][l] * g[l];
        }
    }
    quadratic &= (form - eg).abs() <= 4.0 * tol * nv as f64;
    if quadratic {
        Ok(h)
    } else {
        Err(diag(
            expr.span(),
            format!(
                "strain_energy must be a quadratic form in the fields and their derivatives \
                 (it is not at {} = {}); every term must be a coefficient times a product of \
                 two of them, as in `0.5 * ei * dx2(v) * dx2(v)`",
                base.line_var,
                shown(s)
            ),
        ))
    }
}

fn eval3(d: &mut Diags, e: &[ScalarExpr; 3], sc: &Scope) -> Option<[f64; 3]> {
    let v: Vec<Option<f64>> = e.iter().map(|x| d.take(eval(x, sc))).collect();
    Some([v[0]?, v[1]?, v[2]?])
}

/// Evaluates, checks and integrates a spatial body. Beam families are mass-normalised over
/// their appendage (`∫φ²μ ds = 1`); rod families (torsion, axial) and polynomials are not. An
/// appendage with a modal table (`body::table`) is its nodes: each a mass point (and a rotary
/// point with its polar moment), its shapes the table's values, its stiffness the table's.
/// Tables are read relative to the `.body` file's folder (`spec.path`, itself relative to the
/// working directory). Errors of the body come first; then those of the first table in error,
/// at its own lines and columns.
pub fn integrate_spatial(
    spec: &SpatialBodySpec,
    source: &str,
) -> Result<SpatialIntegrals, SourceError> {
    integrate_spatial_in(spec, source, Path::new(""))
}

/// [`integrate_spatial`] for a `spec.path` relative to `dir` rather than to the working
/// directory (tables are read from `dir`; messages name them as `integrate_spatial` would).
pub fn integrate_spatial_in(
    spec: &SpatialBodySpec,
    source: &str,
    dir: &Path,
) -> Result<SpatialIntegrals, SourceError> {
    let mut d = Diags(SourceError::new(spec.path.clone(), source));
    let mut tabling = Tabling {
        dir,
        body_path: &spec.path,
        errors: Vec::new(),
        sources: Vec::new(),
    };
    let mut params: Vec<(String, f64)> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    for p in &spec.params {
        if params.iter().any(|(n, _)| *n == p.name) || failed.contains(&p.name) {
            d.push(p.span, format!("parameter `{}` is declared twice", p.name));
            continue;
        }
        let sc = Scope {
            failed: &failed,
            ..Scope::constants(&params, "")
        };
        match d.take(eval(&p.value, &sc)) {
            Some(v) => params.push((p.name.clone(), v)),
            None => failed.push(p.name.clone()),
        }
    }
    d.check()?;
    let consts = Scope::constants(&params, "");
    let origin = match &spec.origin {
        Some(o) => eval3(&mut d, o, &consts),
        None => Some([0.0; 3]),
    };

    // The hub: positive mass, a symmetric positive definite tensor obeying the triangle
    // inequality (a real mass distribution).
    let mut hub = None;
    if let Some(h) = &spec.hub {
        let mass = d.take(eval(&h.mass, &consts));
        let center = eval3(&mut d, &h.center, &consts);
        let rows: Vec<Option<[f64; 3]>> = h
            .inertia
            .iter()
            .map(|r| eval3(&mut d, r, &consts))
            .collect();
        if let (Some(m), Some(c), Some(r0), Some(r1), Some(r2), Some(o)) =
            (mass, center, rows[0], rows[1], rows[2], origin)
        {
            let j = [r0, r1, r2];
            if m <= 0.0 {
                d.push(
                    h.mass.span(),
                    format!("the hub mass must be positive (it is {})", shown(m)),
                );
            }
            let mut ok = true;
            for i in 0..3 {
                for k in 0..3 {
                    if (j[i][k] - j[k][i]).abs() > 1e-12 * (j[i][i].abs() + j[k][k].abs()) {
                        ok = false;
                    }
                }
            }
            let pd = super::cholesky(&j.iter().map(|r| r.to_vec()).collect::<Vec<_>>()).is_some();
            let tri = j[0][0] + j[1][1] >= j[2][2] * (1.0 - 1e-12)
                && j[1][1] + j[2][2] >= j[0][0] * (1.0 - 1e-12)
                && j[0][0] + j[2][2] >= j[1][1] * (1.0 - 1e-12);
            if !(ok && pd && tri) {
                d.push(
                    h.span,
                    "the hub's inertia tensor must be symmetric and positive definite, and each \
                     principal moment at most the sum of the other two (a real mass \
                     distribution); give it about the hub's centre in kg m^2",
                );
            }
            hub = Some(RigidHub {
                mass: m,
                center: [0, 1, 2].map(|k| c[k] - o[k]),
                inertia: j,
            });
        }
    }

    let mut n = 0;
    let mut points = Vec::new();
    let mut rotary = Vec::new();
    let mut mode_dirs = Vec::new();
    let mut coord_names = Vec::new();
    let mut k_blocks: Vec<(Range<usize>, Vec<Vec<f64>>)> = Vec::new();
    let mut appendages = Vec::new();
    if spec.appendages.is_empty() {
        d.push(
            spec.name_span,
            "a spatial body needs at least one appendage (`appendage name { .. }`)",
        );
    }
    for ap in &spec.appendages {
        let Some(o) = origin else { break };
        if let Some(info) = appendage(
            &mut d,
            ap,
            &params,
            o,
            &mut n,
            &mut points,
            &mut rotary,
            &mut mode_dirs,
            &mut coord_names,
            &mut k_blocks,
            &mut tabling,
        ) {
            appendages.push(info);
        }
    }
    // Positions far beyond any structure overflow the second moments: refuse them where
    // the frame's origin or the parts are declared.
    let too_far = |p: &[f64; 3]| p.iter().any(|v| v.is_nan() || v.abs() > MAX_EXTENT);
    let far = points.iter().any(|p: &SpatialPoint| too_far(&p.s0))
        || hub.as_ref().is_some_and(|h| too_far(&h.center));
    if far {
        let at = spec.origin.as_ref().map_or(spec.name_span, |o| o[0].span());
        d.push(
            at,
            format!(
                "the body extends beyond {} m from its frame's origin; declare positions in                  metres, with the origin on or near the body",
                shown(MAX_EXTENT)
            ),
        );
    }
    d.check()?;
    if let Some(e) = tabling.errors.into_iter().next() {
        return Err(e);
    }

    // Every point knows every coordinate (zeros off its appendage).
    for p in &mut points {
        p.phi.resize(n, 0.0);
    }
    for r in &mut rotary {
        r.psi.resize(n, 0.0);
    }
    let mut k = vec![vec![0.0; n]; n];
    for (range, block) in &k_blocks {
        for (i, row) in range.clone().zip(block) {
            for (j, v) in range.clone().zip(row) {
                k[i][j] = *v;
            }
        }
    }

    let mut body = SpatialIntegrals {
        name: spec.name.clone(),
        n_modes: n,
        params: params.clone(),
        points,
        rotary,
        hub,
        mode_dirs,
        coord_names,
        appendages,
        k,
        loads: Vec::new(),
        m: 0.0,
        s_o: [0.0; 3],
        inertia_o: [[0.0; 3]; 3],
        m_qq: vec![vec![0.0; n]; n],
        tables: tabling.sources,
    };
    let moment = |b: &SpatialIntegrals, e: [u32; 3]| b.moment(e, &[]).unwrap_or(f64::NAN);
    body.m = moment(&body, [0, 0, 0]);
    body.s_o = [[1, 0, 0], [0, 1, 0], [0, 0, 1]].map(|e| moment(&body, e));
    let mut second = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut e = [0; 3];
            e[i] += 1;
            e[j] += 1;
            second[i][j] = moment(&body, e);
        }
    }
    let tr = second[0][0] + second[1][1] + second[2][2];
    for i in 0..3 {
        for j in 0..3 {
            body.inertia_o[i][j] = if i == j { tr } else { 0.0 } - second[i][j];
        }
    }
    for i in 0..n {
        for j in 0..n {
            let dd = dot3(&body.mode_dirs[i], &body.mode_dirs[j]);
            let t = if dd == 0.0 {
                0.0
            } else {
                dd * body.moment([0; 3], &[i, j]).unwrap_or(f64::NAN)
            };
            body.m_qq[i][j] = t + body.rot_moment([0; 3], &[i, j]);
        }
    }
    if n > 0 && super::cholesky(&body.m_qq).is_none() {
        d.push(
            spec.name_span,
            "the modal mass matrix is not positive definite: a torsion field needs a positive \
             `polar_mass_moment`, and the fields' functions must be independent",
        );
    }

    // Loads.
    for (li, l) in spec.loads.iter().enumerate() {
        if spec.loads[..li].iter().any(|o| o.name == l.name) {
            d.push(l.span, format!("load `{}` is declared twice", l.name));
        }
        let kind = match &l.kind {
            LoadKind::Torque { axis, at: None } => SpatialLoadKind::Torque {
                axis: axis_vec(*axis),
            },
            LoadKind::Torque { at: Some(_), .. } => {
                d.push(
                    l.span,
                    "a spatial body takes couples on the body frame only (no station)",
                );
                continue;
            }
            LoadKind::Gravity { dir } => {
                let (inertial, axis) = dir.parts();
                if !inertial {
                    d.push(l.span, "gravity has an inertial direction (`inertial_z`)");
                }
                SpatialLoadKind::Gravity {
                    dir: axis_vec(axis),
                }
            }
            LoadKind::Force { dir, at, on } => {
                let (inertial, axis) = dir.parts();
                let Some((app, app_span)) = on else {
                    d.push(
                        l.span,
                        "a force on a spatial body acts at an appendage's station: `at name(s = ..)`",
                    );
                    continue;
                };
                let Some(info) = body.appendages.iter().find(|a| &a.name == app) else {
                    d.push(*app_span, format!("no appendage `{app}`"));
                    continue;
                };
                let Some(s) = d.take(eval(at, &consts)) else {
                    continue;
                };
                let Some(s) = on_line(s, info.line.0, info.line.1) else {
                    d.push(
                        at.span(),
                        format!(
                            "the load station {} is not on the appendage's line {} .. {}",
                            shown(s),
                            shown(info.line.0),
                            shown(info.line.1)
                        ),
                    );
                    continue;
                };
                let (phi, _) = info.shapes(s, n);
                SpatialLoadKind::Force {
                    inertial,
                    dir: axis_vec(axis),
                    s0: info.point(s),
                    phi,
                }
            }
        };
        body.loads.push(SpatialLoad {
            name: l.name.clone(),
            kind,
        });
    }
    d.check()?;
    Ok(body)
}

/// One appendage: checks, quadrature points, normalised shapes and its stiffness block.
#[allow(clippy::too_many_arguments)]
fn appendage(
    d: &mut Diags,
    ap: &Appendage,
    params: &[(String, f64)],
    origin: [f64; 3],
    n: &mut usize,
    points: &mut Vec<SpatialPoint>,
    rotary: &mut Vec<RotaryPoint>,
    mode_dirs: &mut Vec<[f64; 3]>,
    coord_names: &mut Vec<String>,
    k_blocks: &mut Vec<(Range<usize>, Vec<Vec<f64>>)>,
    tabling: &mut Tabling,
) -> Option<AppendageInfo> {
    let var = ap.line.var.as_str();
    let consts = Scope::constants(params, var);
    let root = eval3(d, &ap.root, &consts)?;
    let root = [0, 1, 2].map(|c| root[c] - origin[c]);
    let axis = axis_vec(ap.direction.0).map(|v| v * ap.direction.1);
    let a = d.take(eval(&ap.line.start, &consts))?;
    let b = d.take(eval(&ap.line.end, &consts))?;
    if a >= b {
        d.push(
            ap.line.span,
            format!(
                "the line must run from a smaller to a larger value (here {} .. {})",
                shown(a),
                shown(b)
            ),
        );
        return None;
    }
    if ap.fields.is_empty() {
        d.push(
            ap.span,
            format!("appendage `{}` declares no field", ap.name),
        );
        return None;
    }
    let mut order = 8;
    let mut panels = 8;
    for f in &ap.fields {
        let all_of_table = f.family == Family::Table { modes: None };
        if !all_of_table && (f.family.modes() == 0 || f.family.modes() > MAX_MODES) {
            d.push(f.span, format!("a field takes 1 to {MAX_MODES} modes"));
            return None;
        }
        if f.kind == FieldKind::Transverse && axis_vec(f.direction) == axis.map(f64::abs) {
            d.push(
                f.span,
                "a transverse field moves the line across its axis; choose a body axis \
                 perpendicular to the appendage's direction",
            );
            return None;
        }
        let (o, p) = quadrature_plan(f.family);
        order = order.max(o);
        panels = panels.max(p);
    }
    if let Some(t) = &ap.modal_table {
        let out = Parts {
            n,
            points,
            rotary,
            mode_dirs,
            coord_names,
            k_blocks,
        };
        return table_appendage(d, tabling, ap, t, root, axis, (a, b), out);
    }
    let (mass_per_length, polar_mass_moment, strain_energy) = (
        &ap.mass_per_length,
        &ap.polar_mass_moment,
        &ap.strain_energy,
    );
    let rule = GaussLegendre::new(order).composite(a, b, panels);
    let mut mu = Vec::with_capacity(rule.len());
    let mut jp = Vec::with_capacity(rule.len());
    for &(s, _) in &rule {
        let m = d.take(eval(mass_per_length, &consts.at(s)))?;
        if m <= 0.0 {
            d.push(
                mass_per_length.span(),
                format!(
                    "the mass per length must be positive everywhere on the line (it is {} at \
                     {var} = {}){}",
                    shown(m),
                    shown(s),
                    negative_hint(mass_per_length, params)
                ),
            );
            return None;
        }
        mu.push(m);
        let j = match polar_mass_moment {
            Some(e) => d.take(eval(e, &consts.at(s)))?,
            None => 0.0,
        };
        if j < 0.0 {
            if let Some(e) = polar_mass_moment {
                d.push(
                    e.span(),
                    format!(
                        "the polar mass moment must not be negative (it is {})",
                        shown(j)
                    ),
                );
            }
            return None;
        }
        jp.push(j);
    }

    let first = *n;
    let mut fields = Vec::new();
    let mut field_vals: Vec<Vec<ModeValues>> = Vec::new();
    for f in &ap.fields {
        let mut modes = ModeSet::new(f.family, a, b);
        let nf = modes.len();
        let mut vals: Vec<ModeValues> = rule.iter().map(|(s, _)| modes.eval(*s)).collect();
        if matches!(
            f.family,
            Family::FreeFreeBeam { .. } | Family::ClampedFreeBeam { .. }
        ) && f.kind == FieldKind::Transverse
        {
            let mut norm = vec![0.0; nf];
            for ((v, (_, w)), u) in vals.iter().zip(&rule).zip(&mu) {
                for i in 0..nf {
                    norm[i] += w * u * v.phi[i] * v.phi[i];
                }
            }
            let scales: Vec<f64> = norm.iter().map(|s| 1.0 / s.sqrt()).collect();
            for v in &mut vals {
                for i in 0..nf {
                    v.phi[i] *= scales[i];
                    v.dphi[i] *= scales[i];
                    v.ddphi[i] *= scales[i];
                }
            }
            modes.set_scales(scales);
        }
        let dir = field_coordinates(f, axis, nf, mode_dirs, coord_names);
        fields.push(FieldInfo {
            name: f.name.clone(),
            kind: f.kind,
            dir,
            coords: *n..*n + nf,
            modes,
        });
        field_vals.push(vals);
        *n += nf;
    }
    let na = *n - first;

    // Stiffness: K_ij = Σ w d_iᵀ H d_j, d_i the slots (φ, φ', φ'') of coordinate i's field.
    let names: Vec<&str> = ap.fields.iter().map(|f| f.name.as_str()).collect();
    let mut kb = vec![vec![0.0; na]; na];
    for (pi, &(s, w)) in rule.iter().enumerate() {
        let h = match strain_hessian(strain_energy, &consts, &names, s) {
            Ok(h) => h,
            Err(e) => {
                d.take::<()>(Err(e));
                return None;
            }
        };
        let slots: Vec<(usize, [f64; 3])> = fields
            .iter()
            .enumerate()
            .flat_map(|(fi, f)| {
                let v = &field_vals[fi][pi];
                (0..f.coords.len()).map(move |i| (fi, [v.phi[i], v.dphi[i], v.ddphi[i]]))
            })
            .collect();
        for (i, (fi, di)) in slots.iter().enumerate() {
            for (j, (fj, dj)) in slots.iter().enumerate() {
                let mut kij = 0.0;
                for r in 0..3 {
                    for c in 0..3 {
                        kij += di[r] * h[3 * fi + r][3 * fj + c] * dj[c];
                    }
                }
                kb[i][j] += w * kij;
            }
        }
    }
    for i in 0..na {
        for j in 0..na {
            if i != j && kb[i][j].abs() <= STRUCTURAL_ZERO * (kb[i][i] * kb[j][j]).abs().sqrt() {
                kb[i][j] = 0.0;
            }
        }
    }
    if let Some(why) = not_positive_definite(&kb) {
        d.push(
            strain_energy.span(),
            format!("the strain energy of appendage `{}` {why}", ap.name),
        );
        return None;
    }
    k_blocks.push((first..*n, kb));

    let info = AppendageInfo {
        name: ap.name.clone(),
        root,
        axis,
        line: (a, b),
        fields,
    };
    for (pi, &(s, w)) in rule.iter().enumerate() {
        let mut phi = vec![0.0; *n];
        let mut psi = vec![0.0; *n];
        for (fi, f) in info.fields.iter().enumerate() {
            let slot = if f.kind == FieldKind::Torsion {
                &mut psi
            } else {
                &mut phi
            };
            for (k, v) in f.coords.clone().zip(&field_vals[fi][pi].phi) {
                slot[k] = *v;
            }
        }
        points.push(SpatialPoint {
            s0: info.point(s),
            mass: mu[pi] * w,
            phi,
        });
        if jp[pi] > 0.0 {
            rotary.push(RotaryPoint {
                jp: jp[pi] * w,
                axis,
                psi,
            });
        }
    }
    Some(info)
}

/// Where modal tables are read from, and what reading them gave.
struct Tabling<'a> {
    /// What the `.body` path is relative to.
    dir: &'a Path,
    body_path: &'a Path,
    /// Problems in a table, at its own lines and columns (one error per table).
    errors: Vec<SourceError>,
    sources: Vec<TableSource>,
}

/// What an appendage adds to the body's lists.
struct Parts<'a> {
    n: &'a mut usize,
    points: &'a mut Vec<SpatialPoint>,
    rotary: &'a mut Vec<RotaryPoint>,
    mode_dirs: &'a mut Vec<[f64; 3]>,
    coord_names: &'a mut Vec<String>,
    k_blocks: &'a mut Vec<(Range<usize>, Vec<Vec<f64>>)>,
}

/// Reads and parses the table `t` names; problems go to the body (file) or to `tabling`.
fn read_table(
    d: &mut Diags,
    tabling: &mut Tabling,
    t: &ModalTableRef,
) -> Option<(ModalTable, String, PathBuf)> {
    let path = t.resolve(tabling.body_path);
    let bytes = match std::fs::read(tabling.dir.join(&path)) {
        Ok(b) => b,
        Err(e) => {
            d.push(
                t.span,
                format!(
                    "cannot read the modal table `{}`: {e} (the path is relative to this \
                     file's folder)",
                    path.display()
                ),
            );
            return None;
        }
    };
    if let Some(at) = table::invalid_utf8(&bytes) {
        tabling.errors.push(SourceError::single(
            &path,
            String::from_utf8_lossy(&bytes),
            at,
            "the modal table is not UTF-8 text from here on; export it as plain text (CSV)",
        ));
        return None;
    }
    let text = String::from_utf8(bytes).ok()?;
    match table::parse_table(&path, &text) {
        Ok(tab) => Some((tab, text, path)),
        Err(e) => {
            tabling.errors.push(e);
            None
        }
    }
}

fn axis_name(a: Axis) -> &'static str {
    match a {
        Axis::X => "x",
        Axis::Y => "y",
        Axis::Z => "z",
    }
}

/// An appendage from its modal table: the nodes are its mass and rotary points, each field
/// takes the table's columns of its kind in order, and its stiffness is `diag(ω_k² m_k)` or
/// the table's matrix (restricted to the columns taken).
#[allow(clippy::too_many_arguments)]
fn table_appendage(
    d: &mut Diags,
    tabling: &mut Tabling,
    ap: &Appendage,
    t: &ModalTableRef,
    root: [f64; 3],
    axis: [f64; 3],
    (a, b): (f64, f64),
    out: Parts,
) -> Option<AppendageInfo> {
    let (tab, text, path) = read_table(d, tabling, t)?;
    let mut te = SourceError::new(&path, text.as_str());
    let slack = QUADRATIC_TOL * (b - a);
    let (first, last) = (tab.s[0], tab.s[tab.s.len() - 1]);
    let var = &ap.line.var;
    for (v, end, cell, which) in [
        (first, a, tab.s_cells[0], "first"),
        (last, b, tab.s_cells[tab.s.len() - 1], "last"),
    ] {
        if (v - end).abs() > slack {
            te.push(
                cell,
                format!(
                    "the {which} node is at {var} = {}, but appendage `{}`'s line is {} .. {}: \
                     the nodes must span the line, the first at its start (the root) and the \
                     last at its end",
                    shown(v),
                    ap.name,
                    shown(a),
                    shown(b)
                ),
            );
        }
    }
    let line_axis = ap.direction.0;
    let matches = |kind: FieldKind, dir: Axis, m: &table::TableMode| {
        m.kind.kind == kind && (kind != FieldKind::Transverse || m.kind.axis == dir)
    };
    let mut unmatched = false;
    for (c, m) in tab.modes.iter().enumerate() {
        if m.kind.kind == FieldKind::Transverse && m.kind.axis == line_axis {
            te.push(
                m.header,
                format!(
                    "mode {} is `{}`, along appendage `{}`'s own axis ({}): a displacement \
                     along the line is `axial`",
                    c + 1,
                    m.kind.name(),
                    ap.name,
                    axis_name(line_axis)
                ),
            );
        } else if !ap.fields.iter().any(|f| matches(f.kind, f.direction, m))
            && !tab.modes[..c].iter().any(|o| o.kind == m.kind)
        {
            let decl = match m.kind.kind {
                FieldKind::Transverse => format!("transverse({})", axis_name(m.kind.axis)),
                FieldKind::Torsion => "torsion".into(),
                FieldKind::Axial => "axial".into(),
            };
            d.push(
                t.span,
                format!(
                    "the modal table `{}` has `{}` modes (mode {} at {}:{}), but appendage \
                     `{}` has no field of that kind; add `field NAME: {decl} = table;` to take \
                     them",
                    path.display(),
                    m.kind.name(),
                    c + 1,
                    m.header.line,
                    m.header.column,
                    ap.name
                ),
            );
            unmatched = true;
        }
    }
    if unmatched {
        return None;
    }
    if !te.is_empty() {
        tabling.errors.push(te);
        return None;
    }

    let s: Vec<f64> = tab.s.iter().map(|&v| v.clamp(a, b)).collect();
    let Parts {
        n,
        points,
        rotary,
        mode_dirs,
        coord_names,
        k_blocks,
    } = out;
    let first_coord = *n;
    let mut fields = Vec::new();
    let mut chosen: Vec<usize> = Vec::new();
    let mut short = false;
    for f in &ap.fields {
        let cols: Vec<usize> = (0..tab.modes.len())
            .filter(|&c| matches(f.kind, f.direction, &tab.modes[c]))
            .collect();
        let Family::Table { modes } = f.family else {
            d.push(
                f.span,
                "a field of an appendage with a modal table is `table`",
            );
            return None;
        };
        let what = match f.kind {
            FieldKind::Transverse => format!("transverse_{}", axis_name(f.direction)),
            FieldKind::Torsion => "torsion".into(),
            FieldKind::Axial => "axial".into(),
        };
        let count = modes.unwrap_or(cols.len());
        if cols.is_empty() || count > cols.len() {
            d.push(
                f.span,
                format!(
                    "field `{}` takes {} `{what}` mode(s) from the modal table `{}`, which has \
                     {}; {}",
                    f.name,
                    if modes.is_some() {
                        count.to_string()
                    } else {
                        "the".into()
                    },
                    path.display(),
                    cols.len(),
                    if cols.is_empty() {
                        "add such columns to the table, or remove the field".to_string()
                    } else {
                        format!("ask for at most {}", cols.len())
                    }
                ),
            );
            short = true;
            continue;
        }
        let cols = &cols[..count];
        chosen.extend_from_slice(cols);
        let values: Vec<Vec<f64>> = cols.iter().map(|&c| tab.modes[c].values.clone()).collect();
        let dir = field_coordinates(f, axis, count, mode_dirs, coord_names);
        fields.push(FieldInfo {
            name: f.name.clone(),
            kind: f.kind,
            dir,
            coords: *n..*n + count,
            modes: ModeSet::tabulated(a, b, s.clone(), values),
        });
        *n += count;
    }
    if short {
        return None;
    }
    let na = *n - first_coord;
    let polar = tab.polar.clone().unwrap_or_else(|| vec![0.0; s.len()]);
    let torsion = |c: usize| tab.modes[c].kind.kind == FieldKind::Torsion;
    // Modal mass of column c over the nodes: Σ m_j φ² (torsion: Σ J_j ψ²).
    let modal_mass = |c: usize| {
        let w = if torsion(c) { &polar } else { &tab.mass };
        w.iter()
            .zip(&tab.modes[c].values)
            .map(|(m, v)| m * v * v)
            .sum::<f64>()
    };
    let mut kb = vec![vec![0.0; na]; na];
    match &tab.stiffness {
        TableStiffness::Frequencies(w) => {
            for (i, &c) in chosen.iter().enumerate() {
                let mk = modal_mass(c);
                if mk <= 0.0 {
                    te.push(
                        tab.modes[c].header,
                        format!(
                            "mode {} has no modal mass: its values are zero at every node with \
                             {}",
                            c + 1,
                            if torsion(c) {
                                "a polar mass moment"
                            } else {
                                "mass"
                            }
                        ),
                    );
                }
                kb[i][i] = w[c] * w[c] * mk;
            }
        }
        TableStiffness::Matrix(k) => {
            for (i, &ci) in chosen.iter().enumerate() {
                for (j, &cj) in chosen.iter().enumerate() {
                    kb[i][j] = k[ci][cj];
                }
            }
        }
    }
    if !te.is_empty() {
        tabling.errors.push(te);
        return None;
    }
    k_blocks.push((first_coord..*n, kb));

    let info = AppendageInfo {
        name: ap.name.clone(),
        root,
        axis,
        line: (a, b),
        fields,
    };
    for (j, &sj) in s.iter().enumerate() {
        let mut phi = vec![0.0; *n];
        let mut psi = vec![0.0; *n];
        for (k, &c) in (first_coord..*n).zip(&chosen) {
            let slot = if torsion(c) { &mut psi } else { &mut phi };
            slot[k] = tab.modes[c].values[j];
        }
        if tab.mass[j] > 0.0 {
            points.push(SpatialPoint {
                s0: info.point(sj),
                mass: tab.mass[j],
                phi,
            });
        }
        if polar[j] > 0.0 {
            rotary.push(RotaryPoint {
                jp: polar[j],
                axis,
                psi,
            });
        }
    }
    tabling.sources.push(TableSource {
        appendage: ap.name.clone(),
        path,
        fnv1a: crate::pipeline::fnv1a(text.as_bytes()),
    });
    Some(info)
}
