//! Names across items (which may come in any order) and completeness: assembles the spec.

use super::FORCE_DIRS;
use super::lex::pos;
use super::spatial::finish_spatial;
use super::state::{Draft, DraftLoad, DraftOrigin, HubInertia, Station};
use super::suggest::{did_you_mean, list};
use crate::error::Diagnostic;
use crate::spec::{
    BodySpec, Declared, FieldSpec, ForceDir, Hub, LoadKind, Motion, Origin, Param, ScalarExpr,
    SrcSpan,
};
use std::collections::HashSet;
use std::path::Path;

/// What an expression may refer to where it stands.
#[derive(Clone, Copy)]
pub(super) struct Scope<'a> {
    /// Where the expression stands, for messages ("a parameter's value").
    pub(super) place: &'a str,
    pub(super) params: &'a [Param],
    /// Parameters declared after this point (named in the error when used too early).
    pub(super) later: &'a [Param],
    pub(super) line_var: Option<&'a str>,
    pub(super) allow_line_var: bool,
    pub(super) fields: &'a [FieldSpec],
    pub(super) allow_fields: bool,
    pub(super) broken: &'a HashSet<String>,
}

pub(super) fn check_expr(e: &mut ScalarExpr, s: &Scope, out: &mut Vec<Diagnostic>) {
    let mut error = |span: SrcSpan, message: String| out.push(Diagnostic { span, message });
    match e {
        ScalarExpr::Num(..) => {}
        ScalarExpr::Name(n, span) => {
            let span = *span;
            let n = n.clone();
            if s.params.iter().any(|p| p.name == n) || s.broken.contains(&n) {
                return;
            }
            if s.line_var == Some(n.as_str()) {
                if !s.allow_line_var {
                    error(
                        span,
                        format!(
                            "the line coordinate `{n}` cannot be used in {}{}",
                            s.place,
                            if s.place == "a parameter's value" {
                                "; a parameter is one number, a value that varies along the \
                                 line belongs in `mass_per_length` or `strain_energy`"
                            } else {
                                "; it must be a constant of the body"
                            }
                        ),
                    );
                }
                return;
            }
            if s.fields.iter().any(|f| f.name == n) {
                if s.allow_fields {
                    *e = ScalarExpr::FieldDeriv {
                        field: n,
                        order: 0,
                        span,
                    };
                } else {
                    error(
                        span,
                        format!(
                            "the field `{n}` cannot be used in {}, only in `strain_energy`",
                            s.place
                        ),
                    );
                }
                return;
            }
            if let Some(p) = s.later.iter().find(|p| p.name == n) {
                error(
                    span,
                    format!(
                        "parameter `{n}` is used before its declaration at {}; declare it \
                         before this use",
                        pos(p.span)
                    ),
                );
                return;
            }
            let mut known: Vec<&str> = s.params.iter().map(|p| p.name.as_str()).collect();
            if s.allow_line_var {
                known.extend(s.line_var);
            }
            if s.allow_fields {
                known.extend(s.fields.iter().map(|f| f.name.as_str()));
            }
            let expected = if known.is_empty() {
                "nothing is declared that could be used here".to_string()
            } else {
                format!("known here: {}", list(&known))
            };
            error(
                span,
                format!(
                    "unknown name `{n}`{}; {expected}",
                    did_you_mean(&n, known.iter().copied())
                ),
            );
        }
        ScalarExpr::FieldDeriv { field, span, .. } => {
            if !s.allow_fields {
                error(
                    *span,
                    format!(
                        "field derivatives cannot be used in {}, only in `strain_energy`",
                        s.place
                    ),
                );
            } else if !s.fields.iter().any(|f| &f.name == field) && !s.broken.contains(field) {
                error(
                    *span,
                    format!(
                        "unknown field `{field}`{}; declared fields: {}",
                        did_you_mean(field, s.fields.iter().map(|f| f.name.as_str())),
                        list(&s.fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>())
                    ),
                );
            }
        }
        ScalarExpr::Neg(a, _) => check_expr(a, s, out),
        ScalarExpr::Bin(_, a, b, _) => {
            check_expr(a, s, out);
            check_expr(b, s, out);
        }
        ScalarExpr::Call(_, args, _) => {
            for a in args {
                check_expr(a, s, out);
            }
        }
    }
}

/// Checks names across items (which may come in any order) and assembles the declaration of
/// the body's motion when every required item is there. Without a `motion` item a body with
/// appendages is judged as spatial, any other as planar (and `motion` reported missing).
pub(super) fn finish(mut d: Draft, path: &Path, out: &mut Vec<Diagnostic>) -> Option<Declared> {
    let (name, name_span) = d.name.take()?;
    // Without the braces nothing inside was read: "missing" would only add noise.
    let close = d.close?;
    let spatial = match d.motion {
        Some((m, _)) => m == Motion::Spatial,
        None => !d.appendages.is_empty(),
    };
    if spatial {
        finish_spatial(d, name, name_span, close, path, out).map(Declared::Spatial)
    } else {
        finish_planar(d, name, name_span, close, path, out).map(Declared::Planar)
    }
}

/// The planar body: as before spatial bodies existed, and a refusal for each spatial item.
fn finish_planar(
    mut d: Draft,
    name: String,
    name_span: SrcSpan,
    close: SrcSpan,
    path: &Path,
    out: &mut Vec<Diagnostic>,
) -> Option<BodySpec> {
    let mut refuse = |span: SrcSpan, message: String| out.push(Diagnostic { span, message });
    for a in &d.appendages {
        refuse(
            a.name_span,
            format!(
                "appendage `{}` in a planar body: appendages are items of spatial bodies \
                 (`motion: spatial;`); a planar body declares its `line`, `field` and \
                 `strain_energy` at the top level",
                a.name
            ),
        );
    }
    if let Some((DraftOrigin::Point(_), span)) = &d.origin {
        refuse(
            *span,
            "a planar body's origin is a station of its line, `origin: at(x = ..);`, or \
             `origin: mass_center;`; a point `at([x, y, z])` is for spatial bodies"
                .into(),
        );
    }
    if let Some(h) = &d.hub {
        if let Some((_, span)) = &h.center {
            refuse(
                *span,
                "a planar hub has no `center`: it sits at the origin's station; remove it, as \
                 in `hub(mass = 5.0, inertia = 0.2)`"
                    .into(),
            );
        }
        if let (HubInertia::Tensor(_), span) = &h.inertia {
            refuse(
                *span,
                "a planar hub's inertia is one number, about z, as in `hub(mass = 5.0, \
                 inertia = 0.2)`; a 3×3 tensor is for spatial bodies"
                    .into(),
            );
        }
    }
    for l in &d.loads {
        match &l.spec.kind {
            LoadKind::Gravity { .. } => refuse(
                l.spec.span,
                format!(
                    "gravity (load `{}`) is a load of spatial bodies (`motion: spatial;`); a \
                     planar body has none",
                    l.spec.name
                ),
            ),
            LoadKind::Force {
                on: Some((app, span)),
                ..
            } => refuse(
                *span,
                format!(
                    "a planar body's force acts at a station of its line, as in `at x = ..`; \
                     `at {app}(..)` names an appendage, which only spatial bodies have"
                ),
            ),
            LoadKind::Force { dir, .. } if matches!(dir, ForceDir::BodyZ | ForceDir::InertialZ) => {
                let word = if *dir == ForceDir::BodyZ {
                    "body_z"
                } else {
                    "inertial_z"
                };
                refuse(
                    l.dir_span.unwrap_or(l.spec.span),
                    format!(
                        "expected a direction ({}), found `{word}`; a planar body takes forces \
                         in its plane, z directions are for spatial bodies",
                        list(FORCE_DIRS)
                    ),
                )
            }
            _ => {}
        }
    }
    let mut missing = Vec::new();
    // An item that failed to parse was reported already; don't call it missing too.
    let required = [
        ("motion", "`motion: planar;`", d.motion.is_some()),
        (
            "origin",
            "`origin: mass_center;` or `origin: at(x = ..);`",
            d.origin.is_some(),
        ),
        ("line", "`line x in a .. b;`", d.line.is_some()),
        (
            "mass_per_length",
            "`mass_per_length = ..;`",
            d.mass_per_length.is_some(),
        ),
        (
            "field",
            "a field, as in `field w: transverse(y) = free_free_beam(modes = 4);`",
            !d.fields.is_empty(),
        ),
        (
            "strain_energy",
            "`strain_energy = ..;`",
            d.strain_energy.is_some(),
        ),
    ];
    for (key, what, present) in required {
        if !present && !d.attempted.contains(key) {
            missing.push(what);
        }
    }
    if !missing.is_empty() {
        out.push(Diagnostic {
            span: close,
            message: format!(
                "body `{name}` is missing {}; add {} inside its braces",
                and_list(&missing),
                if missing.len() == 1 { "it" } else { "them" }
            ),
        });
    }

    let line_var = d.line.as_ref().map(|l| l.var.clone());
    let lv = line_var.as_deref();
    let broken = std::mem::take(&mut d.broken);
    let mut params = std::mem::take(&mut d.params);
    let fields = std::mem::take(&mut d.fields);

    // Names share one namespace: parameters, the line coordinate, fields.
    for p in &params {
        if lv == Some(p.name.as_str()) {
            out.push(Diagnostic {
                span: p.span,
                message: format!("parameter `{}` has the name of the line coordinate", p.name),
            });
        }
    }
    for f in &fields {
        if params.iter().any(|p| p.name == f.name) || lv == Some(f.name.as_str()) {
            out.push(Diagnostic {
                span: f.span,
                message: format!(
                    "field `{}` has the name of a parameter or of the line coordinate",
                    f.name
                ),
            });
        }
    }

    for k in 0..params.len() {
        let (before, rest) = params.split_at_mut(k);
        let (this, later) = rest.split_first_mut().expect("k < len");
        let s = Scope {
            place: "a parameter's value",
            params: before,
            later,
            line_var: lv,
            allow_line_var: false,
            fields: &fields,
            allow_fields: false,
            broken: &broken,
        };
        check_expr(&mut this.value, &s, out);
    }
    let all = Scope {
        place: "",
        params: &params,
        later: &[],
        line_var: lv,
        allow_line_var: false,
        fields: &fields,
        allow_fields: false,
        broken: &broken,
    };
    let check_station = |var: &Station, out: &mut Vec<Diagnostic>| {
        if let (Some((v, span)), Some(lv)) = (var, lv)
            && v != lv
        {
            out.push(Diagnostic {
                span: *span,
                message: format!(
                    "expected the line coordinate `{lv}`, found `{v}`; a station is a value of \
                     the line coordinate, as in `{lv} = ..`"
                ),
            });
        }
    };
    if let Some(l) = &mut d.line {
        let s = Scope {
            place: "the line's bounds",
            ..all
        };
        check_expr(&mut l.start, &s, out);
        check_expr(&mut l.end, &s, out);
    }
    if let Some((DraftOrigin::Planar(Origin::At(e), var), _)) = &mut d.origin {
        check_station(var, out);
        check_expr(
            e,
            &Scope {
                place: "the origin's station",
                ..all
            },
            out,
        );
    }
    if let Some((e, _)) = &mut d.mass_per_length {
        check_expr(
            e,
            &Scope {
                place: "`mass_per_length`",
                allow_line_var: true,
                ..all
            },
            out,
        );
    }
    if let Some((e, _)) = &mut d.strain_energy {
        check_expr(
            e,
            &Scope {
                place: "`strain_energy`",
                allow_line_var: true,
                allow_fields: true,
                ..all
            },
            out,
        );
    }
    if let Some(h) = &mut d.hub {
        let s = Scope {
            place: "the hub",
            ..all
        };
        check_expr(&mut h.mass, &s, out);
        if let (HubInertia::Scalar(i), _) = &mut h.inertia {
            check_expr(i, &s, out);
        }
    }
    for DraftLoad { spec: l, var, .. } in &mut d.loads {
        let (at, place) = match &mut l.kind {
            LoadKind::Force { at, .. } => (at, "a force's station"),
            LoadKind::Torque { at: Some(at), .. } => (at, "a torque's station"),
            LoadKind::Torque { at: None, .. } | LoadKind::Gravity { .. } => continue,
        };
        check_station(var, out);
        check_expr(at, &Scope { place, ..all }, out);
    }
    for (p, var) in &mut d.point_masses {
        check_station(var, out);
        let s = Scope {
            place: "a point mass",
            ..all
        };
        check_expr(&mut p.mass, &s, out);
        check_expr(&mut p.at, &s, out);
    }
    // A variant with the body's own mode count is the body itself; the builder skips it (a
    // test or a script that sets the field's count to one of its variants stays valid).
    let own: Vec<(&str, Option<usize>, SrcSpan)> = fields
        .iter()
        .map(|f| (f.name.as_str(), Some(f.family.modes()), f.span))
        .collect();
    let listed = d.variants.as_ref().map_or(&[][..], |(v, _)| v.as_slice());
    let reference = super::attach::finish_reference(d.reference, &own, listed, out);
    let (mode_variants, mode_variants_span) = match d.variants.take() {
        Some((counts, span)) => (counts.into_iter().map(|(k, _)| k).collect(), Some(span)),
        None => (Vec::new(), None),
    };
    if d.reference.is_some() && reference.is_none() {
        return None;
    }

    Some(BodySpec {
        name,
        name_span,
        path: path.to_path_buf(),
        motion: d.motion?.0,
        origin: match d.origin? {
            (DraftOrigin::Planar(o, _), _) => o,
            (DraftOrigin::Point(_), _) => return None,
        },
        params,
        line: d.line?,
        mass_per_length: d.mass_per_length?.0,
        fields,
        strain_energy: d.strain_energy?.0,
        hub: match d.hub {
            None => None,
            Some(h) => Some(Hub {
                mass: h.mass,
                inertia: match h.inertia.0 {
                    HubInertia::Scalar(i) => i,
                    HubInertia::Tensor(_) => return None,
                },
                span: h.span,
            }),
        },
        point_masses: d.point_masses.into_iter().map(|(p, _)| p).collect(),
        loads: d.loads.into_iter().map(|l| l.spec).collect(),
        mode_variants,
        mode_variants_span,
        orders: d.orders.map_or(crate::spec::Orders::ALL, |(o, _)| o),
        orders_span: d.orders.map(|(_, s)| s),
        reference,
        stiffening: d.stiffening,
    })
}

/// "`a`", "`a` and `b`", "`a`, `b` and `c`" of already quoted items.
pub(super) fn and_list(items: &[&str]) -> String {
    match items {
        [] => String::new(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}
