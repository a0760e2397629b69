//! The body and its simple items (motion, origin, param, line, mass_per_length,
//! strain_energy), appendages and their items; fields, hub, loads, point masses and variants
//! are in `attach.rs`.

use super::attach::{
    parse_field, parse_hub_args, parse_load, parse_orders, parse_point_mass, parse_reference,
    parse_variants,
};
use super::expr::parse_expr;
use super::lex::{Locator, join};
use super::state::{Cx, DraftAppendage, DraftHub, DraftOrigin};
use super::suggest::{closest, did_you_mean, list};
use super::tokens::{
    err, expect_end, expect_group, expect_ident, expect_punct, expect_semi, found, in_group,
    next_span, peek_ident, peek_punct, skip_doc_attrs, take,
};
use super::{APPENDAGE_KEYS, ITEM_KEYS, PLANAR_ONLY, SPATIAL_KEYS, TOP_KEYS};
use crate::spec::{Axis, LineDomain, ModalTableRef, Motion, Origin, Param, ScalarExpr, SrcSpan};
use proc_macro2::{Delimiter, Spacing, Span, TokenTree};
use syn::parse::ParseStream;

pub(super) fn parse_top(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    skip_doc_attrs(input, true)?;
    if input.is_empty() {
        return Err(err(
            Span::call_site(),
            "expected `body Name { ... }`, found an empty file",
        ));
    }
    let kw = expect_ident(input, "expected `body Name { ... }`")?;
    if kw != "body" {
        return Err(err(
            kw.span(),
            format!("expected `body Name {{ ... }}`, found `{kw}`"),
        ));
    }
    let name = expect_ident(input, "expected the body's name after `body`")?;
    cx.d.name = Some((name.to_string(), cx.sp(name.span())));
    let group = expect_group(
        input,
        Delimiter::Brace,
        "expected `{` after the body's name",
    )?;
    cx.d.close = Some(cx.sp(group.span_close()));
    in_group(&group, |body: ParseStream| {
        parse_items(body, cx, TOP_KEYS, &mut parse_item);
        Ok(())
    })?;
    expect_end(
        input,
        "expected the end of the file after the body's closing `}`",
    )
}

/// Items until the end of `input`, each by `item`; a failed item is reported and parsing
/// resumes after its `;` or at the next of `keys` (a forgotten `;` must not swallow the next
/// item), always making progress.
pub(super) fn parse_items(
    input: ParseStream,
    cx: &mut Cx,
    keys: &[&str],
    item: &mut dyn FnMut(ParseStream, &mut Cx) -> syn::Result<()>,
) {
    while !input.is_empty() {
        let before = input.cursor();
        if let Err(e) = item(input, cx) {
            cx.syn_error(e);
            if input.cursor() == before {
                let _ = take(input);
            }
            while let Some((tt, _)) = input.cursor().token_tree() {
                match &tt {
                    TokenTree::Punct(p) if p.as_char() == ';' => {
                        let _ = take(input);
                        break;
                    }
                    TokenTree::Ident(i) if keys.iter().any(|k| i == k) => break,
                    _ => {
                        let _ = take(input);
                    }
                }
            }
        }
    }
}

/// Whether the body declared `motion: spatial;` in an item before this point: messages about
/// an unknown word list what that motion accepts (planar until said otherwise).
pub(super) fn spatial_so_far(cx: &Cx) -> bool {
    matches!(cx.d.motion, Some((Motion::Spatial, _)))
}

/// A top-level item of either motion kind; what the motion does not take is refused in
/// `finish`, once the motion is known (items come in any order).
pub(super) fn parse_item(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    skip_doc_attrs(input, false)?;
    if input.is_empty() {
        return Ok(());
    }
    let spatial = spatial_so_far(cx);
    let shown = if spatial { SPATIAL_KEYS } else { ITEM_KEYS };
    let key = match input.cursor().ident() {
        Some((k, _)) => k,
        None => {
            return Err(err(
                next_span(input),
                found(input, &format!("expected an item ({})", list(shown))),
            ));
        }
    };
    take(input)?;
    let ks = key.to_string();
    if let Some(k) = TOP_KEYS.iter().find(|k| **k == ks) {
        cx.d.attempted.insert(k);
    }
    let key_span = cx.sp(key.span());
    let loc = cx.loc;
    match ks.as_str() {
        "motion" => {
            expect_punct(input, ':', "expected `:` after `motion`")?;
            let v = expect_ident(input, "expected `planar` or `spatial`")?;
            let m = match v.to_string().as_str() {
                "planar" => Motion::Planar,
                "spatial" => Motion::Spatial,
                other => {
                    return Err(err(
                        v.span(),
                        format!("unknown motion `{other}`; expected `planar` or `spatial`"),
                    ));
                }
            };
            expect_semi(input, "the motion")?;
            match cx.d.motion {
                Some((_, first)) => cx.duplicate("`motion`", key_span, first),
                None => cx.d.motion = Some((m, key_span)),
            }
        }
        "origin" => {
            let origin = parse_origin(input, cx, spatial)?;
            expect_semi(input, "the origin")?;
            match &cx.d.origin {
                Some((_, first)) => {
                    let first = *first;
                    cx.duplicate("`origin`", key_span, first)
                }
                None => cx.d.origin = Some((origin, key_span)),
            }
        }
        "param" => {
            let name = expect_ident(input, "expected the parameter's name after `param`")?;
            let ns = name.to_string();
            // Should the value fail to parse, uses of the name are not errors of their own.
            cx.d.broken.insert(ns.clone());
            expect_punct(input, '=', "expected `=` after the parameter's name")?;
            let value = parse_expr(input, loc)?;
            expect_semi(input, "the parameter's value")?;
            let span = cx.sp(name.span());
            if let Some(first) = cx.d.params.iter().find(|p| p.name == ns) {
                let first = first.span;
                cx.duplicate(&format!("parameter `{ns}`"), span, first);
            } else {
                cx.d.broken.remove(&ns);
                cx.d.params.push(Param {
                    name: ns,
                    value,
                    span,
                });
            }
        }
        "line" => {
            let (line, var) = parse_line(input, cx, key_span)?;
            match &cx.d.line {
                Some(first) => {
                    let first = first.span;
                    cx.duplicate("`line`", key_span, first)
                }
                None => {
                    cx.d.broken.remove(&var);
                    cx.d.line = Some(line)
                }
            }
        }
        "mass_per_length" | "strain_energy" => {
            let e = parse_value(input, cx, &ks)?;
            let slot = if ks == "mass_per_length" {
                &mut cx.d.mass_per_length
            } else {
                &mut cx.d.strain_energy
            };
            match slot {
                Some((_, first)) => {
                    let first = *first;
                    cx.duplicate(&format!("`{ks}`"), key_span, first)
                }
                None => *slot = Some((e, key_span)),
            }
        }
        "field" => {
            let f = parse_field(input, cx, false)?;
            let ns = f.spec.name.clone();
            if let Some(first) = cx.d.fields.iter().find(|g| g.name == ns) {
                let first = first.span;
                cx.duplicate(&format!("field `{ns}`"), f.spec.span, first);
            } else {
                cx.d.broken.remove(&ns);
                cx.d.fields.push(f.spec);
            }
        }
        "hub" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                if spatial {
                    "expected `(` after `hub`, as in `hub(mass = 400.0, center = [0.0, 0.0, \
                     0.0], inertia = [[300.0, 0.0, 0.0], [0.0, 250.0, 0.0], [0.0, 0.0, 350.0]])`"
                } else {
                    "expected `(` after `hub`, as in `hub(mass = 5.0, inertia = 0.2)`"
                },
            )?;
            let (mass, center, inertia) =
                in_group(&g, |c: ParseStream| parse_hub_args(c, loc, &g, spatial))?;
            expect_semi(input, "the hub")?;
            let close = cx.sp(g.span_close());
            let span = join(key_span, close);
            match &cx.d.hub {
                Some(first) => {
                    let first = first.span;
                    cx.duplicate("`hub`", key_span, first)
                }
                None => {
                    cx.d.hub = Some(DraftHub {
                        mass,
                        center,
                        inertia,
                        span,
                        close,
                    })
                }
            }
        }
        "load" => parse_load(input, cx)?,
        "mass" => parse_point_mass(input, cx)?,
        "variants" => parse_variants(input, cx, key_span)?,
        "reference" => parse_reference(input, cx, key_span)?,
        "orders" => parse_orders(input, cx, key_span)?,
        "stiffening" => {
            expect_punct(input, ':', "expected `:` after `stiffening`")?;
            let v = expect_ident(
                input,
                "expected `geometric`, as in `stiffening: geometric;`",
            )?;
            if v != "geometric" {
                return Err(err(
                    v.span(),
                    format!("unknown stiffening `{v}`; expected `geometric`"),
                ));
            }
            expect_semi(input, "the stiffening")?;
            match cx.d.stiffening {
                Some(first) => cx.duplicate("`stiffening`", key_span, first),
                None => cx.d.stiffening = Some(key_span),
            }
        }
        "appendage" => parse_appendage(input, cx, key_span)?,
        other if APPENDAGE_KEYS.contains(&other) => {
            return Err(err(
                key.span(),
                format!(
                    "`{other}` is an item of an appendage (spatial bodies); declare it inside \
                     `appendage NAME {{ .. }}`"
                ),
            ));
        }
        other => {
            // A misspelt required item is reported as such, not also as missing.
            if let Some(k) = closest(other, shown.iter().copied()) {
                cx.d.attempted.insert(k);
            }
            return Err(err(
                key.span(),
                format!(
                    "unknown item `{other}`{}; expected one of {}",
                    did_you_mean(other, shown.iter().copied()),
                    list(shown)
                ),
            ));
        }
    }
    if let Some(k) = PLANAR_ONLY.iter().find(|k| **k == ks) {
        cx.d.planar_only.push((k, key_span));
    }
    Ok(())
}

/// `= expr ;` of a value item (`mass_per_length`, `strain_energy`, `polar_mass_moment`).
pub(super) fn parse_value(input: ParseStream, cx: &mut Cx, ks: &str) -> syn::Result<ScalarExpr> {
    expect_punct(input, '=', &format!("expected `=` after `{ks}`"))?;
    let e = parse_expr(input, cx.loc)?;
    expect_semi(input, &format!("the value of `{ks}`"))?;
    Ok(e)
}

/// `line VAR in a .. b;` after the key; returns the line and its coordinate's name (left in
/// `broken` for the caller to clear once the line is kept).
pub(super) fn parse_line(
    input: ParseStream,
    cx: &mut Cx,
    key_span: SrcSpan,
) -> syn::Result<(LineDomain, String)> {
    let loc = cx.loc;
    let var = expect_ident(input, "expected the line coordinate's name after `line`")?;
    cx.d.broken.insert(var.to_string());
    if !peek_ident(input, "in") {
        return Err(err(
            next_span(input),
            found(input, "expected `in`, as in `line x in 0.0 .. L`"),
        ));
    }
    take(input)?;
    let start = parse_expr(input, loc)?;
    let dots = input.cursor().punct().and_then(|(p, r)| {
        let (q, r2) = r.punct()?;
        let third = r2.punct().map(|(t, _)| t.as_char());
        (p.as_char() == '.'
            && p.spacing() == Spacing::Joint
            && q.as_char() == '.'
            && !(q.spacing() == Spacing::Joint && matches!(third, Some('.' | '='))))
        .then_some(())
    });
    if dots.is_none() {
        return Err(err(
            next_span(input),
            found(input, "expected `..` between the line's bounds"),
        ));
    }
    take(input)?;
    take(input)?;
    let end = parse_expr(input, loc)?;
    expect_semi(input, "the line's bounds")?;
    let span = join(key_span, end.span());
    Ok((
        LineDomain {
            var: var.to_string(),
            start,
            end,
            span,
        },
        var.to_string(),
    ))
}

/// After `origin`: `: mass_center`, `: at(x = ..)` or `: at([x, y, z])`.
fn parse_origin(input: ParseStream, cx: &mut Cx, spatial: bool) -> syn::Result<DraftOrigin> {
    let loc = cx.loc;
    let expected = if spatial {
        "`at([x, y, z])`"
    } else {
        "`mass_center` or `at(x = ..)`"
    };
    expect_punct(input, ':', "expected `:` after `origin`")?;
    let v = expect_ident(input, &format!("expected {expected}"))?;
    match v.to_string().as_str() {
        "mass_center" => Ok(DraftOrigin::Planar(Origin::MassCenter, None)),
        "at" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                if spatial {
                    "expected `(` after `at`, as in `at([1.0, 0.0, 0.0])`"
                } else {
                    "expected `(` after `at`, as in `at(x = 0.0)`"
                },
            )?;
            in_group(&g, |c: ParseStream| {
                if c.cursor().group(Delimiter::Bracket).is_some() {
                    let p = parse_vec3(c, loc, "the origin", "`at([1.0, 0.0, 0.0])`")?;
                    expect_end(c, "expected `)` after the origin's point")?;
                    return Ok(DraftOrigin::Point(p.0));
                }
                let var = expect_ident(
                    c,
                    if spatial {
                        "expected a point, as in `at([1.0, 0.0, 0.0])`"
                    } else {
                        "expected the line coordinate's name, as in `at(x = 0.0)`"
                    },
                )?;
                expect_punct(c, '=', "expected `=` after the coordinate's name")?;
                let e = parse_expr(c, loc)?;
                expect_end(c, "expected `)` after the origin's station")?;
                Ok(DraftOrigin::Planar(
                    Origin::At(e),
                    Some((var.to_string(), loc.span(var.span()))),
                ))
            })
        }
        other => Err(err(
            v.span(),
            format!("unknown origin `{other}`; expected {expected}"),
        )),
    }
}

/// `[e, e, e]` (a trailing comma allowed): three expressions and the bracket's span. `what`
/// and `example` name it in messages.
pub(super) fn parse_vec3(
    input: ParseStream,
    loc: &Locator,
    what: &str,
    example: &str,
) -> syn::Result<([ScalarExpr; 3], SrcSpan)> {
    let g = expect_group(
        input,
        Delimiter::Bracket,
        &format!("expected {what} as three components in `[ ]`, as in {example}"),
    )?;
    let items = in_group(&g, |c: ParseStream| {
        let mut items = Vec::new();
        while !c.is_empty() {
            items.push(parse_expr(c, loc)?);
            if !c.is_empty() {
                expect_punct(c, ',', "expected `,` or `]` after the component")?;
            }
        }
        Ok(items)
    })?;
    let n = items.len();
    let v: [ScalarExpr; 3] = items.try_into().map_err(|_| {
        err(
            g.span(),
            format!("{what} has {n} components; give three, as in {example}"),
        )
    })?;
    Ok((v, loc.span(g.span())))
}

/// `appendage NAME { item* }` after the key.
fn parse_appendage(input: ParseStream, cx: &mut Cx, key_span: SrcSpan) -> syn::Result<()> {
    let name = expect_ident(
        input,
        "expected the appendage's name after `appendage`, as in `appendage right { .. }`",
    )?;
    let g = expect_group(
        input,
        Delimiter::Brace,
        "expected `{` after the appendage's name, as in `appendage right { .. }`",
    )?;
    let close = cx.sp(g.span_close());
    let mut app = DraftAppendage {
        name: name.to_string(),
        name_span: cx.sp(name.span()),
        span: join(key_span, close),
        close,
        root: None,
        direction: None,
        line: None,
        mass_per_length: None,
        polar_mass_moment: None,
        fields: Vec::new(),
        strain_energy: None,
        modal_table: None,
        attempted: Default::default(),
    };
    in_group(&g, |body: ParseStream| {
        parse_items(body, cx, APPENDAGE_KEYS, &mut |i, cx| {
            parse_appendage_item(i, cx, &mut app)
        });
        Ok(())
    })?;
    match cx.d.appendages.iter().find(|a| a.name == app.name) {
        Some(first) => {
            let first = first.name_span;
            cx.duplicate(&format!("appendage `{}`", app.name), app.name_span, first)
        }
        None => cx.d.appendages.push(app),
    }
    Ok(())
}

/// One item inside `appendage NAME { .. }`.
fn parse_appendage_item(
    input: ParseStream,
    cx: &mut Cx,
    app: &mut DraftAppendage,
) -> syn::Result<()> {
    skip_doc_attrs(input, false)?;
    if input.is_empty() {
        return Ok(());
    }
    let key = match input.cursor().ident() {
        Some((k, _)) => k,
        None => {
            return Err(err(
                next_span(input),
                found(
                    input,
                    &format!(
                        "expected an item of the appendage ({})",
                        list(APPENDAGE_KEYS)
                    ),
                ),
            ));
        }
    };
    take(input)?;
    let ks = key.to_string();
    if let Some(k) = APPENDAGE_KEYS.iter().find(|k| **k == ks) {
        app.attempted.insert(k);
    }
    let key_span = cx.sp(key.span());
    let loc = cx.loc;
    let dup = |cx: &mut Cx, what: &str, first: Option<SrcSpan>| match first {
        Some(first) => {
            cx.duplicate(what, key_span, first);
            false
        }
        None => true,
    };
    match ks.as_str() {
        "root" => {
            expect_punct(input, '=', "expected `=` after `root`")?;
            let (v, _) = parse_vec3(input, loc, "the root", "`root = [1.0, 0.0, 0.0]`")?;
            expect_semi(input, "the root")?;
            if dup(cx, "`root`", app.root.as_ref().map(|r| r.1)) {
                app.root = Some((v, key_span));
            }
        }
        "direction" => {
            expect_punct(
                input,
                '=',
                "expected `=` after `direction`, as in `direction = x;`",
            )?;
            const EXPECTED: &str = "expected the line's axis (`x`, `-x`, `y`, `-y`, `z`, `-z`)";
            let minus = if peek_punct(input, '-') {
                Some(cx.sp(take(input)?.span()))
            } else {
                None
            };
            let a = expect_ident(input, EXPECTED)?;
            let axis = match a.to_string().as_str() {
                "x" => Axis::X,
                "y" => Axis::Y,
                "z" => Axis::Z,
                other => return Err(err(a.span(), format!("{EXPECTED}, found `{other}`"))),
            };
            let aspan = cx.sp(a.span());
            let vspan = minus.map_or(aspan, |m| join(m, aspan));
            expect_semi(input, "the direction")?;
            if dup(cx, "`direction`", app.direction.as_ref().map(|d| d.1)) {
                let sign = if minus.is_some() { -1.0 } else { 1.0 };
                app.direction = Some(((axis, sign), vspan));
            }
        }
        "line" => {
            let (line, var) = parse_line(input, cx, key_span)?;
            if dup(cx, "`line`", app.line.as_ref().map(|l| l.span)) {
                cx.d.broken.remove(&var);
                app.line = Some(line);
            }
        }
        "mass_per_length" | "polar_mass_moment" | "strain_energy" => {
            let e = parse_value(input, cx, &ks)?;
            let slot = match ks.as_str() {
                "mass_per_length" => &mut app.mass_per_length,
                "polar_mass_moment" => &mut app.polar_mass_moment,
                _ => &mut app.strain_energy,
            };
            match slot {
                Some((_, first)) => {
                    let first = *first;
                    cx.duplicate(&format!("`{ks}`"), key_span, first)
                }
                None => *slot = Some((e, key_span)),
            }
        }
        "modal_table" => {
            expect_punct(
                input,
                '=',
                "expected `=` after `modal_table`, as in `modal_table = \"tables/appendage.csv\";`",
            )?;
            let lit: syn::LitStr = input.parse().map_err(|_| {
                err(
                    next_span(input),
                    found(
                        input,
                        "expected the table's path as a string, as in `modal_table = \
                         \"tables/appendage.csv\";` (relative to this file's folder)",
                    ),
                )
            })?;
            let span = cx.sp(lit.span());
            expect_semi(input, "the modal table's path")?;
            let table = ModalTableRef {
                path: lit.value(),
                span,
            };
            if dup(cx, "`modal_table`", app.modal_table.as_ref().map(|t| t.1)) {
                app.modal_table = Some((table, key_span));
            }
        }
        "field" => {
            let f = parse_field(input, cx, true)?;
            let ns = f.spec.name.clone();
            // Field names are unique across the body: the elastic coordinates are named by them.
            let first = app
                .fields
                .iter()
                .chain(cx.d.appendages.iter().flat_map(|a| &a.fields))
                .find(|g| g.spec.name == ns)
                .map(|g| g.spec.span);
            match first {
                Some(first) => cx.duplicate(&format!("field `{ns}`"), f.spec.span, first),
                None => {
                    cx.d.broken.remove(&ns);
                    app.fields.push(f);
                }
            }
        }
        other if TOP_KEYS.contains(&other) => {
            return Err(err(
                key.span(),
                format!(
                    "`{other}` is an item of the body, not of an appendage; declare it outside \
                     `appendage {} {{ .. }}`",
                    app.name
                ),
            ));
        }
        other => {
            if let Some(k) = closest(other, APPENDAGE_KEYS.iter().copied()) {
                app.attempted.insert(k);
            }
            return Err(err(
                key.span(),
                format!(
                    "unknown item `{other}` in appendage `{}`{}; expected one of {}",
                    app.name,
                    did_you_mean(other, APPENDAGE_KEYS.iter().copied()),
                    list(APPENDAGE_KEYS)
                ),
            ));
        }
    }
    Ok(())
}
