//! The body: parameters, checks, modes at the quadrature points, the integrals.

use super::eval::{Diags, Scope, eval, negative_hint, shown};
use super::linalg::{cholesky, planar_mass_matrix};
use super::strain::{not_positive_definite, stiffness};
use super::{
    BodyIntegrals, LoadPoint, LoadPointKind, MAX_MODES, QUADRATIC_TOL, QuadPoint, quadrature_plan,
};
use crate::error::SourceError;
use crate::modes::{ModeSet, ModeValues};
use crate::quadrature::GaussLegendre;
use crate::spec::{
    Axis, BodySpec, Family, FieldKind, FieldSpec, ForceDir, LoadKind, Motion, Origin, ScalarExpr,
};

/// A station given in line coordinates must lie on [a, b]; a round-off excess of
/// 1e-12·L is clamped.
pub(super) fn on_line(s: f64, a: f64, b: f64) -> Option<f64> {
    let slack = QUADRATIC_TOL * (b - a);
    (s >= a - slack && s <= b + slack).then(|| s.clamp(a, b))
}

/// "the origin x = 2.5 is not on the line 0 .. 2; give a station between 0 and 2".
fn off_line(what: &str, var: &str, s: f64, (a, b): (f64, f64)) -> String {
    let (s, a, b) = (shown(s), shown(a), shown(b));
    format!("{what} {var} = {s} is not on the line {a} .. {b}; give a station between {a} and {b}")
}

pub(super) fn check_field<'a>(spec: &'a BodySpec, d: &mut Diags) -> Option<&'a FieldSpec> {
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
                d.push(
                    f.span,
                    format!(
                        "a planar body has exactly one transverse field; remove `{}` (the \
                         first field, `{}`, is the body's)",
                        f.name, spec.fields[0].name
                    ),
                );
            }
            return None;
        }
    };
    if matches!(f.family, Family::Table { .. }) {
        d.push(
            f.span,
            "modal tables are supported on spatial appendages; a planar body's field takes an \
             analytic family",
        );
        return None;
    }
    if f.kind != FieldKind::Transverse || matches!(f.family, Family::ClampedFreeRod { .. }) {
        d.push(
            f.span,
            "a planar body's field is a transverse beam field; torsion, axial and rod families \
             are for spatial appendages",
        );
        return None;
    }
    if f.direction != Axis::Y {
        d.push(
            f.span,
            "the transverse field of a planar body is along y; write `transverse(y)`",
        );
        return None;
    }
    if f.family.modes() > MAX_MODES {
        d.push(
            f.span,
            format!(
                "at most {MAX_MODES} modes are supported, the field `{}` has {}",
                f.name,
                f.family.modes()
            ),
        );
        return None;
    }
    Some(f)
}

/// The integrals of the variant of `spec` with `modes` modes in every field (one entry of
/// `variants: modes = [..]`, see [`BodySpec::with_modes`]). The spans of its errors point at
/// the body's own declaration, so each message first says which variant it is about.
pub fn integrate_variant(
    spec: &BodySpec,
    modes: usize,
    source: &str,
) -> Result<BodyIntegrals, SourceError> {
    integrate(&spec.with_modes(modes), source).map_err(|mut e| {
        let listed = spec.mode_variants_span.map_or(String::new(), |s| {
            format!(", listed in `variants` at {}:{}", s.line, s.column)
        });
        for d in &mut e.diagnostics {
            d.message = format!("in the variant with {modes} modes{listed}: {}", d.message);
        }
        e
    })
}

/// Evaluates, checks and integrates a declared body (theory §2.1 / S1). `source` is the text
/// of the `.body` file the spans refer to. Every problem found before the integration
/// proper is reported at once, each at its span.
///
/// Contract: see [`BodyIntegrals`]; beam modes are mass-normalised over the line
/// (∫φ_i² μ dx = 1, hub and point masses excluded), polynomial modes are not normalised; M̂0
/// is positive definite (else an error at the field's span), and so is K (else an error at
/// the strain energy): an accepted body is physical.
pub fn integrate(spec: &BodySpec, source: &str) -> Result<BodyIntegrals, SourceError> {
    let mut d = Diags(SourceError::new(spec.path.clone(), source));
    if spec.motion == Motion::Spatial {
        d.push(
            spec.name_span,
            "spatial bodies are not supported yet; declare `motion: planar;`",
        );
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
                format!(
                    "the line must run from a smaller to a larger value (here {} .. {}, \
                     length {}); write `line {var} in a .. b;` with a < b",
                    shown(a),
                    shown(b),
                    shown(b - a)
                ),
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
                    format!(
                        "the mass per length must be positive everywhere on the line (it is {} \
                         at {var} = {}){}",
                        shown(v),
                        shown(x),
                        negative_hint(&spec.mass_per_length, &params)
                    ),
                );
                break;
            }
            None => break,
        }
    }

    // The hub: a positive mass (it is a point of the body) and a rotary inertia ≥ 0.
    let mut hub = (0.0, 0.0);
    if let Some(h) = &spec.hub {
        if let Some(v) = d.take(eval(&h.mass, &consts)) {
            if v <= 0.0 {
                d.push(
                    h.mass.span(),
                    format!(
                        "the hub mass must be positive (it is {}); give its mass in kg, or \
                         remove the `hub` item",
                        shown(v)
                    ),
                );
            }
            hub.0 = v;
        }
        if let Some(v) = d.take(eval(&h.inertia, &consts)) {
            if v < 0.0 {
                d.push(
                    h.inertia.span(),
                    format!(
                        "the hub inertia must not be negative (it is {}); give its rotary \
                         inertia about z in kg m^2, 0 for a point-like hub",
                        shown(v)
                    ),
                );
            }
            hub.1 = v;
        }
    }

    // Point masses: positive masses at stations on the line.
    let mut point_masses: Vec<(f64, f64)> = Vec::with_capacity(spec.point_masses.len());
    for (k, p) in spec.point_masses.iter().enumerate() {
        if spec.point_masses[..k].iter().any(|o| o.name == p.name) {
            d.push(p.span, format!("point mass `{}` is declared twice", p.name));
        }
        let mass = d.take(eval(&p.mass, &consts));
        if let Some(m) = mass
            && m <= 0.0
        {
            d.push(
                p.mass.span(),
                format!(
                    "the point mass `{}` must have a positive mass (it is {}); give it in kg, \
                     or remove the item",
                    p.name,
                    shown(m)
                ),
            );
        }
        let at = d.take(eval(&p.at, &consts)).and_then(|s| {
            let r = on_line(s, a, b);
            if r.is_none() {
                d.push(
                    p.at.span(),
                    off_line(&format!("the point mass `{}` at", p.name), var, s, (a, b)),
                );
            }
            r
        });
        if let (Some(m), Some(at)) = (mass.filter(|m| *m > 0.0), at) {
            point_masses.push((m, at));
        }
    }

    // The origin: the mass centre of the line and the point masses (a hub sits at the origin,
    // so it does not move the centre), or a station of the line.
    let mut origin = None;
    if mu.len() == rule.len() {
        origin = match &spec.origin {
            Origin::MassCenter => {
                let mut m: f64 = rule.iter().zip(&mu).map(|((_, w), u)| w * u).sum();
                let mut sx: f64 = rule.iter().zip(&mu).map(|((x, w), u)| x * w * u).sum();
                for &(mp, at) in &point_masses {
                    m += mp;
                    sx += mp * at;
                }
                Some(sx / m)
            }
            Origin::At(e) => match d.take(eval(e, &consts)) {
                Some(s) => {
                    let r = on_line(s, a, b);
                    if r.is_none() {
                        d.push(
                            e.span(),
                            format!(
                                "{}, or use `origin: mass_center;`",
                                off_line("the origin", var, s, (a, b))
                            ),
                        );
                    }
                    r
                }
                None => None,
            },
        };
    }

    // Loads: kinds and stations now, mode values once the modes are normalised.
    let mut stations: Vec<Option<f64>> = Vec::with_capacity(spec.loads.len());
    let station = |d: &mut Diags, at: &ScalarExpr| {
        d.take(eval(at, &consts)).and_then(|s| {
            let r = on_line(s, a, b);
            if r.is_none() {
                d.push(at.span(), off_line("the load station", var, s, (a, b)));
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
                    d.push(
                        l.span,
                        "a planar body takes torques about z only; write `torque(z)`",
                    );
                }
                match at {
                    None => stations.push(None),
                    Some(at) => stations.push(station(&mut d, at)),
                }
            }
            LoadKind::Force { at, dir, .. } => {
                if matches!(dir, ForceDir::BodyZ | ForceDir::InertialZ) {
                    d.push(
                        l.span,
                        "a planar body takes forces in its plane (x, y) only",
                    );
                }
                stations.push(station(&mut d, at));
            }
            LoadKind::Gravity { .. } => {
                d.push(l.span, "gravity is declared on spatial bodies only");
                stations.push(None);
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

    let k = match stiffness(&spec.strain_energy, &consts, &field.name, &rule, &vals, n) {
        Ok(k) => k,
        Err(e) => {
            d.take::<()>(Err(e));
            return Err(d.0);
        }
    };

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

    for &(mass, at) in &point_masses {
        let v = modes.eval(at);
        points.push(QuadPoint {
            x: at - x_o,
            mass,
            phi: v.phi,
            dphi: v.dphi,
            ddphi: v.ddphi,
        });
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
                // Unreachable: a force without a station, or gravity, was reported and
                // returned above.
                (LoadKind::Force { dir, .. } | LoadKind::Gravity { dir }, _) => {
                    LoadPointKind::Force {
                        dir: *dir,
                        x: f64::NAN,
                        phi: Vec::new(),
                        dphi: Vec::new(),
                    }
                }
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
        modes,
        foreshortening: None,
    };
    // The named integrals of theory (S1), through `moment` so that structural zeros are exact.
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
             dependent, among themselves or on the rigid-body motions; use fewer modes \
             (polynomials beyond about 10 are numerically dependent) or a beam family, \
             `free_free_beam` or `clamped_free_beam`",
        );
        return Err(d.0);
    }
    // After M̂0: a basis that is numerically singular is reported once, as such.
    if let Some(why) = not_positive_definite(&out.k) {
        d.push(
            spec.strain_energy.span(),
            format!(
                "the strain energy is not positive for every deformation: {why}; an elastic \
                 body needs a positive definite stiffness: positive coefficients, as in \
                 `0.5 * ei * dx2(w) * dx2(w)` with ei > 0, and compressive terms below the \
                 buckling load{}",
                negative_hint(&spec.strain_energy, &out.params)
            ),
        );
        return Err(d.0);
    }
    Ok(out)
}
