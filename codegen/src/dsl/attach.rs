//! Items with arguments: fields and their families, the hub, loads, point masses, variants.

use super::expr::parse_expr;
use super::lex::join;
use super::lex::{Locator, pos};
use super::state::Cx;
use super::suggest::{did_you_mean, list};
use super::tokens::{
    err, expect_end, expect_group, expect_ident, expect_punct, expect_semi, found, in_group,
    int_literal, next_span, peek_ident, take,
};
use super::{FAMILIES, FORCE_DIRS, MAX_MODES};
use crate::spec::{Axis, FieldSpec, ForceDir, LoadKind, LoadSpec, PointMass, ScalarExpr, SrcSpan};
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

pub(super) fn parse_field(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    let name = expect_ident(input, "expected the field's name after `field`")?;
    let ns = name.to_string();
    cx.d.broken.insert(ns.clone());
    expect_punct(input, ':', "expected `:` after the field's name")?;
    let kind = expect_ident(input, "expected `transverse(y)`")?;
    if kind != "transverse" {
        return Err(err(
            kind.span(),
            format!("unknown field kind `{kind}`; expected `transverse(y)` or `transverse(z)`"),
        ));
    }
    let g = expect_group(
        input,
        Delimiter::Parenthesis,
        "expected `(` after `transverse`, as in `transverse(y)`",
    )?;
    let direction = parse_axis(&g, &["y", "z"])?;
    expect_punct(
        input,
        '=',
        "expected `=` and a family, as in `= free_free_beam(modes = 4)`",
    )?;
    let fam = expect_ident(input, &format!("expected a family ({})", list(FAMILIES)))?;
    let fs = fam.to_string();
    if !FAMILIES.contains(&fs.as_str()) {
        return Err(err(
            fam.span(),
            format!(
                "unknown family `{fs}`{}; expected one of {}",
                did_you_mean(&fs, FAMILIES.iter().copied()),
                list(FAMILIES)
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
            "free_free_beam" => crate::spec::Family::FreeFreeBeam { modes },
            "clamped_free_beam" => crate::spec::Family::ClampedFreeBeam { modes },
            _ => crate::spec::Family::Polynomial { modes },
        })
    })?;
    expect_semi(input, "the field's family")?;
    let span = cx.sp(name.span());
    if let Some(first) = cx.d.fields.iter().find(|f| f.name == ns) {
        let first = first.span;
        cx.duplicate(&format!("field `{ns}`"), span, first);
    } else {
        cx.d.broken.remove(&ns);
        cx.d.fields.push(FieldSpec {
            name: ns,
            direction,
            family,
            span,
            kind: Default::default(),
        });
    }
    Ok(())
}

pub(super) fn parse_hub_args(
    c: ParseStream,
    loc: &Locator,
    g: &Group,
) -> syn::Result<(ScalarExpr, ScalarExpr)> {
    let mut mass: Option<(ScalarExpr, Span)> = None;
    let mut inertia: Option<(ScalarExpr, Span)> = None;
    while !c.is_empty() {
        let key = expect_ident(c, "expected `mass = ..` or `inertia = ..`")?;
        let slot = match key.to_string().as_str() {
            "mass" => &mut mass,
            "inertia" => &mut inertia,
            other => {
                return Err(err(
                    key.span(),
                    format!("unknown hub argument `{other}`; expected `mass` or `inertia`"),
                ));
            }
        };
        expect_punct(c, '=', &format!("expected `=` after `{key}`"))?;
        let e = parse_expr(c, loc)?;
        if let Some((_, first)) = slot {
            let first = loc.span(*first);
            return Err(err(
                key.span(),
                format!(
                    "duplicate hub argument `{key}` (first given at {})",
                    pos(first)
                ),
            ));
        }
        *slot = Some((e, key.span()));
        if !c.is_empty() {
            expect_punct(c, ',', "expected `,` or `)` after the hub argument")?;
        }
    }
    match (mass, inertia) {
        (Some((m, _)), Some((i, _))) => Ok((m, i)),
        (m, _) => {
            let missing = if m.is_none() { "mass" } else { "inertia" };
            Err(err(
                g.span_close(),
                format!("the hub needs `{missing} = ..`, as in `hub(mass = 5.0, inertia = 0.2)`"),
            ))
        }
    }
}

pub(super) fn parse_load(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    let loc = cx.loc;
    let name = expect_ident(input, "expected the load's name after `load`")?;
    expect_punct(input, ':', "expected `:` after the load's name")?;
    let kind = expect_ident(input, "expected `torque(z)` or `force(body_y) at x = ..`")?;
    let (kind, var) = match kind.to_string().as_str() {
        "torque" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `torque`, as in `torque(z)`",
            )?;
            let axis = parse_axis(&g, &["x", "y", "z"])?;
            if peek_ident(input, "at") {
                take(input)?;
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
            let dir = in_group(&g, |c: ParseStream| {
                let msg = format!("expected a direction ({})", list(FORCE_DIRS));
                let d = expect_ident(c, &msg)?;
                let dir = match d.to_string().as_str() {
                    "body_x" => ForceDir::BodyX,
                    "body_y" => ForceDir::BodyY,
                    "inertial_x" => ForceDir::InertialX,
                    "inertial_y" => ForceDir::InertialY,
                    other => {
                        return Err(err(
                            d.span(),
                            format!(
                                "{msg}, found `{other}`{}",
                                did_you_mean(other, FORCE_DIRS.iter().copied())
                            ),
                        ));
                    }
                };
                expect_end(c, "expected `)` after the direction")?;
                Ok(dir)
            })?;
            if !peek_ident(input, "at") {
                return Err(err(
                    next_span(input),
                    found(input, "expected `at x = ..` after the force's direction"),
                ));
            }
            take(input)?;
            let var = expect_ident(input, "expected the line coordinate's name after `at`")?;
            expect_punct(input, '=', "expected `=` after the coordinate's name")?;
            let at = parse_expr(input, loc)?;
            (
                LoadKind::Force { dir, at, on: None },
                Some((var.to_string(), loc.span(var.span()))),
            )
        }
        other => {
            return Err(err(
                kind.span(),
                format!("unknown load `{other}`; expected `torque(..)` or `force(..) at x = ..`"),
            ));
        }
    };
    expect_semi(input, "the load")?;
    let ns = name.to_string();
    let span = cx.sp(name.span());
    if let Some((first, _)) = cx.d.loads.iter().find(|(l, _)| l.name == ns) {
        let first = first.span;
        cx.duplicate(&format!("load `{ns}`"), span, first);
    } else {
        cx.d.loads.push((
            LoadSpec {
                name: ns,
                kind,
                span,
            },
            var,
        ));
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
