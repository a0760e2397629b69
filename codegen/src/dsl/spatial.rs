//! A spatial body's names and completeness: the hub, the appendages (each with its own line
//! coordinate and fields), the loads and their appendage stations; assembles the spec.

use super::lex::pos;
use super::names::{Scope, and_list, check_expr};
use super::state::{Draft, DraftAppendage, DraftOrigin, HubInertia};
use super::suggest::{did_you_mean, list};
use crate::error::Diagnostic;
use crate::spec::{
    Appendage, Axis, Family, FieldKind, LoadKind, Origin, ScalarExpr, SpatialBodySpec, SpatialHub,
    SrcSpan,
};
use std::path::Path;

const APPENDAGE_EXAMPLE: &str = "`appendage right { root = [1.0, 0.0, 0.0]; direction = x; \
     line s in 0.0 .. L; mass_per_length = 3.0; field w: transverse(z) = \
     clamped_free_beam(modes = 4); strain_energy = 0.5 * 1200.0 * dx2(w) * dx2(w); }`";

fn axis_name(a: Axis) -> &'static str {
    match a {
        Axis::X => "x",
        Axis::Y => "y",
        Axis::Z => "z",
    }
}

/// Checks a spatial body and assembles it when every required item is there.
pub(super) fn finish_spatial(
    mut d: Draft,
    name: String,
    name_span: SrcSpan,
    close: SrcSpan,
    path: &Path,
    out: &mut Vec<Diagnostic>,
) -> Option<SpatialBodySpec> {
    let mut refuse = |span: SrcSpan, message: String| out.push(Diagnostic { span, message });
    for (key, span) in &d.planar_only {
        let message = match *key {
            "mass" => "point masses are items of planar bodies; a spatial body's masses are \
                       its hub and its appendages' `mass_per_length`"
                .to_string(),
            "stiffening" => "geometric stiffening is generated for planar bodies only; remove \
                             `stiffening: geometric;`"
                .to_string(),
            k => format!(
                "`{k}` at the top of a spatial body: a spatial body's lines are its \
                 appendages; move it into `appendage NAME {{ .. }}`, with the line's `root` \
                 and `direction`"
            ),
        };
        refuse(*span, message);
    }
    let mut planar_origin = false;
    if let Some((DraftOrigin::Planar(o, _), span)) = &d.origin {
        planar_origin = true;
        refuse(
            *span,
            format!(
                "a spatial body's origin is a point in declared coordinates, as in `origin: \
                 at([1.0, 0.0, 0.0]);` (without the item, the declared origin); {} is for \
                 planar bodies",
                match o {
                    Origin::MassCenter => "`mass_center`",
                    Origin::At(_) => "a station `at(x = ..)`",
                }
            ),
        );
    }
    if let Some(h) = &d.hub {
        if h.center.is_none() {
            refuse(
                h.close,
                "the spatial hub needs `center = [x, y, z]`, its mass centre in declared \
                 coordinates, as in `hub(mass = 400.0, center = [0.0, 0.0, 0.0], inertia = \
                 [[300.0, 0.0, 0.0], [0.0, 250.0, 0.0], [0.0, 0.0, 350.0]])`"
                    .into(),
            );
        }
        if let (HubInertia::Scalar(_), span) = &h.inertia {
            refuse(
                *span,
                "a spatial hub's inertia is its 3×3 tensor about its centre, as in `inertia = \
                 [[300.0, 0.0, 0.0], [0.0, 250.0, 0.0], [0.0, 0.0, 350.0]]`; one number is a \
                 planar hub's (about z)"
                    .into(),
            );
        }
    }
    if d.motion.is_none() && !d.attempted.contains("motion") {
        refuse(
            close,
            format!(
                "body `{name}` is missing `motion: spatial;` (it has appendages); add it \
                 inside its braces"
            ),
        );
    }
    if d.appendages.is_empty() && !d.attempted.contains("appendage") {
        refuse(
            close,
            format!(
                "spatial body `{name}` has no appendage; add one or more inside its braces, as \
                 in {APPENDAGE_EXAMPLE}"
            ),
        );
    }

    let broken = std::mem::take(&mut d.broken);
    let mut params = std::mem::take(&mut d.params);
    // Parameters: a parameter sees earlier ones only.
    for k in 0..params.len() {
        let (before, rest) = params.split_at_mut(k);
        let (this, later) = rest.split_first_mut().expect("k < len");
        let s = Scope {
            place: "a parameter's value",
            params: before,
            later,
            line_var: None,
            allow_line_var: false,
            fields: &[],
            allow_fields: false,
            broken: &broken,
        };
        check_expr(&mut this.value, &s, out);
    }
    let all = Scope {
        place: "",
        params: &params,
        later: &[],
        line_var: None,
        allow_line_var: false,
        fields: &[],
        allow_fields: false,
        broken: &broken,
    };
    let mut origin = None;
    if let Some((DraftOrigin::Point(p), _)) = &mut d.origin {
        for e in p.iter_mut() {
            check_expr(
                e,
                &Scope {
                    place: "the origin",
                    ..all
                },
                out,
            );
        }
        origin = Some(p.clone());
    }
    let mut hub = None;
    if let Some(h) = &mut d.hub {
        let s = Scope {
            place: "the hub",
            ..all
        };
        check_expr(&mut h.mass, &s, out);
        if let Some((c, _)) = &mut h.center {
            c.iter_mut().for_each(|e| check_expr(e, &s, out));
        }
        if let (HubInertia::Tensor(t), _) = &mut h.inertia {
            t.iter_mut().flatten().for_each(|e| check_expr(e, &s, out));
        }
        if let (Some((c, _)), (HubInertia::Tensor(t), _)) = (&h.center, &h.inertia) {
            hub = Some(SpatialHub {
                mass: h.mass.clone(),
                center: c.clone(),
                inertia: (**t).clone(),
                span: h.span,
            });
        }
    }

    // Names and line coordinates of every appendage that parsed, complete or not (a force on
    // an incomplete one is not also "unknown").
    let declared: Vec<(String, Option<String>)> = d
        .appendages
        .iter()
        .map(|a| (a.name.clone(), a.line.as_ref().map(|l| l.var.clone())))
        .collect();
    let mut appendages = Vec::new();
    let mut complete = true;
    for a in std::mem::take(&mut d.appendages) {
        match finish_appendage(a, &all, out) {
            Some(a) => appendages.push(a),
            None => complete = false,
        }
    }

    for l in &mut d.loads {
        match &mut l.spec.kind {
            LoadKind::Torque { at: Some(_), .. } => out.push(Diagnostic {
                span: l.at_span.unwrap_or(l.spec.span),
                message: "a spatial body's torque is a couple on the body frame, without a \
                          station; remove `at ..`, as in `load spin: torque(z);`"
                    .into(),
            }),
            LoadKind::Torque { at: None, .. } | LoadKind::Gravity { .. } => {}
            LoadKind::Force { at, on, .. } => {
                let names: Vec<&str> = declared.iter().map(|a| a.0.as_str()).collect();
                let Some((app, app_span)) = on else {
                    let span = l.var.as_ref().map_or(l.spec.span, |v| v.1);
                    out.push(Diagnostic {
                        span,
                        message: format!(
                            "a spatial body's force acts at a station of an appendage: write \
                             `at APP(s = ..)`, with APP {}",
                            if names.is_empty() {
                                "a declared appendage".to_string()
                            } else {
                                format!("one of {}", list(&names))
                            }
                        ),
                    });
                    continue;
                };
                let Some((_, target_var)) = declared.iter().find(|a| a.0 == *app) else {
                    out.push(Diagnostic {
                        span: *app_span,
                        message: format!(
                            "unknown appendage `{app}`{}; {}",
                            did_you_mean(app, names.iter().copied()),
                            if names.is_empty() {
                                "no appendage is declared".to_string()
                            } else {
                                format!("declared appendages: {}", list(&names))
                            }
                        ),
                    });
                    continue;
                };
                if let (Some((v, span)), Some(lv)) = (&l.var, target_var)
                    && v != lv
                {
                    out.push(Diagnostic {
                        span: *span,
                        message: format!(
                            "expected `{lv}`, the line coordinate of appendage `{app}`, found \
                             `{v}`; a station is a value of that coordinate, as in \
                             `at {app}({lv} = ..)`"
                        ),
                    });
                }
                check_expr(
                    at,
                    &Scope {
                        place: "a force's station",
                        ..all
                    },
                    out,
                );
            }
        }
    }
    let own: Vec<(&str, Option<usize>, SrcSpan)> = appendages
        .iter()
        .flat_map(|a: &Appendage| &a.fields)
        .map(|f| {
            let k = match f.family {
                Family::Table { modes } => modes,
                other => Some(other.modes()),
            };
            (f.name.as_str(), k, f.span)
        })
        .collect();
    let listed = d.variants.as_ref().map_or(&[][..], |(v, _)| v.as_slice());
    let reference = super::attach::finish_reference(d.reference, &own, listed, out);
    let (mode_variants, mode_variants_span) = match d.variants.take() {
        Some((counts, span)) => (counts.into_iter().map(|(k, _)| k).collect(), Some(span)),
        None => (Vec::new(), None),
    };
    if !complete
        || appendages.is_empty()
        || planar_origin
        || d.reference.is_some() != reference.is_some()
    {
        return None;
    }
    if d.hub.is_some() && hub.is_none() {
        return None;
    }
    Some(SpatialBodySpec {
        name,
        name_span,
        path: path.to_path_buf(),
        params,
        origin,
        hub,
        appendages,
        loads: d.loads.into_iter().map(|l| l.spec).collect(),
        mode_variants,
        mode_variants_span,
        orders: d.orders.map_or(crate::spec::Orders::ALL, |(o, _)| o),
        orders_span: d.orders.map(|(_, s)| s),
        reference,
    })
}

/// One appendage: required items, its names (the line coordinate and the fields, which only its
/// own expressions see), field kinds against the line's axis. `None` if incomplete.
fn finish_appendage(
    mut a: DraftAppendage,
    all: &Scope,
    out: &mut Vec<Diagnostic>,
) -> Option<Appendage> {
    let mut error = |span: SrcSpan, message: String| out.push(Diagnostic { span, message });
    // With a modal table (or a broken attempt at one) the table has the masses and the
    // stiffness: the analytic items are refused, not required.
    let tabled = a.modal_table.is_some() || a.attempted.contains("modal_table");
    let mut required = vec![
        ("root", "`root = [x, y, z];`", a.root.is_some()),
        (
            "direction",
            "`direction = x;` (or `-x`, `y`, `-y`, `z`, `-z`)",
            a.direction.is_some(),
        ),
        ("line", "`line s in a .. b;`", a.line.is_some()),
    ];
    if tabled {
        required.push((
            "field",
            "a field, as in `field w: transverse(z) = table;`",
            !a.fields.is_empty(),
        ));
    } else {
        required.extend([
            (
                "mass_per_length",
                "`mass_per_length = ..;`",
                a.mass_per_length.is_some(),
            ),
            (
                "field",
                "a field, as in `field w: transverse(z) = clamped_free_beam(modes = 4);`",
                !a.fields.is_empty(),
            ),
            (
                "strain_energy",
                "`strain_energy = ..;`",
                a.strain_energy.is_some(),
            ),
        ]);
    }
    let missing: Vec<&str> = required
        .iter()
        .filter(|(key, _, present)| !present && !a.attempted.contains(key))
        .map(|(_, what, _)| *what)
        .collect();
    if !missing.is_empty() {
        error(
            a.close,
            format!(
                "appendage `{}` is missing {}; add {} inside its braces",
                a.name,
                and_list(&missing),
                if missing.len() == 1 { "it" } else { "them" }
            ),
        );
    }

    if tabled {
        for (item, span) in [
            ("mass_per_length", a.mass_per_length.as_ref().map(|v| v.1)),
            (
                "polar_mass_moment",
                a.polar_mass_moment.as_ref().map(|v| v.1),
            ),
            ("strain_energy", a.strain_energy.as_ref().map(|v| v.1)),
        ] {
            if let Some(span) = span {
                error(
                    span,
                    format!(
                        "appendage `{}` takes its masses and stiffness from its `modal_table` \
                         (the nodes' lumped masses and polar moments, the modes' frequencies or \
                         stiffness matrix); remove `{item}`, or the table to declare the \
                         appendage analytically",
                        a.name
                    ),
                );
            }
        }
    }
    for f in &a.fields {
        let table_family = matches!(f.spec.family, Family::Table { .. });
        if tabled && !table_family {
            error(
                f.spec.span,
                format!(
                    "field `{}` of appendage `{}` is analytic, but the appendage's masses \
                     come from its `modal_table`; write `field {}: .. = table;` (its kind's mode \
                     columns of the table) or declare the appendage without the table",
                    f.spec.name, a.name, f.spec.name
                ),
            );
        } else if !tabled && table_family {
            error(
                f.spec.span,
                format!(
                    "field `{}` takes its modes from a table, but appendage `{}` has no \
                     `modal_table`; add `modal_table = \"tables/{}.csv\";` to it, or use an \
                     analytic family such as `clamped_free_beam(modes = 4)`",
                    f.spec.name, a.name, a.name
                ),
            );
        }
    }

    let axis = a.direction.map(|((ax, sign), _)| (ax, sign));
    let mut kinds_seen: Vec<(FieldKind, Axis, &str, SrcSpan)> = Vec::new();
    for f in &mut a.fields {
        let spec = &mut f.spec;
        match (spec.kind, axis) {
            (FieldKind::Transverse, Some((ax, sign))) if spec.direction == ax => {
                let across: Vec<&str> = [Axis::X, Axis::Y, Axis::Z]
                    .into_iter()
                    .filter(|&b| b != ax)
                    .map(axis_name)
                    .collect();
                error(
                    f.axis_span.unwrap_or(spec.span),
                    format!(
                        "the transverse field `{}` is along {}, the axis of appendage `{}`'s \
                         line (`direction = {}{}`); a transverse field moves across the line: \
                         write `transverse({})` or `transverse({})` (`axial` moves along it)",
                        spec.name,
                        axis_name(ax),
                        a.name,
                        if sign < 0.0 { "-" } else { "" },
                        axis_name(ax),
                        across[0],
                        across[1]
                    ),
                );
            }
            (FieldKind::Torsion | FieldKind::Axial, Some((ax, _))) => spec.direction = ax,
            _ => {}
        }
        if spec.kind == FieldKind::Torsion
            && !tabled
            && a.polar_mass_moment.is_none()
            && !a.attempted.contains("polar_mass_moment")
        {
            error(
                spec.span,
                format!(
                    "the torsion field `{}` needs the section's polar mass moment about the \
                     line's axis: add `polar_mass_moment = ..;` (kg m) to appendage `{}`",
                    spec.name, a.name
                ),
            );
        }
        // One field per kind and direction: two would span overlapping shapes of one motion.
        let what = |k: FieldKind, d: Axis| match k {
            FieldKind::Transverse => format!("transverse({})", axis_name(d)),
            FieldKind::Torsion => "torsion".to_string(),
            FieldKind::Axial => "axial".to_string(),
        };
        if let Some((_, _, first, first_span)) = kinds_seen.iter().find(|(k, d, ..)| {
            *k == spec.kind && (*d == spec.direction || *k != FieldKind::Transverse)
        }) {
            error(
                spec.span,
                format!(
                    "appendage `{}` has two {} fields: `{first}` (at {}) and `{}`; declare one \
                     field per kind and direction, with as many modes as needed",
                    a.name,
                    what(spec.kind, spec.direction),
                    pos(*first_span),
                    spec.name
                ),
            );
        } else {
            kinds_seen.push((spec.kind, spec.direction, &spec.name, spec.span));
        }
    }
    let fields: Vec<_> = a.fields.into_iter().map(|f| f.spec).collect();

    let lv = a.line.as_ref().map(|l| l.var.clone());
    let lv = lv.as_deref();
    for p in all.params {
        if lv == Some(p.name.as_str()) {
            out.push(Diagnostic {
                span: p.span,
                message: format!(
                    "parameter `{}` has the name of appendage `{}`'s line coordinate",
                    p.name, a.name
                ),
            });
        }
    }
    for f in &fields {
        if all.params.iter().any(|p| p.name == f.name) || lv == Some(f.name.as_str()) {
            out.push(Diagnostic {
                span: f.span,
                message: format!(
                    "field `{}` has the name of a parameter or of appendage `{}`'s line \
                     coordinate",
                    f.name, a.name
                ),
            });
        }
    }
    let here = Scope {
        line_var: lv,
        fields: &fields,
        ..*all
    };
    if let Some((r, _)) = &mut a.root {
        for e in r.iter_mut() {
            check_expr(
                e,
                &Scope {
                    place: "an appendage's root",
                    ..here
                },
                out,
            );
        }
    }
    if let Some(l) = &mut a.line {
        let s = Scope {
            place: "the line's bounds",
            ..here
        };
        check_expr(&mut l.start, &s, out);
        check_expr(&mut l.end, &s, out);
    }
    for (slot, place) in [
        (&mut a.mass_per_length, "`mass_per_length`"),
        (&mut a.polar_mass_moment, "`polar_mass_moment`"),
    ] {
        if let Some((e, _)) = slot {
            check_expr(
                e,
                &Scope {
                    place,
                    allow_line_var: true,
                    ..here
                },
                out,
            );
        }
    }
    if let Some((e, _)) = &mut a.strain_energy {
        check_expr(
            e,
            &Scope {
                place: "`strain_energy`",
                allow_line_var: true,
                allow_fields: true,
                ..here
            },
            out,
        );
    }
    let (mass_per_length, polar_mass_moment, strain_energy, modal_table) = if tabled {
        // The table has them; the parser refused any that were declared.
        let t = a.modal_table?.0;
        let zero = ScalarExpr::Num(0.0, t.span);
        (zero.clone(), None, zero, Some(t))
    } else {
        (
            a.mass_per_length?.0,
            a.polar_mass_moment.map(|p| p.0),
            a.strain_energy?.0,
            None,
        )
    };
    Some(Appendage {
        name: a.name,
        name_span: a.name_span,
        root: a.root?.0,
        direction: a.direction?.0,
        line: a.line?,
        mass_per_length,
        polar_mass_moment,
        fields,
        strain_energy,
        modal_table,
        span: a.span,
    })
}
