//! Body integrals of a declared line body by composite Gauss–Legendre quadrature (THEORY 2.1,
//! planar form S1): parameters are evaluated, the body is checked (mass, stations, strain
//! energy, independence of the admissible functions from the rigid motions), and the mass and
//! stiffness integrals are summed over quadrature points that later stages can reuse.
// Index loops over modes read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

use crate::error::{Diagnostic, SourceError};
use crate::modes::{ModeSet, ModeValues};
use crate::quadrature::GaussLegendre;
use crate::spec::{
    Axis, BinOp, BodySpec, Family, FieldSpec, ForceDir, Func, LoadKind, Motion, Origin, ScalarExpr,
    SrcSpan,
};

/// Largest number of modes accepted per field: far beyond what the first-order equations
/// need, and it bounds the quadrature work (≈ 3300 points × n² for K) on absurd input.
pub const MAX_MODES: usize = 100;

/// Relative tolerance of the quadratic-form test on the strain energy (THEORY: e(0) = 0,
/// e(2v) = 4e(v), polarisation consistent) and of station round-off at the line's ends.
const QUADRATIC_TOL: f64 = 1e-12;

/// A Cholesky pivot below this fraction of its diagonal entry counts as singular: the
/// admissible functions are then (nearly) dependent on the rigid-body fields.
const PIVOT_TOL: f64 = 1e-12;

/// Quadrature plan `(order, panels)` for a field of this family: Gauss–Legendre of order 8
/// (polynomials: max(8, n + 3), at most 20) on 4n + 8 equal panels. A panel then spans at
/// most ≈ 0.8 rad of the highest beam mode's wave (βL ≈ (n + ½)π over 4n + 8 panels), so the
/// 8-point rule's error term (h·β)^16/16! is below rounding: the K eigenvalues of 16 and 40
/// free–free modes come out to ~3e-15 relative (contract: 1e-10). The order n + 3 makes
/// ∫X²φ_iφ_j dm exact for polynomial modes on a uniform line; beyond 17 polynomial modes M̂0
/// is numerically singular anyway (Hilbert-like Gram matrix), hence the cap.
pub fn quadrature_plan(family: Family) -> (usize, usize) {
    let n = family.modes();
    let order = match family {
        Family::Polynomial { .. } => (n + 3).clamp(8, 20),
        Family::FreeFreeBeam { .. } | Family::ClampedFreeBeam { .. } => 8,
    };
    (order, 4 * n + 8)
}

/// One mass point of the discretised body: a quadrature point of the line (mass μ·w) or the
/// hub (its mass, at X = 0). `phi`, `dphi`, `ddphi` are φ_i, dφ_i/dx, d²φ_i/dx² there.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadPoint {
    /// Body-frame coordinate X = x − x_o.
    pub x: f64,
    pub mass: f64,
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    pub ddphi: Vec<f64>,
}

/// What a declared load needs from the body.
#[derive(Clone, Debug, PartialEq)]
pub enum LoadPointKind {
    /// A couple about the axis (z for planar bodies); applied at a station `Some((X, φ_i'))`
    /// it also loads the modes through the element's rotation.
    Torque {
        axis: Axis,
        at: Option<(f64, Vec<f64>)>,
    },
    /// A point force at body coordinate `x` (X = station − x_o), with φ_i and dφ_i/dx there.
    Force {
        dir: ForceDir,
        x: f64,
        phi: Vec<f64>,
        dphi: Vec<f64>,
    },
}

/// A declared load, in declaration order (its magnitude is input `u[k]`).
#[derive(Clone, Debug, PartialEq)]
pub struct LoadPoint {
    pub name: String,
    pub kind: LoadPointKind,
}

/// The integrals of a planar line body (THEORY S1), with X = x − x_o the body-frame
/// coordinate along the line and φ_i the admissible functions of the transverse field:
/// m = ∫dm, S_o = ∫X dm, I_o = ∫X² dm + I_hub, Φ̄_i = ∫φ_i dm, Φ̃_i = ∫Xφ_i dm,
/// M_ij = ∫φ_iφ_j dm, K_ij = ∫ d_iᵀ H(x) d_j dx with d_i = (φ_i, φ_i', φ_i'') and H the Hessian
/// of the strain-energy density, so that V = ½qᵀKq. The hub's mass is a point of `points`.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyIntegrals {
    pub name: String,
    pub n_modes: usize,
    /// Parameters in declaration order with their values.
    pub params: Vec<(String, f64)>,
    /// The line [a, b] in line coordinates.
    pub line: (f64, f64),
    /// x_o, the line coordinate of the body-frame origin.
    pub origin_station: f64,
    pub points: Vec<QuadPoint>,
    /// Rotary inertia of the hub about z (already included in `i_o`).
    pub hub_inertia: f64,
    pub m: f64,
    pub s_o: f64,
    pub i_o: f64,
    pub phi_bar: Vec<f64>,
    pub phi_tilde: Vec<f64>,
    pub m_qq: Vec<Vec<f64>>,
    pub k: Vec<Vec<f64>>,
    pub loads: Vec<LoadPoint>,
    /// Body X of the line end b and φ_i(b).
    pub tip: (f64, Vec<f64>),
}

/// Relative size below which an integral that cancels is a structural zero.
pub const STRUCTURAL_ZERO: f64 = 1e-12;

impl BodyIntegrals {
    /// `(∫ X^k Π_{i∈modes} φ_i dm, ∫ |X^k Π φ_i| dm)` over `points` (hub mass included, hub
    /// rotary inertia not). The second value is the scale for deciding that the first is a
    /// structural zero: a value with |value| ≤ 1e-12·scale (cancellation to round-off, as for
    /// the first moments in mean axes) is returned as exactly 0. Repeated indices multiply.
    ///
    /// # Panics
    /// If a mode index is ≥ `n_modes` (a generator bug, not user input).
    pub fn moment(&self, x_power: u32, modes: &[usize]) -> (f64, f64) {
        let (mut value, mut scale) = (0.0, 0.0);
        for p in &self.points {
            let mut f = p.x.powi(x_power as i32);
            for &i in modes {
                f *= p.phi[i];
            }
            value += f * p.mass;
            scale += (f * p.mass).abs();
        }
        if value.abs() <= STRUCTURAL_ZERO * scale {
            value = 0.0;
        }
        (value, scale)
    }
}

// ---------------------------------------------------------------------------------------------
// Evaluation of scalar expressions.

/// Why an expression has no value: a new diagnostic, or a dependence on a parameter that
/// already failed (reported once, at that parameter).
enum EvalError {
    Diag(Diagnostic),
    Poisoned,
}

fn diag(span: SrcSpan, message: impl Into<String>) -> EvalError {
    EvalError::Diag(Diagnostic {
        span,
        message: message.into(),
    })
}

/// What names mean while evaluating one expression.
struct Scope<'a> {
    params: &'a [(String, f64)],
    /// Parameters whose definition failed; uses of them are not reported again.
    failed: &'a [String],
    line_var: &'a str,
    /// The line coordinate's value, where the expression may depend on it.
    line_value: Option<f64>,
    /// The field name and (w, dx(w), dx2(w)), in the strain energy only.
    field: Option<(&'a str, [f64; 3])>,
}

impl<'a> Scope<'a> {
    fn constants(params: &'a [(String, f64)], line_var: &'a str) -> Self {
        Scope {
            params,
            failed: &[],
            line_var,
            line_value: None,
            field: None,
        }
    }

    fn at(&self, x: f64) -> Scope<'a> {
        Scope {
            line_value: Some(x),
            field: None,
            ..*self
        }
    }
}

/// Value of `e`; every intermediate result must be finite (reported at the innermost
/// subexpression that is not).
fn eval(e: &ScalarExpr, sc: &Scope) -> Result<f64, EvalError> {
    let v = match e {
        ScalarExpr::Num(v, _) => *v,
        ScalarExpr::Name(n, span) => {
            if let Some((_, v)) = sc.params.iter().rev().find(|(p, _)| p == n) {
                *v
            } else if n == sc.line_var {
                match sc.line_value {
                    Some(x) => x,
                    None => {
                        return Err(diag(
                            *span,
                            format!(
                                "the line coordinate `{n}` is only available in \
                                 mass_per_length and strain_energy"
                            ),
                        ));
                    }
                }
            } else if sc.failed.iter().any(|f| f == n) {
                return Err(EvalError::Poisoned);
            } else {
                return Err(diag(
                    *span,
                    format!("unknown name `{n}` (parameters must be declared before use)"),
                ));
            }
        }
        ScalarExpr::Neg(a, _) => -eval(a, sc)?,
        ScalarExpr::Bin(op, a, b, _) => {
            let (a, b) = (eval(a, sc)?, eval(b, sc)?);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div => a / b,
            }
        }
        ScalarExpr::Call(f, args, span) => {
            let want = if *f == Func::Powi { 2 } else { 1 };
            if args.len() != want {
                return Err(diag(
                    *span,
                    format!("expected {want} argument(s), found {}", args.len()),
                ));
            }
            let x = eval(&args[0], sc)?;
            match f {
                Func::Sin => x.sin(),
                Func::Cos => x.cos(),
                Func::Sqrt => x.sqrt(),
                Func::Exp => x.exp(),
                Func::Powi => match &args[1] {
                    ScalarExpr::Num(k, _) if k.fract() == 0.0 && k.abs() <= f64::from(i32::MAX) => {
                        x.powi(*k as i32)
                    }
                    other => {
                        return Err(diag(
                            other.span(),
                            "the exponent of `powi` must be an integer literal",
                        ));
                    }
                },
            }
        }
        ScalarExpr::FieldDeriv { field, order, span } => match sc.field {
            None => {
                return Err(diag(
                    *span,
                    "a field and its derivatives may appear only in strain_energy",
                ));
            }
            Some((name, vals)) => {
                if field != name {
                    return Err(diag(
                        *span,
                        format!("unknown field `{field}` (the body declares `{name}`)"),
                    ));
                }
                match vals.get(usize::from(*order)) {
                    Some(v) => *v,
                    None => {
                        return Err(diag(
                            *span,
                            "only w, dx(w) and dx2(w) may appear in strain_energy",
                        ));
                    }
                }
            }
        },
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(diag(
            e.span(),
            format!("this expression evaluates to {v}, not a finite number"),
        ))
    }
}

/// Collects diagnostics of one file; `take` turns the result of an evaluation into an Option.
struct Diags(SourceError);

impl Diags {
    fn push(&mut self, span: SrcSpan, msg: impl Into<String>) {
        self.0.push(span, msg);
    }

    fn take<T>(&mut self, r: Result<T, EvalError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(EvalError::Diag(d)) => {
                self.0.diagnostics.push(d);
                None
            }
            Err(EvalError::Poisoned) => None,
        }
    }

    /// Err with everything collected so far, if anything.
    fn check(&self) -> Result<(), SourceError> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(self.0.clone())
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The strain-energy density as a quadratic form.

/// The 3×3 Hessian H of the strain-energy density e(w, w', w'') at station x, by
/// polarisation: H_kk = 2e(u_k), H_kl = e(u_k + u_l) − e(u_k) − e(u_l). Checks that e really
/// is a quadratic form: e(0) = 0, e(2v) = 4e(v) on every probe and on a generic vector g, and
/// e(g) = ½gᵀHg, each to 1e-12 relative to the largest |e| seen.
fn strain_hessian(
    expr: &ScalarExpr,
    base: &Scope,
    field: &str,
    x: f64,
) -> Result<[[f64; 3]; 3], EvalError> {
    let e = |v: [f64; 3]| {
        eval(
            expr,
            &Scope {
                field: Some((field, v)),
                ..base.at(x)
            },
        )
    };
    let unit = |k: usize| {
        let mut v = [0.0; 3];
        v[k] = 1.0;
        v
    };
    let e0 = e([0.0; 3])?;
    let eu = [e(unit(0))?, e(unit(1))?, e(unit(2))?];
    let mut h = [[0.0; 3]; 3];
    let mut probes: Vec<([f64; 3], f64)> = (0..3).map(|k| (unit(k), eu[k])).collect();
    for k in 0..3 {
        h[k][k] = 2.0 * eu[k];
        for l in k + 1..3 {
            let mut v = unit(k);
            v[l] = 1.0;
            let ev = e(v)?;
            h[k][l] = ev - eu[k] - eu[l];
            h[l][k] = h[k][l];
            probes.push((v, ev));
        }
    }
    let g = [0.7, -1.3, 0.9];
    let eg = e(g)?;
    probes.push((g, eg));
    let scale = probes.iter().fold(0.0f64, |s, (_, ev)| s.max(ev.abs()));
    let tol = QUADRATIC_TOL * scale;
    let mut quadratic = e0.abs() <= tol;
    for (v, ev) in &probes {
        let e2 = e([2.0 * v[0], 2.0 * v[1], 2.0 * v[2]])?;
        quadratic &= (e2 - 4.0 * ev).abs() <= 4.0 * tol;
    }
    let mut form = 0.0;
    for k in 0..3 {
        for l in 0..3 {
            form += 0.5 * g[k] * h[k][l] * g[l];
        }
    }
    quadratic &= (form - eg).abs() <= 4.0 * tol;
    if quadratic {
        Ok(h)
    } else {
        Err(diag(
            expr.span(),
            format!(
                "strain_energy must be a quadratic form in w, dx(w), dx2(w) \
                 (it is not at {} = {x})",
                base.line_var
            ),
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// Small dense linear algebra.

/// Cholesky factorisation A = LLᵀ of a symmetric matrix; None when a pivot falls below
/// `PIVOT_TOL` times its diagonal entry (not positive definite to working accuracy).
pub(crate) fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 || d <= PIVOT_TOL * a[j][j].abs() {
            return None;
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    Some(l)
}

/// The planar rigid-plus-elastic mass matrix M̂0 (THEORY 5.2) in body axes at q = 0, rows
/// (Rx, Ry, θ, q): [[m,0,0,0],[0,m,S_o,Φ̄],[0,S_o,I_o,Φ̃],[0,Φ̄ᵀ,Φ̃ᵀ,M]].
fn planar_mass_matrix(b: &BodyIntegrals) -> Vec<Vec<f64>> {
    let n = b.n_modes;
    let mut a = vec![vec![0.0; 3 + n]; 3 + n];
    a[0][0] = b.m;
    a[1][1] = b.m;
    a[1][2] = b.s_o;
    a[2][1] = b.s_o;
    a[2][2] = b.i_o;
    for i in 0..n {
        a[1][3 + i] = b.phi_bar[i];
        a[3 + i][1] = b.phi_bar[i];
        a[2][3 + i] = b.phi_tilde[i];
        a[3 + i][2] = b.phi_tilde[i];
        for j in 0..n {
            a[3 + i][3 + j] = b.m_qq[i][j];
        }
    }
    a
}

// ---------------------------------------------------------------------------------------------
// The body.

/// A station given in line coordinates must lie on [a, b]; a round-off excess of
/// 1e-12·L is clamped.
fn on_line(s: f64, a: f64, b: f64) -> Option<f64> {
    let slack = QUADRATIC_TOL * (b - a);
    (s >= a - slack && s <= b + slack).then(|| s.clamp(a, b))
}

fn check_field<'a>(spec: &'a BodySpec, d: &mut Diags) -> Option<&'a FieldSpec> {
    let f = match spec.fields.as_slice() {
        [f] => f,
        [] => {
            d.push(
                spec.name_span,
                "a planar body needs one transverse field, e.g. \
                 `field w: transverse(y) = free_free_beam(modes = 4);`",
            );
            return None;
        }
        [_, rest @ ..] => {
            for f in rest {
                d.push(f.span, "a planar body has exactly one transverse field");
            }
            return None;
        }
    };
    if f.direction != Axis::Y {
        d.push(f.span, "the transverse field of a planar body is along y");
        return None;
    }
    if f.family.modes() > MAX_MODES {
        d.push(f.span, format!("at most {MAX_MODES} modes are supported"));
        return None;
    }
    Some(f)
}

/// Evaluates, checks and integrates a declared body (THEORY 2.1 / S1). `source` is the text
/// of the `.body` file the spans refer to. Every problem found before the integration
/// proper is reported at once, each at its span.
///
/// Contract: see [`BodyIntegrals`]; beam modes are mass-normalised over the line
/// (∫φ_i² μ dx = 1, hub excluded), polynomial modes are not normalised; M̂0 is positive
/// definite (else an error at the field's span).
pub fn integrate(spec: &BodySpec, source: &str) -> Result<BodyIntegrals, SourceError> {
    let mut d = Diags(SourceError::new(spec.path.clone(), source));
    if spec.motion == Motion::Spatial {
        d.push(spec.name_span, "spatial bodies are not supported yet");
        return Err(d.0);
    }
    let var = spec.line.var.as_str();

    // Parameters, in order; a failed one is remembered so that its uses are not reported.
    let mut params: Vec<(String, f64)> = Vec::new();
    let mut failed: Vec<String> = Vec::new();
    for p in &spec.params {
        if params.iter().any(|(n, _)| *n == p.name) || failed.contains(&p.name) {
            d.push(p.span, format!("parameter `{}` is declared twice", p.name));
            continue;
        }
        if p.name == var {
            d.push(
                p.span,
                format!("parameter `{}` has the name of the line coordinate", p.name),
            );
            continue;
        }
        let sc = Scope {
            failed: &failed,
            ..Scope::constants(&params, var)
        };
        match d.take(eval(&p.value, &sc)) {
            Some(v) => params.push((p.name.clone(), v)),
            None => failed.push(p.name.clone()),
        }
    }
    d.check()?;
    let consts = Scope::constants(&params, var);

    let field = check_field(spec, &mut d);
    let start = d.take(eval(&spec.line.start, &consts));
    let end = d.take(eval(&spec.line.end, &consts));
    let (a, b) = match (start, end) {
        (Some(a), Some(b)) if a < b => (a, b),
        (Some(a), Some(b)) => {
            d.push(
                spec.line.span,
                format!("the line must run from a smaller to a larger value (here {a} .. {b})"),
            );
            return Err(d.0);
        }
        _ => return Err(d.0),
    };

    let family = field.map_or(Family::Polynomial { modes: 0 }, |f| f.family);
    let (order, panels) = quadrature_plan(family);
    let rule = GaussLegendre::new(order).composite(a, b, panels);

    // Mass per length at every point: positive and finite. One report is enough.
    let mut mu = Vec::with_capacity(rule.len());
    for &(x, _) in &rule {
        match d.take(eval(&spec.mass_per_length, &consts.at(x))) {
            Some(v) if v > 0.0 => mu.push(v),
            Some(v) => {
                d.push(
                    spec.mass_per_length.span(),
                    format!("the mass per length must be positive (it is {v} at {var} = {x})"),
                );
                break;
            }
            None => break,
        }
    }

    let mut origin = None;
    if mu.len() == rule.len() {
        origin = match &spec.origin {
            Origin::MassCenter => {
                let m: f64 = rule.iter().zip(&mu).map(|((_, w), u)| w * u).sum();
                let sx: f64 = rule.iter().zip(&mu).map(|((x, w), u)| x * w * u).sum();
                Some(sx / m)
            }
            Origin::At(e) => match d.take(eval(e, &consts)) {
                Some(s) => {
                    let r = on_line(s, a, b);
                    if r.is_none() {
                        d.push(
                            e.span(),
                            format!("the origin {var} = {s} is not on the line {a} .. {b}"),
                        );
                    }
                    r
                }
                None => None,
            },
        };
    }

    let mut hub = (0.0, 0.0);
    if let Some(h) = &spec.hub {
        for (e, slot, what) in [
            (&h.mass, &mut hub.0, "hub mass"),
            (&h.inertia, &mut hub.1, "hub inertia"),
        ] {
            if let Some(v) = d.take(eval(e, &consts)) {
                if v < 0.0 {
                    d.push(
                        e.span(),
                        format!("the {what} must not be negative (it is {v})"),
                    );
                }
                *slot = v;
            }
        }
    }

    // Loads: kinds and stations now, mode values once the modes are normalised.
    let mut stations: Vec<Option<f64>> = Vec::with_capacity(spec.loads.len());
    let station = |d: &mut Diags, at: &ScalarExpr| {
        d.take(eval(at, &consts)).and_then(|s| {
            let r = on_line(s, a, b);
            if r.is_none() {
                d.push(
                    at.span(),
                    format!("the load station {var} = {s} is not on the line {a} .. {b}"),
                );
            }
            r
        })
    };
    for (k, l) in spec.loads.iter().enumerate() {
        if spec.loads[..k].iter().any(|o| o.name == l.name) {
            d.push(l.span, format!("load `{}` is declared twice", l.name));
        }
        match &l.kind {
            LoadKind::Torque { axis, at } => {
                if *axis != Axis::Z {
                    d.push(l.span, "a planar body takes torques about z only");
                }
                match at {
                    None => stations.push(None),
                    Some(at) => stations.push(station(&mut d, at)),
                }
            }
            LoadKind::Force { at, .. } => {
                stations.push(station(&mut d, at));
            }
        }
    }
    d.check()?;
    // Everything above succeeded, so these are set.
    let (Some(field), Some(x_o)) = (field, origin) else {
        return Err(d.0);
    };

    // Modes at the points; beam families are mass-normalised with the actual μ.
    let mut modes = ModeSet::new(field.family, a, b);
    let n = modes.len();
    let mut vals: Vec<ModeValues> = rule.iter().map(|(x, _)| modes.eval(*x)).collect();
    if matches!(
        field.family,
        Family::FreeFreeBeam { .. } | Family::ClampedFreeBeam { .. }
    ) {
        let mut norm = vec![0.0; n];
        for ((v, (_, w)), u) in vals.iter().zip(&rule).zip(&mu) {
            for i in 0..n {
                norm[i] += w * u * v.phi[i] * v.phi[i];
            }
        }
        let scales: Vec<f64> = norm.iter().map(|s| 1.0 / s.sqrt()).collect();
        for v in &mut vals {
            for i in 0..n {
                v.phi[i] *= scales[i];
                v.dphi[i] *= scales[i];
                v.ddphi[i] *= scales[i];
            }
        }
        modes.set_scales(scales);
    }

    // Stiffness K_ij = Σ w d_iᵀ H d_j.
    let mut k = vec![vec![0.0; n]; n];
    for (v, (x, w)) in vals.iter().zip(&rule) {
        let h = match strain_hessian(&spec.strain_energy, &consts, &field.name, *x) {
            Ok(h) => h,
            Err(e) => {
                d.take::<()>(Err(e));
                return Err(d.0);
            }
        };
        for i in 0..n {
            let di = [v.phi[i], v.dphi[i], v.ddphi[i]];
            let hdi: Vec<f64> = (0..3)
                .map(|r| h[r][0] * di[0] + h[r][1] * di[1] + h[r][2] * di[2])
                .collect();
            for j in 0..=i {
                let kij = w * (hdi[0] * v.phi[j] + hdi[1] * v.dphi[j] + hdi[2] * v.ddphi[j]);
                k[i][j] += kij;
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            k[j][i] = k[i][j];
        }
    }

    let mut points: Vec<QuadPoint> = vals
        .into_iter()
        .zip(&rule)
        .zip(&mu)
        .map(|((v, (x, w)), u)| QuadPoint {
            x: x - x_o,
            mass: u * w,
            phi: v.phi,
            dphi: v.dphi,
            ddphi: v.ddphi,
        })
        .collect();
    if hub.0 > 0.0 {
        let v = modes.eval(x_o);
        points.push(QuadPoint {
            x: 0.0,
            mass: hub.0,
            phi: v.phi,
            dphi: v.dphi,
            ddphi: v.ddphi,
        });
    }

    // Stiffness entries that cancel to round-off are structural zeros too (e.g. the coupling
    // of two orthogonal beam modes).
    for i in 0..n {
        for j in 0..n {
            if i != j && k[i][j].abs() <= STRUCTURAL_ZERO * (k[i][i] * k[j][j]).abs().sqrt() {
                k[i][j] = 0.0;
            }
        }
    }

    let loads = spec
        .loads
        .iter()
        .zip(&stations)
        .map(|(l, s)| {
            let kind = match (&l.kind, s) {
                (LoadKind::Force { dir, .. }, Some(s)) => {
                    let v = modes.eval(*s);
                    LoadPointKind::Force {
                        dir: *dir,
                        x: s - x_o,
                        phi: v.phi,
                        dphi: v.dphi,
                    }
                }
                (LoadKind::Torque { axis, .. }, s) => LoadPointKind::Torque {
                    axis: *axis,
                    at: s.map(|s| (s - x_o, modes.eval(s).dphi)),
                },
                // Unreachable: a force without a station was reported and returned above.
                (LoadKind::Force { dir, .. }, None) => LoadPointKind::Force {
                    dir: *dir,
                    x: f64::NAN,
                    phi: Vec::new(),
                    dphi: Vec::new(),
                },
            };
            LoadPoint {
                name: l.name.clone(),
                kind,
            }
        })
        .collect();

    let mut out = BodyIntegrals {
        name: spec.name.clone(),
        n_modes: n,
        params,
        line: (a, b),
        origin_station: x_o,
        points,
        hub_inertia: hub.1,
        m: 0.0,
        s_o: 0.0,
        i_o: 0.0,
        phi_bar: vec![0.0; n],
        phi_tilde: vec![0.0; n],
        m_qq: vec![vec![0.0; n]; n],
        k,
        loads,
        tip: (b - x_o, modes.eval(b).phi),
    };
    // The named integrals of THEORY (S1), through `moment` so that structural zeros are exact.
    out.m = out.moment(0, &[]).0;
    out.s_o = out.moment(1, &[]).0;
    out.i_o = out.moment(2, &[]).0 + hub.1;
    for i in 0..n {
        out.phi_bar[i] = out.moment(0, &[i]).0;
        out.phi_tilde[i] = out.moment(1, &[i]).0;
        for j in 0..n {
            out.m_qq[i][j] = out.moment(0, &[i.min(j), i.max(j)]).0;
        }
    }
    if cholesky(&planar_mass_matrix(&out)).is_none() {
        d.push(
            field.span,
            "the mass matrix is not positive definite: the admissible functions are (nearly) \
             dependent on the rigid-body motions",
        );
        return Err(d.0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modes::{clamped_free_roots, free_free_roots};
    use crate::spec::{FieldSpec, Hub, LineDomain, LoadSpec, Param};
    use std::path::PathBuf;

    fn sp() -> SrcSpan {
        SrcSpan::default()
    }
    fn num(v: f64) -> ScalarExpr {
        ScalarExpr::Num(v, sp())
    }
    fn name(n: &str) -> ScalarExpr {
        ScalarExpr::Name(n.into(), sp())
    }
    fn bin(op: BinOp, a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
        ScalarExpr::Bin(op, Box::new(a), Box::new(b), sp())
    }
    fn mul(a: ScalarExpr, b: ScalarExpr) -> ScalarExpr {
        bin(BinOp::Mul, a, b)
    }
    fn dx(order: u8) -> ScalarExpr {
        ScalarExpr::FieldDeriv {
            field: "w".into(),
            order,
            span: sp(),
        }
    }
    fn param(n: &str, v: ScalarExpr) -> Param {
        Param {
            name: n.into(),
            value: v,
            span: sp(),
        }
    }
    /// `0.5 * ei * dx2(w) * dx2(w)`
    fn bending() -> ScalarExpr {
        mul(mul(mul(num(0.5), name("ei")), dx(2)), dx(2))
    }

    /// A uniform beam on [0, len]: params len, rho_a, ei; `0.5 ei w''²`.
    fn beam(len: f64, rho_a: f64, ei: f64, family: Family, origin: Origin) -> BodySpec {
        BodySpec {
            name: "Beam".into(),
            name_span: sp(),
            path: PathBuf::from("beam.body"),
            motion: Motion::Planar,
            origin,
            params: vec![
                param("len", num(len)),
                param("rho_a", num(rho_a)),
                param("ei", num(ei)),
            ],
            line: LineDomain {
                var: "x".into(),
                start: num(0.0),
                end: name("len"),
                span: sp(),
            },
            mass_per_length: name("rho_a"),
            fields: vec![FieldSpec {
                name: "w".into(),
                direction: Axis::Y,
                family,
                span: sp(),
            }],
            strain_energy: bending(),
            hub: None,
            loads: vec![],
        }
    }

    fn ok(spec: &BodySpec) -> BodyIntegrals {
        match integrate(spec, "") {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        }
    }

    /// Eigenvalues of K v = λ M v (M symmetric positive definite), ascending: Cholesky
    /// M = LLᵀ, then cyclic Jacobi on L⁻¹KL⁻ᵀ.
    fn gen_eig(k: &[Vec<f64>], m: &[Vec<f64>]) -> Vec<f64> {
        let n = k.len();
        let l = cholesky(m).expect("M positive definite");
        // Y = L⁻¹ K, then C = L⁻¹ Yᵀ (K symmetric).
        let solve = |b: &Vec<Vec<f64>>| {
            let mut y = vec![vec![0.0; n]; n];
            for c in 0..n {
                for r in 0..n {
                    let mut s = b[r][c];
                    for q in 0..r {
                        s -= l[r][q] * y[q][c];
                    }
                    y[r][c] = s / l[r][r];
                }
            }
            y
        };
        let y = solve(&k.to_vec());
        let yt: Vec<Vec<f64>> = (0..n).map(|r| (0..n).map(|c| y[c][r]).collect()).collect();
        let mut a = solve(&yt);
        for _sweep in 0..100 {
            let off: f64 = (0..n)
                .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
                .map(|(i, j)| a[i][j] * a[i][j])
                .sum();
            if off < 1e-30 {
                break;
            }
            for p in 0..n {
                for q in p + 1..n {
                    if a[p][q] == 0.0 {
                        continue;
                    }
                    let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                    let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                    let t = if theta == 0.0 { 1.0 } else { t };
                    let c = 1.0 / (t * t + 1.0).sqrt();
                    let s = t * c;
                    for r in 0..n {
                        let (arp, arq) = (a[r][p], a[r][q]);
                        a[r][p] = c * arp - s * arq;
                        a[r][q] = s * arp + c * arq;
                    }
                    for r in 0..n {
                        let (apr, aqr) = (a[p][r], a[q][r]);
                        a[p][r] = c * apr - s * aqr;
                        a[q][r] = s * apr + c * aqr;
                    }
                }
            }
        }
        let mut ev: Vec<f64> = (0..n).map(|i| a[i][i]).collect();
        ev.sort_by(f64::total_cmp);
        ev
    }

    /// THEORY 7.5: L = ρA = EI = 1, origin at x = 0, φ_i = x^{i+1}.
    #[test]
    fn theory_7_5_reference_data() {
        let spec = beam(
            1.0,
            1.0,
            1.0,
            Family::Polynomial { modes: 3 },
            Origin::At(num(0.0)),
        );
        let b = ok(&spec);
        let tol = 1e-13;
        assert!((b.m - 1.0).abs() < tol);
        assert!((b.s_o - 0.5).abs() < tol);
        assert!((b.i_o - 1.0 / 3.0).abs() < tol);
        let kref = [[4.0, 6.0, 8.0], [6.0, 12.0, 18.0], [8.0, 18.0, 28.8]];
        for i in 0..3 {
            let (fi, fj) = (i as f64 + 1.0, |j: usize| j as f64 + 1.0);
            assert!((b.phi_bar[i] - 1.0 / (fi + 2.0)).abs() < tol);
            assert!((b.phi_tilde[i] - 1.0 / (fi + 3.0)).abs() < tol);
            for j in 0..3 {
                assert!(
                    (b.m_qq[i][j] - 1.0 / (fi + fj(j) + 3.0)).abs() < tol,
                    "M {i}{j}"
                );
                assert!(
                    (b.k[i][j] - kref[i][j]).abs() < tol,
                    "K {i}{j}: {}",
                    b.k[i][j]
                );
                // K_ij = i(i+1)j(j+1)/(i+j−1)
                let kf = fi * (fi + 1.0) * fj(j) * (fj(j) + 1.0) / (fi + fj(j) - 1.0);
                assert!((b.k[i][j] - kf).abs() < tol);
            }
        }
        assert_eq!(b.tip.0, 1.0);
        assert_eq!(b.tip.1, vec![1.0, 1.0, 1.0]);
        // moment() reproduces the named integrals and reports a scale.
        let (v, s) = b.moment(1, &[2]);
        assert!((v - 1.0 / 6.0).abs() < tol && (s - 1.0 / 6.0).abs() < tol);
        let (v, _) = b.moment(2, &[0, 1]);
        assert!((v - 1.0 / 8.0).abs() < tol); // ∫ x² x² x³ dx
    }

    /// THEORY 7.5: the free body's lowest elastic frequency with the three polynomial
    /// functions is 22.564 (Ritz value above the exact 22.373): eigenvalues of (K, M_s) with
    /// the rigid motions condensed out, M_s = M − [Φ̄;Φ̃]ᵀ [[m, S_o],[S_o, I_o]]⁻¹ [Φ̄;Φ̃].
    #[test]
    fn theory_7_5_free_body_ritz_frequency() {
        let spec = beam(
            1.0,
            1.0,
            1.0,
            Family::Polynomial { modes: 3 },
            Origin::At(num(0.0)),
        );
        let b = ok(&spec);
        let det = b.m * b.i_o - b.s_o * b.s_o;
        let inv = [[b.i_o / det, -b.s_o / det], [-b.s_o / det, b.m / det]];
        let mut ms = b.m_qq.clone();
        for i in 0..3 {
            for j in 0..3 {
                let (ci, cj) = (
                    [b.phi_bar[i], b.phi_tilde[i]],
                    [b.phi_bar[j], b.phi_tilde[j]],
                );
                for r in 0..2 {
                    for c in 0..2 {
                        ms[i][j] -= ci[r] * inv[r][c] * cj[c];
                    }
                }
            }
        }
        let w1 = gen_eig(&b.k, &ms)[0].sqrt();
        eprintln!("free-body Ritz frequency {w1}");
        assert!((w1 - 22.564).abs() < 5e-4, "{w1}");
        // Exact free–free value for comparison: (4.7300…)² = 22.373.
        assert!((free_free_roots(1)[0].powi(2) - 22.373).abs() < 5e-4);
    }

    /// Uniform free–free beam, L = 2, ρA = 2.7, EI = 700, mean axes.
    #[test]
    fn free_free_beam_mean_axes_and_frequencies() {
        let (len, rho_a, ei) = (2.0, 2.7, 700.0);
        for modes in [4, 16, 40] {
            let spec = beam(
                len,
                rho_a,
                ei,
                Family::FreeFreeBeam { modes },
                Origin::MassCenter,
            );
            let b = ok(&spec);
            assert!((b.origin_station - 1.0).abs() < 1e-14);
            assert!((b.m - len * rho_a).abs() < 1e-13);
            assert!((b.i_o - rho_a * len.powi(3) / 12.0).abs() < 1e-13);
            assert!(b.s_o.abs() < 1e-12, "S_o = {}", b.s_o);
            let mut worst_m: f64 = 0.0;
            for i in 0..modes {
                assert!(b.phi_bar[i].abs() < 1e-12, "Φ̄ {i} = {}", b.phi_bar[i]);
                assert!(b.phi_tilde[i].abs() < 1e-12, "Φ̃ {i} = {}", b.phi_tilde[i]);
                for j in 0..modes {
                    let d = if i == j { 1.0 } else { 0.0 };
                    worst_m = worst_m.max((b.m_qq[i][j] - d).abs());
                }
            }
            assert!(worst_m < 1e-10, "|M − I| = {worst_m:e}");
            let ev = gen_eig(&b.k, &b.m_qq);
            let roots = free_free_roots(modes);
            let mut worst: f64 = 0.0;
            for i in 0..modes {
                let exact = roots[i].powi(4) * ei / (rho_a * len.powi(4));
                worst = worst.max((ev[i] - exact).abs() / exact);
            }
            eprintln!(
                "free-free {modes}: |M−I| {worst_m:e}, worst rel. eigenvalue error {worst:e}"
            );
            assert!(worst < 1e-8, "{modes} modes: {worst:e}");
        }
    }

    /// Clamped at x = 0 (origin there, as for a hub-mounted arm): eigenvalues of (K, M) are
    /// the cantilever's (βL)⁴EI/(ρAL⁴).
    #[test]
    fn clamped_free_frequencies() {
        let (len, rho_a, ei) = (1.5, 0.8, 30.0);
        let modes = 16;
        let spec = beam(
            len,
            rho_a,
            ei,
            Family::ClampedFreeBeam { modes },
            Origin::At(num(0.0)),
        );
        let b = ok(&spec);
        let ev = gen_eig(&b.k, &b.m_qq);
        let roots = clamped_free_roots(modes);
        let mut worst: f64 = 0.0;
        for i in 0..modes {
            let exact = roots[i].powi(4) * ei / (rho_a * len.powi(4));
            worst = worst.max((ev[i] - exact).abs() / exact);
            assert!((b.m_qq[i][i] - 1.0).abs() < 1e-12);
        }
        eprintln!("clamped-free {modes}: worst rel. eigenvalue error {worst:e}");
        assert!(worst < 1e-8, "{worst:e}");
        // Not mean axes: the clamped modes have a first moment about the root.
        assert!(b.phi_bar[0].abs() > 0.1 && b.phi_tilde[0].abs() > 0.1);
    }

    /// A hub adds a point mass at the origin's station and its rotary inertia to I_o; loads
    /// carry their body X and mode values.
    #[test]
    fn hub_and_loads() {
        let mut spec = beam(
            1.0,
            1.0,
            1.0,
            Family::Polynomial { modes: 3 },
            Origin::At(num(0.25)),
        );
        spec.hub = Some(Hub {
            mass: num(2.0),
            inertia: num(0.5),
            span: sp(),
        });
        spec.loads = vec![
            LoadSpec {
                name: "torque".into(),
                kind: LoadKind::Torque {
                    axis: Axis::Z,
                    at: None,
                },
                span: sp(),
            },
            LoadSpec {
                name: "push".into(),
                kind: LoadKind::Force {
                    dir: ForceDir::BodyY,
                    at: name("len"),
                },
                span: sp(),
            },
        ];
        let b = ok(&spec);
        let tol = 1e-13;
        // Line [0,1] about x_o = 1/4 plus 2 kg at X = 0.
        assert!((b.m - 3.0).abs() < tol);
        assert!((b.s_o - 0.25).abs() < tol);
        // ∫(x − ¼)² dx = 1/3 − 1/4 + 1/16, plus the hub inertia.
        assert!((b.i_o - (1.0 / 3.0 - 0.25 + 0.0625 + 0.5)).abs() < tol);
        assert_eq!(b.hub_inertia, 0.5);
        // Φ̄_1 = 1/3 + 2·(1/4)²
        assert!((b.phi_bar[0] - (1.0 / 3.0 + 2.0 / 16.0)).abs() < tol);
        assert_eq!(
            b.loads[0].kind,
            LoadPointKind::Torque {
                axis: Axis::Z,
                at: None
            }
        );
        match &b.loads[1].kind {
            LoadPointKind::Force { dir, x, phi, dphi } => {
                assert_eq!(*dir, ForceDir::BodyY);
                assert!((x - 0.75).abs() < tol);
                assert_eq!(phi, &vec![1.0, 1.0, 1.0]);
                assert_eq!(dphi, &vec![2.0, 3.0, 4.0]);
            }
            k => panic!("{k:?}"),
        }
        assert!((b.tip.0 - 0.75).abs() < tol);
    }

    /// A mass per length that depends on x and a strain energy with a w'-term (e.g. tension).
    #[test]
    fn variable_section_and_general_quadratic_form() {
        let mut spec = beam(
            1.0,
            1.0,
            1.0,
            Family::Polynomial { modes: 2 },
            Origin::At(num(0.0)),
        );
        // μ = 1 + x, e = ½ w''² + ½·3·w'² + w·w''
        spec.mass_per_length = bin(BinOp::Add, num(1.0), name("x"));
        spec.strain_energy = bin(
            BinOp::Add,
            bin(BinOp::Add, bending(), mul(mul(num(1.5), dx(1)), dx(1))),
            mul(dx(0), dx(2)),
        );
        let b = ok(&spec);
        let tol = 1e-13;
        assert!((b.m - 1.5).abs() < tol);
        assert!((b.s_o - (0.5 + 1.0 / 3.0)).abs() < tol);
        // K_11 = ∫ (2)² + 3(2x)² + 2·x²·2 dx = 4 + 4 + 4/3
        assert!((b.k[0][0] - (8.0 + 4.0 / 3.0)).abs() < tol, "{}", b.k[0][0]);
        // K_12 = ∫ 2·6x + 3·2x·3x² + (x²·6x + x³·2) dx = 6 + 4.5 + 2
        assert!((b.k[0][1] - 12.5).abs() < tol, "{}", b.k[0][1]);
    }

    /// Admissible functions that contain a rigid motion make M̂0 singular.
    #[test]
    fn dependent_admissible_functions_are_rejected() {
        // Polynomials of high degree: the Hilbert-like Gram matrix is numerically singular.
        let spec = beam(
            1.0,
            1.0,
            1.0,
            Family::Polynomial { modes: 14 },
            Origin::At(num(0.0)),
        );
        let e = integrate(&spec, "").unwrap_err();
        assert!(e.to_string().contains("nearly) dependent"), "{e}");
    }

    // --- Errors point at the right span. ---------------------------------------------------

    const SRC: &str = "body Bad {\n    motion: planar;\n    param L = 2.0;\n    param rho_a = 0.0 - 2.7;\n    line x in 0.0 .. L;\n    load push: force(body_y) at x = 3.0 * L;\n    strain_energy = 0.5 * ei * dx2(w) * dx2(w) * dx2(w);\n    param q = L * nope;\n}\n";

    /// The span of the first occurrence of `needle` in `SRC`.
    fn span_of(needle: &str) -> SrcSpan {
        let start = SRC.find(needle).expect("needle in SRC");
        let before = &SRC[..start];
        let line = before.matches('\n').count() + 1;
        let column = start - before.rfind('\n').map_or(0, |p| p + 1) + 1;
        SrcSpan {
            start,
            end: start + needle.len(),
            line,
            column,
        }
    }

    fn err(spec: &BodySpec) -> String {
        match integrate(spec, SRC) {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    fn base() -> BodySpec {
        let mut s = beam(
            2.0,
            2.7,
            700.0,
            Family::FreeFreeBeam { modes: 4 },
            Origin::MassCenter,
        );
        s.path = PathBuf::from("bad.body");
        s
    }

    #[test]
    fn negative_mass_is_reported_at_its_span() {
        let mut s = base();
        s.mass_per_length = ScalarExpr::Num(-2.7, span_of("0.0 - 2.7"));
        let msg = err(&s);
        assert!(
            msg.starts_with("bad.body:4:19: error: the mass per length must be positive"),
            "{msg}"
        );
    }

    #[test]
    fn load_off_the_line_is_reported_at_its_station() {
        let mut s = base();
        s.loads = vec![LoadSpec {
            name: "push".into(),
            kind: LoadKind::Force {
                dir: ForceDir::InertialY,
                at: bin(BinOp::Mul, num(3.0), name("len")).with_span(span_of("3.0 * L")),
            },
            span: span_of("load push"),
        }];
        let msg = err(&s);
        assert!(
            msg.starts_with("bad.body:6:37: error: the load station x = 6 is not on the line"),
            "{msg}"
        );
    }

    #[test]
    fn cubic_strain_energy_is_rejected() {
        let mut s = base();
        s.strain_energy = mul(bending(), dx(2)).with_span(span_of("0.5 * ei"));
        let msg = err(&s);
        assert!(
            msg.starts_with("bad.body:7:21: error: strain_energy must be a quadratic form"),
            "{msg}"
        );
        // A cubic term that vanishes on every unit probe (w·w'·w'') is caught by the
        // generic probe.
        s.strain_energy = bin(BinOp::Add, bending(), mul(mul(dx(0), dx(1)), dx(2)))
            .with_span(span_of("0.5 * ei"));
        assert!(err(&s).starts_with("bad.body:7:21: error: strain_energy must be a quadratic"));
    }

    #[test]
    fn unknown_parameter_is_reported_at_its_use() {
        let mut s = base();
        s.params.push(param(
            "q",
            mul(
                name("len"),
                ScalarExpr::Name("nope".into(), span_of("nope")),
            ),
        ));
        // A later parameter using the failed one is not reported a second time.
        s.params.push(param("r", mul(name("q"), num(2.0))));
        let e = integrate(&s, SRC).unwrap_err();
        assert_eq!(e.diagnostics.len(), 1);
        let msg = e.to_string();
        assert!(
            msg.starts_with("bad.body:8:19: error: unknown name `nope`"),
            "{msg}"
        );
    }

    #[test]
    fn other_user_errors() {
        let mut s = base();
        s.motion = Motion::Spatial;
        assert!(err(&s).contains("spatial bodies are not supported yet"));
        let mut s = base();
        s.fields[0].direction = Axis::Z;
        assert!(err(&s).contains("along y"));
        let mut s = base();
        s.line.end = num(-1.0);
        assert!(err(&s).contains("smaller to a larger"));
        let mut s = base();
        s.origin = Origin::At(num(5.0));
        assert!(err(&s).contains("origin x = 5 is not on the line"));
        let mut s = base();
        s.mass_per_length = ScalarExpr::Call(Func::Sqrt, vec![num(-1.0)], sp());
        assert!(err(&s).contains("NaN, not a finite number"));
        let mut s = base();
        s.mass_per_length = dx(0);
        assert!(err(&s).contains("only in strain_energy"));
        let mut s = base();
        s.line.end = name("x");
        assert!(err(&s).contains("line coordinate `x` is only available"));
        let mut s = base();
        s.hub = Some(Hub {
            mass: num(-1.0),
            inertia: num(0.0),
            span: sp(),
        });
        assert!(err(&s).contains("hub mass must not be negative"));
    }

    /// Independent problems are reported together, each at its own span.
    #[test]
    fn independent_errors_are_reported_at_once() {
        let mut s = base();
        s.mass_per_length = ScalarExpr::Num(-2.7, span_of("0.0 - 2.7"));
        s.loads = vec![LoadSpec {
            name: "push".into(),
            kind: LoadKind::Force {
                dir: ForceDir::BodyY,
                at: bin(BinOp::Mul, num(3.0), name("len")).with_span(span_of("3.0 * L")),
            },
            span: span_of("load push"),
        }];
        let e = integrate(&s, SRC).unwrap_err();
        let at: Vec<(usize, usize)> = e
            .diagnostics
            .iter()
            .map(|d| (d.span.line, d.span.column))
            .collect();
        assert_eq!(at, vec![(4, 19), (6, 37)]);
    }

    impl ScalarExpr {
        fn with_span(self, s: SrcSpan) -> ScalarExpr {
            match self {
                ScalarExpr::Bin(op, a, b, _) => ScalarExpr::Bin(op, a, b, s),
                other => other,
            }
        }
    }
}
