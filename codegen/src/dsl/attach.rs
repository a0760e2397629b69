//! Items with arguments: fields and their families, the hub, loads, point masses, variants.

use super::expr::parse_expr;
use super::items::{parse_vec3, spatial_so_far};
use super::lex::join;
use super::lex::{Locator, pos};
use super::state::{Cx, DraftField, DraftLoad, HubInertia};
use super::suggest::{did_you_mean, list};
use super::tokens::{
    err, expect_end, expect_group, expect_ident, expect_punct, expect_semi, found, in_group,
    int_literal, next_span, peek_ident, take,
};
use super::{FAMILIES, FORCE_DIRS, MAX_MODES, ROD_FAMILIES, SPATIAL_FORCE_DIRS};
use crate::spec::{
    Axis, Family, FieldKind, FieldSpec, ForceDir, LoadKind, LoadSpec, PointMass, ScalarExpr,
    SrcSpan,
};
use proc_macro2::{Delimiter, Group, Span};
use syn::parse::ParseStream;

pub(super) fn parse_axis(g: &Group, allowed: &[&str]) -> syn::Result<Axis> {
    in_group(g, |c: ParseStream| {
        let msg = format!("expected an axis ({})", list(allowed));
        let a = expect_ident(c, &msg)?;
        let axis = match a.to_string().as_str() {
            s if !allowed.contains(&s) => return Err(err(a.span(), format!("{msg}, found `{a}`"))),
            "x" => Axis::X,
            "y" => Axis::Y,
            _ => Axis::Z,
        };
        expect_end(c, "expected `)` after the axis")?;
        Ok(axis)
    })
}

/// `field NAME: KIND = FAMILY;` after the key. At the top level (planar) the kind is
/// `transverse(y | z)`; in an appendage also `transverse(x)`, `torsion` and `axial`, whose
/// direction is the line's axis (set in `finish`, the direction may come later). The caller
/// keeps it (names unique) and clears the name from `broken`.
pub(super) fn parse_field(
    input: ParseStream,
    cx: &mut Cx,
    in_appendage: bool,
) -> syn::Result<DraftField> {
    let name = expect_ident(input, "expected the field's name after `field`")?;
    let ns = name.to_string();
    cx.d.broken.insert(ns.clone());
    expect_punct(input, ':', "expected `:` after the field's name")?;
    let kinds = if in_appendage {
        "`transverse(y)`, `transverse(z)`, `torsion` or `axial`"
    } else {
        "`transverse(y)` or `transverse(z)`"
    };
    let kind = expect_ident(input, &format!("expected {kinds}"))?;
    let (kind_of, direction, axis_span) = match kind.to_string().as_str() {
        "transverse" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `transverse`, as in `transverse(y)`",
            )?;
            let allowed: &[&str] = if in_appendage {
                &["x", "y", "z"]
            } else {
                &["y", "z"]
            };
            let axis = parse_axis(&g, allowed)?;
            let inner = cx.sp(g.span());
            (FieldKind::Transverse, axis, Some(inner))
        }
        k @ ("torsion" | "axial") if in_appendage => {
            if input.cursor().group(Delimiter::Parenthesis).is_some() {
                return Err(err(
                    next_span(input),
                    format!(
                        "`{k}` takes no axis: a {k} field acts along the line's own axis \
                         (`direction`); write `field {ns}: {k} = ..`"
                    ),
                ));
            }
            let kind_of = if k == "torsion" {
                FieldKind::Torsion
            } else {
                FieldKind::Axial
            };
            (kind_of, Axis::X, None)
        }
        k @ ("torsion" | "axial") => {
            return Err(err(
                kind.span(),
                format!(
                    "a `{k}` field belongs to an appendage of a spatial body (`appendage NAME \
                     {{ .. }}` with `motion: spatial;`); a planar body's field is \
                     `transverse(y)`"
                ),
            ));
        }
        _ => {
            return Err(err(
                kind.span(),
                format!("unknown field kind `{kind}`; expected {kinds}"),
            ));
        }
    };
    expect_punct(
        input,
        '=',
        "expected `=` and a family, as in `= free_free_beam(modes = 4)`",
    )?;
    let mut families = if kind_of == FieldKind::Transverse {
        FAMILIES
    } else {
        ROD_FAMILIES
    }
    .to_vec();
    if in_appendage {
        families.push("table");
    }
    let families = families.as_slice();
    let fam = expect_ident(input, &format!("expected a family ({})", list(families)))?;
    let fs = fam.to_string();
    if fs == "table" {
        if !in_appendage {
            return Err(err(
                fam.span(),
                "modal tables are supported on spatial appendages: a `table` field belongs \
                 to an appendage with `modal_table = \"..\";` of a `motion: spatial;` body; a \
                 planar body's field takes one of `free_free_beam`, `clamped_free_beam`, \
                 `polynomial`",
            ));
        }
        let mut modes = None;
        if input.cursor().group(Delimiter::Parenthesis).is_some() {
            let g = expect_group(input, Delimiter::Parenthesis, "expected `(modes = 4)`")?;
            modes = Some(in_group(&g, |c: ParseStream| {
                let key = expect_ident(c, "expected `modes = ..`, as in `table(modes = 4)`")?;
                if key != "modes" {
                    return Err(err(
                        key.span(),
                        format!("unknown argument `{key}` of `table`; expected `(modes = 4)`"),
                    ));
                }
                expect_punct(c, '=', "expected `=` after `modes`")?;
                let (n, span) = int_literal(c, "expected an integer after `modes =`")?;
                expect_end(c, "expected `)` after the count")?;
                if !(1..=MAX_MODES as i64).contains(&n) {
                    return Err(err(
                        span,
                        format!("`modes` must be between 1 and {MAX_MODES}, got {n}"),
                    ));
                }
                Ok(n as usize)
            })?);
        }
        expect_semi(input, "the field's family")?;
        return Ok(DraftField {
            spec: FieldSpec {
                name: ns,
                direction,
                family: Family::Table { modes },
                span: cx.sp(name.span()),
                kind: kind_of,
            },
            axis_span,
        });
    }
    if kind_of == FieldKind::Transverse && fs == "clamped_free_rod" {
        return Err(err(
            fam.span(),
            "`clamped_free_rod` is not a bending family: its functions sin((2k − 1)πξ/2) have \
             a nonzero slope at the root, so they do not clamp a beam there; use it for \
             `torsion` or `axial` fields, and `clamped_free_beam(modes = ..)` for bending",
        ));
    }
    if !families.contains(&fs.as_str()) {
        return Err(err(
            fam.span(),
            format!(
                "unknown family `{fs}`{}; expected one of {}",
                did_you_mean(&fs, families.iter().copied()),
                list(families)
            ),
        ));
    }
    let example = if fs == "polynomial" {
        "`(modes = 4)` or `(degree = 5)`"
    } else {
        "`(modes = 4)`"
    };
    let g = expect_group(
        input,
        Delimiter::Parenthesis,
        &format!("expected {example} after `{fs}`"),
    )?;
    let family = in_group(&g, |c: ParseStream| {
        let key = expect_ident(c, &format!("expected {example}"))?;
        let is_degree = match key.to_string().as_str() {
            "modes" => false,
            "degree" if fs == "polynomial" => true,
            _ => {
                return Err(err(
                    key.span(),
                    format!("unknown argument `{key}` of `{fs}`; expected {example}"),
                ));
            }
        };
        expect_punct(c, '=', &format!("expected `=` after `{key}`"))?;
        let (n, span) = int_literal(c, &format!("expected an integer after `{key} =`"))?;
        expect_end(c, "expected `)` after the count")?;
        let modes = if is_degree {
            if !(2..=MAX_MODES as i64 + 1).contains(&n) {
                return Err(err(
                    span,
                    format!(
                        "`degree` must be between 2 and {} (modes = degree - 1), got {n}",
                        MAX_MODES + 1
                    ),
                ));
            }
            n - 1
        } else {
            if !(1..=MAX_MODES as i64).contains(&n) {
                return Err(err(
                    span,
                    format!("`modes` must be between 1 and {MAX_MODES}, got {n}"),
                ));
            }
            n
        } as usize;
        Ok(match fs.as_str() {
            "free_free_beam" => Family::FreeFreeBeam { modes },
            "clamped_free_beam" => Family::ClampedFreeBeam { modes },
            "clamped_free_rod" => Family::ClampedFreeRod { modes },
            _ => Family::Polynomial { modes },
        })
    })?;
    expect_semi(input, "the field's family")?;
    Ok(DraftField {
        spec: FieldSpec {
            name: ns,
            direction,
            family,
            span: cx.sp(name.span()),
            kind: kind_of,
        },
        axis_span,
    })
}

/// The hub's `mass`, `center` and `inertia` (a number or a 3×3 tensor), in any order, once
/// each; `mass` and `inertia` are required by either motion, `center` is judged in `finish`.
#[allow(clippy::type_complexity)]
pub(super) fn parse_hub_args(
    c: ParseStream,
    loc: &Locator,
    g: &Group,
    spatial: bool,
) -> syn::Result<(
    ScalarExpr,
    Option<([ScalarExpr; 3], SrcSpan)>,
    (HubInertia, SrcSpan),
)> {
    let example = if spatial {
        "`hub(mass = 400.0, center = [0.0, 0.0, 0.0], inertia = [[300.0, 0.0, 0.0], [0.0, \
         250.0, 0.0], [0.0, 0.0, 350.0]])`"
    } else {
        "`hub(mass = 5.0, inertia = 0.2)`"
    };
    let keys = if spatial {
        "`mass`, `center` or `inertia`"
    } else {
        "`mass` or `inertia`"
    };
    let mut mass: Option<(ScalarExpr, Span)> = None;
    let mut center: Option<(([ScalarExpr; 3], SrcSpan), Span)> = None;
    let mut inertia: Option<((HubInertia, SrcSpan), Span)> = None;
    let mut seen: Vec<(String, Span)> = Vec::new();
    while !c.is_empty() {
        let key = expect_ident(
            c,
            if spatial {
                "expected `mass = ..`, `center = [..]` or `inertia = [[..], [..], [..]]`"
            } else {
                "expected `mass = ..` or `inertia = ..`"
            },
        )?;
        let ks = key.to_string();
        if !matches!(ks.as_str(), "mass" | "center" | "inertia") {
            return Err(err(
                key.span(),
                format!("unknown hub argument `{ks}`; expected {keys}"),
            ));
        }
        expect_punct(c, '=', &format!("expected `=` after `{key}`"))?;
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == ks) {
            let first = loc.span(*first);
            return Err(err(
                key.span(),
                format!(
                    "duplicate hub argument `{key}` (first given at {})",
                    pos(first)
                ),
            ));
        }
        seen.push((ks.clone(), key.span()));
        match ks.as_str() {
            "mass" => mass = Some((parse_expr(c, loc)?, key.span())),
            "center" => {
                center = Some((
                    parse_vec3(c, loc, "the hub's centre", "`center = [0.0, 0.0, 0.0]`")?,
                    key.span(),
                ))
            }
            _ => {
                let value = if c.cursor().group(Delimiter::Bracket).is_some() {
                    let (t, span) = parse_tensor(c, loc)?;
                    (HubInertia::Tensor(Box::new(t)), span)
                } else {
                    let e = parse_expr(c, loc)?;
                    let span = e.span();
                    (HubInertia::Scalar(e), span)
                };
                inertia = Some((value, key.span()))
            }
        }
        if !c.is_empty() {
            expect_punct(c, ',', "expected `,` or `)` after the hub argument")?;
        }
    }
    match (mass, inertia) {
        (Some((m, _)), Some((i, _))) => Ok((m, center.map(|c| c.0), i)),
        (m, _) => {
            let missing = if m.is_none() { "mass" } else { "inertia" };
            Err(err(
                g.span_close(),
                format!("the hub needs `{missing} = ..`, as in {example}"),
            ))
        }
    }
}

/// `[[e, e, e], [e, e, e], [e, e, e]]`: a 3×3 tensor, rows first, and its span.
fn parse_tensor(c: ParseStream, loc: &Locator) -> syn::Result<([[ScalarExpr; 3]; 3], SrcSpan)> {
    const EXAMPLE: &str = "`[[300.0, 0.0, 0.0], [0.0, 250.0, 0.0], [0.0, 0.0, 350.0]]`";
    let g = expect_group(c, Delimiter::Bracket, "expected `[`")?;
    let rows = in_group(&g, |r: ParseStream| {
        let mut rows = Vec::new();
        while !r.is_empty() {
            if r.cursor().group(Delimiter::Bracket).is_none() {
                return Err(err(
                    next_span(r),
                    found(
                        r,
                        &format!(
                            "expected a row `[..]` of the hub's inertia tensor, as in {EXAMPLE}"
                        ),
                    ),
                ));
            }
            rows.push(parse_vec3(r, loc, "a row of the inertia tensor", EXAMPLE)?.0);
            if !r.is_empty() {
                expect_punct(r, ',', "expected `,` or `]` after the row")?;
            }
        }
        Ok(rows)
    })?;
    let n = rows.len();
    let t: [[ScalarExpr; 3]; 3] = rows.try_into().map_err(|_| {
        err(
            g.span(),
            format!("the inertia tensor has {n} rows; give three, as in {EXAMPLE}"),
        )
    })?;
    Ok((t, loc.span(g.span())))
}

/// `load NAME: torque(x | y | z) [at x = ..];`, `load NAME: force(DIR) at x = ..;` or
/// `.. at APP(s = ..);`, `load NAME: gravity(inertial_*)`. Which the motion takes is judged in
/// `finish`.
pub(super) fn parse_load(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    let loc = cx.loc;
    let spatial = spatial_so_far(cx);
    let dirs = if spatial {
        SPATIAL_FORCE_DIRS
    } else {
        FORCE_DIRS
    };
    let name = expect_ident(input, "expected the load's name after `load`")?;
    expect_punct(input, ':', "expected `:` after the load's name")?;
    let kind = expect_ident(
        input,
        if spatial {
            "expected `torque(z)`, `force(body_z) at right(s = ..)` or `gravity(inertial_z)`"
        } else {
            "expected `torque(z)` or `force(body_y) at x = ..`"
        },
    )?;
    let mut dir_span = None;
    let mut at_span = None;
    let (kind, var) = match kind.to_string().as_str() {
        "torque" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `torque`, as in `torque(z)`",
            )?;
            let axis = parse_axis(&g, &["x", "y", "z"])?;
            if peek_ident(input, "at") {
                at_span = Some(cx.sp(take(input)?.span()));
                let var = expect_ident(input, "expected the line coordinate's name after `at`")?;
                expect_punct(input, '=', "expected `=` after the coordinate's name")?;
                let at = parse_expr(input, loc)?;
                (
                    LoadKind::Torque { axis, at: Some(at) },
                    Some((var.to_string(), loc.span(var.span()))),
                )
            } else {
                (LoadKind::Torque { axis, at: None }, None)
            }
        }
        "force" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `force`, as in `force(body_y)`",
            )?;
            let (dir, span) = in_group(&g, |c: ParseStream| {
                let msg = format!("expected a direction ({})", list(dirs));
                let d = expect_ident(c, &msg)?;
                let dir = match d.to_string().as_str() {
                    "body_x" => ForceDir::BodyX,
                    "body_y" => ForceDir::BodyY,
                    "body_z" => ForceDir::BodyZ,
                    "inertial_x" => ForceDir::InertialX,
                    "inertial_y" => ForceDir::InertialY,
                    "inertial_z" => ForceDir::InertialZ,
                    other => {
                        return Err(err(
                            d.span(),
                            format!(
                                "{msg}, found `{other}`{}",
                                did_you_mean(other, dirs.iter().copied())
                            ),
                        ));
                    }
                };
                expect_end(c, "expected `)` after the direction")?;
                Ok((dir, loc.span(d.span())))
            })?;
            dir_span = Some(span);
            let example = if spatial {
                "`at right(s = ..)`"
            } else {
                "`at x = ..`"
            };
            if !peek_ident(input, "at") {
                return Err(err(
                    next_span(input),
                    found(
                        input,
                        &format!("expected {example} after the force's direction"),
                    ),
                ));
            }
            take(input)?;
            let first = expect_ident(
                input,
                &format!(
                    "expected the line coordinate's name or an appendage's after `at`, as in {example}"
                ),
            )?;
            if input.cursor().group(Delimiter::Parenthesis).is_some() {
                // `at APP(s = ..)`: a station of an appendage.
                let g = expect_group(input, Delimiter::Parenthesis, "expected `(`")?;
                let (var, at) = in_group(&g, |c: ParseStream| {
                    let var = expect_ident(
                        c,
                        &format!(
                            "expected the line coordinate of appendage `{first}`, as in \
                             `at {first}(s = ..)`"
                        ),
                    )?;
                    expect_punct(c, '=', "expected `=` after the coordinate's name")?;
                    let at = parse_expr(c, loc)?;
                    expect_end(c, "expected `)` after the appendage's station")?;
                    Ok((var, at))
                })?;
                (
                    LoadKind::Force {
                        dir,
                        at,
                        on: Some((first.to_string(), loc.span(first.span()))),
                    },
                    Some((var.to_string(), loc.span(var.span()))),
                )
            } else {
                expect_punct(
                    input,
                    '=',
                    &format!(
                        "expected `=` after the coordinate's name, as in `at x = ..`, or an \
                         appendage's station, as in `at {first}(s = ..)`"
                    ),
                )?;
                let at = parse_expr(input, loc)?;
                (
                    LoadKind::Force { dir, at, on: None },
                    Some((first.to_string(), loc.span(first.span()))),
                )
            }
        }
        "gravity" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `gravity`, as in `gravity(inertial_z)`",
            )?;
            let (dir, span) = in_group(&g, |c: ParseStream| {
                const MSG: &str = "expected gravity's direction, fixed in the inertial frame \
                                   (`inertial_x`, `inertial_y`, `inertial_z`)";
                let d = expect_ident(c, MSG)?;
                let dir = match d.to_string().as_str() {
                    "inertial_x" => ForceDir::InertialX,
                    "inertial_y" => ForceDir::InertialY,
                    "inertial_z" => ForceDir::InertialZ,
                    other => {
                        return Err(err(
                            d.span(),
                            format!(
                                "{MSG}, found `{other}`{}",
                                did_you_mean(
                                    other,
                                    ["inertial_x", "inertial_y", "inertial_z"].into_iter()
                                )
                            ),
                        ));
                    }
                };
                expect_end(c, "expected `)` after the direction")?;
                Ok((dir, loc.span(d.span())))
            })?;
            dir_span = Some(span);
            (LoadKind::Gravity { dir }, None)
        }
        other => {
            return Err(err(
                kind.span(),
                if spatial {
                    format!(
                        "unknown load `{other}`; expected `torque(..)`, `force(..) at APP(s = \
                         ..)` or `gravity(..)`"
                    )
                } else {
                    format!(
                        "unknown load `{other}`; expected `torque(..)` or `force(..) at x = ..`"
                    )
                },
            ));
        }
    };
    expect_semi(input, "the load")?;
    let ns = name.to_string();
    let span = cx.sp(name.span());
    if let Some(first) = cx.d.loads.iter().find(|l| l.spec.name == ns) {
        let first = first.spec.span;
        cx.duplicate(&format!("load `{ns}`"), span, first);
    } else {
        cx.d.loads.push(DraftLoad {
            spec: LoadSpec {
                name: ns,
                kind,
                span,
            },
            var,
            dir_span,
            at_span,
        });
    }
    Ok(())
}

/// `mass NAME: point(mass = expr) at x = expr;`
pub(super) fn parse_point_mass(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    const EXAMPLE: &str = "as in `mass tip: point(mass = 0.5) at x = L;`";
    let loc = cx.loc;
    let name = expect_ident(
        input,
        &format!("expected the point mass's name after `mass`, {EXAMPLE}"),
    )?;
    expect_punct(
        input,
        ':',
        &format!("expected `:` after the point mass's name, {EXAMPLE}"),
    )?;
    let kind = expect_ident(input, &format!("expected `point(mass = ..)`, {EXAMPLE}"))?;
    if kind != "point" {
        return Err(err(
            kind.span(),
            format!("unknown kind of mass `{kind}`; expected `point(mass = ..)`, {EXAMPLE}"),
        ));
    }
    let g = expect_group(
        input,
        Delimiter::Parenthesis,
        &format!("expected `(mass = ..)` after `point`, {EXAMPLE}"),
    )?;
    let mass = in_group(&g, |c: ParseStream| {
        let mut mass: Option<(ScalarExpr, Span)> = None;
        while !c.is_empty() {
            let key = expect_ident(c, &format!("expected `mass = ..`, {EXAMPLE}"))?;
            match key.to_string().as_str() {
                "mass" => {}
                "inertia" => {
                    return Err(err(
                        key.span(),
                        "a point mass has no `inertia`: a rotary inertia at a station of the \
                         flexible line would turn with the element there (θ + Σφ_i'q_i), which \
                         the equations do not model; give only `point(mass = ..)`, and put a \
                         rotary inertia at the origin with `hub(mass = .., inertia = ..)`",
                    ));
                }
                other => {
                    return Err(err(
                        key.span(),
                        format!("unknown argument `{other}` of `point`; expected `mass = ..`"),
                    ));
                }
            }
            expect_punct(c, '=', "expected `=` after `mass`")?;
            let e = parse_expr(c, loc)?;
            if let Some((_, first)) = &mass {
                let first = loc.span(*first);
                return Err(err(
                    key.span(),
                    format!("duplicate argument `mass` (first given at {})", pos(first)),
                ));
            }
            mass = Some((e, key.span()));
            if !c.is_empty() {
                expect_punct(c, ',', "expected `,` or `)` after the point's mass")?;
            }
        }
        match mass {
            Some((e, _)) => Ok(e),
            None => Err(err(
                g.span_close(),
                format!("the point mass needs `mass = ..`, {EXAMPLE}"),
            )),
        }
    })?;
    if !peek_ident(input, "at") {
        return Err(err(
            next_span(input),
            found(
                input,
                &format!("expected `at x = ..` after `point(..)`, {EXAMPLE}"),
            ),
        ));
    }
    take(input)?;
    let var = expect_ident(input, "expected the line coordinate's name after `at`")?;
    expect_punct(input, '=', "expected `=` after the coordinate's name")?;
    let at = parse_expr(input, loc)?;
    expect_semi(input, "the point mass's station")?;
    let ns = name.to_string();
    let span = cx.sp(name.span());
    if let Some((first, _)) = cx.d.point_masses.iter().find(|(p, _)| p.name == ns) {
        let first = first.span;
        cx.duplicate(&format!("point mass `{ns}`"), span, first);
    } else {
        cx.d.point_masses.push((
            PointMass {
                name: ns,
                mass,
                at,
                span,
            },
            Some((var.to_string(), loc.span(var.span()))),
        ));
    }
    Ok(())
}

/// `variants: modes = [INT, ...];`. Entries out of range or repeated are reported each (the
/// list goes on being read); a variant equal to a field's own count is checked in `finish`,
/// fields may come later.
pub(super) fn parse_variants(
    input: ParseStream,
    cx: &mut Cx,
    key_span: SrcSpan,
) -> syn::Result<()> {
    const EXAMPLE: &str = "as in `variants: modes = [1, 2, 8];`";
    expect_punct(
        input,
        ':',
        &format!("expected `:` after `variants`, {EXAMPLE}"),
    )?;
    let key = expect_ident(input, &format!("expected `modes = [..]`, {EXAMPLE}"))?;
    if key != "modes" {
        return Err(err(
            key.span(),
            format!(
                "unknown kind of variant `{key}`{}; expected `modes = [..]`, {EXAMPLE}",
                did_you_mean(&key.to_string(), ["modes"].into_iter())
            ),
        ));
    }
    expect_punct(
        input,
        '=',
        &format!("expected `=` after `modes`, {EXAMPLE}"),
    )?;
    let g = expect_group(
        input,
        Delimiter::Bracket,
        &format!("expected a list of mode counts in `[ ]`, {EXAMPLE}"),
    )?;
    let loc = cx.loc;
    let mut bad: Vec<(SrcSpan, String)> = Vec::new();
    let counts = in_group(&g, |c: ParseStream| {
        let mut counts: Vec<(usize, SrcSpan)> = Vec::new();
        while !c.is_empty() {
            let (n, span) = int_literal(c, "expected a mode count (an integer)")?;
            let span = loc.span(span);
            if !(1..=MAX_MODES as i64).contains(&n) {
                bad.push((
                    span,
                    format!("a variant's mode count must be between 1 and {MAX_MODES}, got {n}"),
                ));
            } else if let Some((_, first)) = counts.iter().find(|(k, _)| *k as i64 == n) {
                bad.push((
                    span,
                    format!(
                        "variant {n} is listed twice (first at {}); list each mode count once",
                        pos(*first)
                    ),
                ));
            } else {
                counts.push((n as usize, span));
            }
            if !c.is_empty() {
                expect_punct(c, ',', "expected `,` or `]` after the mode count")?;
            }
        }
        Ok(counts)
    })?;
    expect_semi(input, "the variants")?;
    for (span, msg) in bad {
        cx.error(span, msg);
    }
    if counts.is_empty() && g.stream().is_empty() {
        cx.error(
            cx.sp(g.span()),
            format!(
                "the list of variants is empty; give at least one mode count, {EXAMPLE}, or \
                 remove the item"
            ),
        );
    }
    let span = join(key_span, cx.sp(g.span_close()));
    match &cx.d.variants {
        Some((_, first)) => {
            let first = *first;
            cx.duplicate("`variants`", key_span, first)
        }
        None => cx.d.variants = Some((counts, span)),
    }
    Ok(())
}

/// `reference: modes = N;`. The count's range is checked here; that it exceeds the fields' own
/// counts and the variants' is checked in `finish` (they may come later).
pub(super) fn parse_reference(
    input: ParseStream,
    cx: &mut Cx,
    key_span: SrcSpan,
) -> syn::Result<()> {
    const EXAMPLE: &str = "as in `reference: modes = 32;`";
    expect_punct(
        input,
        ':',
        &format!("expected `:` after `reference`, {EXAMPLE}"),
    )?;
    let key = expect_ident(input, &format!("expected `modes = N`, {EXAMPLE}"))?;
    if key != "modes" {
        return Err(err(
            key.span(),
            format!(
                "unknown kind of reference `{key}`{}; expected `modes = N`, {EXAMPLE}",
                did_you_mean(&key.to_string(), ["modes"].into_iter())
            ),
        ));
    }
    expect_punct(
        input,
        '=',
        &format!("expected `=` after `modes`, {EXAMPLE}"),
    )?;
    let (n, span) = int_literal(
        input,
        &format!("expected the reference's mode count (an integer), {EXAMPLE}"),
    )?;
    let span = cx.sp(span);
    expect_semi(input, "the reference")?;
    if !(1..=MAX_MODES as i64).contains(&n) {
        cx.error(
            span,
            format!("the reference's mode count must be between 1 and {MAX_MODES}, got {n}"),
        );
        return Ok(());
    }
    let item = join(key_span, span);
    match &cx.d.reference {
        Some((_, first, _)) => {
            let first = *first;
            cx.duplicate("`reference`", key_span, first)
        }
        None => cx.d.reference = Some((n as usize, item, span)),
    }
    Ok(())
}

/// The [`crate::spec::Reference`] of a finished body, refused (at its count) unless it holds
/// more modes than the body and every variant: at least every field's own count, more
/// coordinates in all than the body's own (with one field: more modes), more than every
/// variant's count. `fields` are `(name, count, span)`, `None` for a `table` field without a
/// count.
pub(super) fn finish_reference(
    reference: Option<(usize, SrcSpan, SrcSpan)>,
    fields: &[(&str, Option<usize>, SrcSpan)],
    variants: &[(usize, SrcSpan)],
    out: &mut Vec<crate::error::Diagnostic>,
) -> Option<crate::spec::Reference> {
    let (n, item, at) = reference?;
    let mut bad: Vec<String> = Vec::new();
    let mut refuse = |message: String| bad.push(message);
    for &(name, count, span) in fields {
        match count {
            None => refuse(format!(
                "the reference needs every field's mode count, and the table field `{name}` \
                 (at {}) takes the table's: give it as `table(modes = k)`",
                pos(span)
            )),
            Some(k) if n < k => refuse(format!(
                "the reference's {n} modes are fewer than the field `{name}`'s {k} (at {}); the \
                 reference must have more modes than the body and every variant",
                pos(span)
            )),
            Some(_) => {}
        }
    }
    let own: usize = fields.iter().filter_map(|f| f.1).sum();
    if fields.iter().all(|f| f.1.is_some_and(|k| k <= n)) && n * fields.len() <= own {
        refuse(if fields.len() == 1 {
            format!(
                "the reference's {n} modes are not more than the body's own {own}; the reference \
                 must have more modes than the body and every variant"
            )
        } else {
            format!(
                "the reference's {n} modes in each of the {} fields make {} coordinates, not \
                 more than the body's own {own}; the reference must have more modes than the \
                 body and every variant",
                fields.len(),
                n * fields.len()
            )
        });
    }
    for &(k, span) in variants {
        if n <= k {
            refuse(format!(
                "the reference's {n} modes are not more than variant {k}'s (at {}); the \
                 reference must have more modes than the body and every variant",
                pos(span)
            ));
        }
    }
    let ok = bad.is_empty();
    out.extend(
        bad.into_iter()
            .map(|message| crate::error::Diagnostic { span: at, message }),
    );
    ok.then_some(crate::spec::Reference {
        modes: n,
        span: item,
    })
}

/// `orders: [zero, first];`: only these orders are generated (the first order is taken about
/// the zero-order motion, so it needs `zero`). Every unknown name is reported at itself.
pub(super) fn parse_orders(input: ParseStream, cx: &mut Cx, key_span: SrcSpan) -> syn::Result<()> {
    const EXAMPLE: &str = "as in `orders: [zero, first];`";
    const NAMES: [&str; 3] = ["zero", "first", "full"];
    expect_punct(
        input,
        ':',
        &format!("expected `:` after `orders`, {EXAMPLE}"),
    )?;
    let g = expect_group(
        input,
        Delimiter::Bracket,
        &format!("expected a list of orders in `[ ]`, {EXAMPLE}"),
    )?;
    let loc = cx.loc;
    let mut bad: Vec<(SrcSpan, String)> = Vec::new();
    let names = in_group(&g, |c: ParseStream| {
        let mut names: Vec<String> = Vec::new();
        while !c.is_empty() {
            let id = expect_ident(c, &format!("expected an order, {EXAMPLE}"))?;
            let name = id.to_string();
            if !NAMES.contains(&name.as_str()) {
                bad.push((
                    loc.span(id.span()),
                    format!(
                        "unknown order `{name}`{}; expected `zero`, `first` or `full`",
                        did_you_mean(&name, NAMES.into_iter())
                    ),
                ));
            } else if names.contains(&name) {
                bad.push((
                    loc.span(id.span()),
                    format!("order `{name}` is listed twice"),
                ));
            } else {
                names.push(name);
            }
            if !c.is_empty() {
                expect_punct(c, ',', "expected `,` or `]` after the order")?;
            }
        }
        Ok(names)
    })?;
    expect_semi(input, "the orders")?;
    let span = join(key_span, cx.sp(g.span_close()));
    for (span, msg) in bad {
        cx.error(span, msg);
    }
    let has = |n: &str| names.iter().any(|m| m == n);
    let orders = crate::spec::Orders {
        zero: has("zero"),
        first: has("first"),
        full: has("full"),
    };
    if names.is_empty() && g.stream().is_empty() {
        cx.error(
            cx.sp(g.span()),
            format!("the list of orders is empty, {EXAMPLE}, or remove the item for all of them"),
        );
    } else if orders.first && !orders.zero {
        cx.error(
            span,
            "the first order is taken about the zero-order motion: list `zero` too".to_string(),
        );
    }
    match &cx.d.orders {
        Some((_, first)) => {
            let first = *first;
            cx.duplicate("`orders`", key_span, first)
        }
        None => cx.d.orders = Some((orders, span)),
    }
    Ok(())
}
