//! The body and its simple items (motion, origin, param, line, mass_per_length,
//! strain_energy); fields, hub, loads, point masses and variants are in `attach.rs`.

use super::ITEM_KEYS;
use super::attach::{parse_field, parse_hub_args, parse_load, parse_point_mass, parse_variants};
use super::expr::parse_expr;
use super::lex::join;
use super::state::Cx;
use super::suggest::{closest, did_you_mean, list};
use super::tokens::{
    err, expect_end, expect_group, expect_ident, expect_punct, expect_semi, found, in_group,
    next_span, peek_ident, skip_doc_attrs, take,
};
use crate::spec::{Hub, LineDomain, Motion, Origin, Param};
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
        parse_items(body, cx);
        Ok(())
    })?;
    expect_end(
        input,
        "expected the end of the file after the body's closing `}`",
    )
}

pub(super) fn parse_items(input: ParseStream, cx: &mut Cx) {
    while !input.is_empty() {
        let before = input.cursor();
        if let Err(e) = parse_item(input, cx) {
            cx.syn_error(e);
            // Resume at the next item: after a `;`, or at an item keyword (a forgotten `;`
            // must not swallow the next item). Always make progress.
            if input.cursor() == before {
                let _ = take(input);
            }
            while let Some((tt, _)) = input.cursor().token_tree() {
                match &tt {
                    TokenTree::Punct(p) if p.as_char() == ';' => {
                        let _ = take(input);
                        break;
                    }
                    TokenTree::Ident(i) if ITEM_KEYS.iter().any(|k| i == k) => break,
                    _ => {
                        let _ = take(input);
                    }
                }
            }
        }
    }
}

pub(super) fn parse_item(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
    skip_doc_attrs(input, false)?;
    if input.is_empty() {
        return Ok(());
    }
    let key = match input.cursor().ident() {
        Some((k, _)) => k,
        None => {
            return Err(err(
                next_span(input),
                found(input, &format!("expected an item ({})", list(ITEM_KEYS))),
            ));
        }
    };
    take(input)?;
    let ks = key.to_string();
    if let Some(k) = ITEM_KEYS.iter().find(|k| **k == ks) {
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
            expect_punct(input, ':', "expected `:` after `origin`")?;
            let v = expect_ident(input, "expected `mass_center` or `at(x = ..)`")?;
            let (origin, var) = match v.to_string().as_str() {
                "mass_center" => (Origin::MassCenter, None),
                "at" => {
                    let g = expect_group(
                        input,
                        Delimiter::Parenthesis,
                        "expected `(` after `at`, as in `at(x = 0.0)`",
                    )?;
                    let (var, e) = in_group(&g, |c: ParseStream| {
                        let var = expect_ident(
                            c,
                            "expected the line coordinate's name, as in `at(x = 0.0)`",
                        )?;
                        expect_punct(c, '=', "expected `=` after the coordinate's name")?;
                        let e = parse_expr(c, loc)?;
                        expect_end(c, "expected `)` after the origin's station")?;
                        Ok((var, e))
                    })?;
                    (Origin::At(e), Some((var.to_string(), loc.span(var.span()))))
                }
                other => {
                    return Err(err(
                        v.span(),
                        format!("unknown origin `{other}`; expected `mass_center` or `at(x = ..)`"),
                    ));
                }
            };
            expect_semi(input, "the origin")?;
            match &cx.d.origin {
                Some((_, first, _)) => {
                    let first = *first;
                    cx.duplicate("`origin`", key_span, first)
                }
                None => cx.d.origin = Some((origin, key_span, var)),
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
            match &cx.d.line {
                Some(first) => {
                    let first = first.span;
                    cx.duplicate("`line`", key_span, first)
                }
                None => {
                    cx.d.broken.remove(&var.to_string());
                    cx.d.line = Some(LineDomain {
                        var: var.to_string(),
                        start,
                        end,
                        span,
                    })
                }
            }
        }
        "mass_per_length" | "strain_energy" => {
            expect_punct(input, '=', &format!("expected `=` after `{ks}`"))?;
            let e = parse_expr(input, loc)?;
            expect_semi(input, &format!("the value of `{ks}`"))?;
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
        "field" => parse_field(input, cx)?,
        "hub" => {
            let g = expect_group(
                input,
                Delimiter::Parenthesis,
                "expected `(` after `hub`, as in `hub(mass = 5.0, inertia = 0.2)`",
            )?;
            let (mass, inertia) = in_group(&g, |c: ParseStream| parse_hub_args(c, loc, &g))?;
            expect_semi(input, "the hub")?;
            let span = join(key_span, cx.sp(g.span_close()));
            match &cx.d.hub {
                Some(first) => {
                    let first = first.span;
                    cx.duplicate("`hub`", key_span, first)
                }
                None => {
                    cx.d.hub = Some(Hub {
                        mass,
                        inertia,
                        span,
                    })
                }
            }
        }
        "load" => parse_load(input, cx)?,
        "mass" => parse_point_mass(input, cx)?,
        "variants" => parse_variants(input, cx, key_span)?,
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
        other => {
            // A misspelt required item is reported as such, not also as missing.
            if let Some(k) = closest(other, ITEM_KEYS.iter().copied()) {
                cx.d.attempted.insert(k);
            }
            return Err(err(
                key.span(),
                format!(
                    "unknown item `{other}`{}; expected one of {}",
                    did_you_mean(other, ITEM_KEYS.iter().copied()),
                    list(ITEM_KEYS)
                ),
            ));
        }
    }
    Ok(())
}
