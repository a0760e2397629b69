//! The `.body` language: Rust tokens (so `//` comments, literals and spans come from
//! proc-macro2), parsed with `syn` into a [`BodySpec`].
//!
//! Grammar (items in any order inside the braces; `//` and `/* */` comments are dropped by the
//! tokenizer, `///` and `//!` doc comments are accepted and ignored):
//!
//! ```text
//! file    := "//!"* "///"* "body" IDENT "{" ("///"* item)* "}"
//! item    := "motion" ":" ("planar" | "spatial") ";"
//!          | "origin" ":" ("mass_center" | "at" "(" IDENT "=" expr ")") ";"
//!          | "param" IDENT "=" expr ";"
//!          | "line" IDENT "in" expr ".." expr ";"
//!          | "mass_per_length" "=" expr ";"
//!          | "field" IDENT ":" "transverse" "(" ("y" | "z") ")" "=" family ";"
//!          | "strain_energy" "=" expr ";"
//!          | "hub" "(" hubarg ("," hubarg)* ","? ")" ";"      (mass and inertia, once each)
//!          | "load" IDENT ":" "torque" "(" ("x" | "y" | "z") ")" ";"
//!          | "load" IDENT ":" "force" "(" DIR ")" "at" IDENT "=" expr ";"
//! hubarg  := ("mass" | "inertia") "=" expr
//! DIR     := "body_x" | "body_y" | "inertial_x" | "inertial_y"
//! family  := ("free_free_beam" | "clamped_free_beam") "(" "modes" "=" INT ")"   (1..=64)
//!          | "polynomial" "(" ("modes" "=" INT | "degree" "=" INT) ")"        (degree 2..=65)
//! expr    := term (("+" | "-") term)*
//! term    := unary (("*" | "/") unary)*
//! unary   := "-" unary | primary
//! primary := NUMBER | IDENT | "(" expr ")"
//!          | ("sin" | "cos" | "sqrt" | "exp") "(" expr ")"
//!          | "powi" "(" expr "," "-"? INT ")"
//!          | ("dx" | "dx2") "(" IDENT ")"
//! NUMBER  := integer or float literal without suffix, finite as f64
//! ```
//!
//! Required: motion, origin, line, mass_per_length, at least one field, strain_energy; the
//! `IDENT` after `at` must be the line coordinate. Names: a parameter sees earlier parameters;
//! line bounds, the origin, hub and force stations see all parameters; mass_per_length also the
//! line coordinate; strain_energy also the fields (bare `w` is the field's value).
//!
//! Syntax errors are recovered from at the next `;` or item keyword, and name checks run over
//! everything that parsed, so one [`SourceError`] carries every problem in the file.

use crate::error::{Diagnostic, SourceError};
use crate::spec::{
    Axis, BinOp, BodySpec, FieldSpec, ForceDir, Func, Hub, LineDomain, LoadKind, LoadSpec, Motion,
    Origin, Param, ScalarExpr, SrcSpan,
};
use proc_macro2::{Delimiter, Group, Ident, Literal, Spacing, Span, TokenStream, TokenTree};
use std::cell::Cell;
use std::collections::HashSet;
use std::path::Path;
use std::str::FromStr;
use syn::parse::{ParseStream, Parser};

/// Largest number of modes a field may declare (generated matrices grow as modes squared).
pub const MAX_MODES: usize = 64;

/// Parenthesis and unary-minus nesting allowed in one expression; deeper input is rejected
/// rather than risking a stack overflow in the recursive descent.
const MAX_DEPTH: usize = 64;

const ITEM_KEYS: &[&str] = &[
    "motion",
    "origin",
    "param",
    "line",
    "mass_per_length",
    "field",
    "strain_energy",
    "hub",
    "load",
];

const FUNCTIONS: &[&str] = &["sin", "cos", "sqrt", "exp", "powi", "dx", "dx2"];

const FAMILIES: &[&str] = &["free_free_beam", "clamped_free_beam", "polynomial"];

const FORCE_DIRS: &[&str] = &["body_x", "body_y", "inertial_x", "inertial_y"];

const ALLOWED: &str = "expressions may use numbers, names, `+ - * /`, unary `-`, parentheses, \
     `sin cos sqrt exp` (one argument), `powi(e, k)` (k an integer literal), and in \
     `strain_energy` a field `w`, `dx(w)`, `dx2(w)`";

/// Reads and parses a `.body` file; returns the spec and the source text (for later errors).
/// A read failure becomes a [`SourceError`] with an empty span and the I/O message.
pub fn parse_file(path: &Path) -> Result<(BodySpec, String), SourceError> {
    let source = std::fs::read_to_string(path).map_err(|e| {
        SourceError::single(
            path,
            "",
            SrcSpan::default(),
            format!("cannot read `{}`: {e}", path.display()),
        )
    })?;
    let spec = parse_body(path, &source)?;
    Ok((spec, source))
}

/// Parses the text of a `.body` file. `path` is only recorded (in the spec and in errors).
/// Every syntax and name error found is returned together, sorted by position.
pub fn parse_body(path: &Path, source: &str) -> Result<BodySpec, SourceError> {
    let loc = Locator::new(source);
    LAST.set(None);
    let mut cx = Cx {
        loc: &loc,
        d: Draft::default(),
        diags: Vec::new(),
    };
    let tokens = match too_deep(source) {
        Some(at) => Err(Ok(at)),
        None => TokenStream::from_str(source).map_err(|e| Err(e.span())),
    };
    match tokens {
        Ok(tokens) => {
            let res = (|input: ParseStream| parse_top(input, &mut cx)).parse2(tokens);
            if let Err(e) = res {
                cx.syn_error(e);
            }
        }
        Err(Ok(at)) => cx.error(
            loc.at(at),
            format!("brackets nested more than {MAX_NESTING} deep"),
        ),
        Err(Err(span)) => {
            let span = loc.span(span);
            cx.diags.push(Diagnostic {
                span,
                message: "cannot split the file into tokens here: unbalanced `(`, `[` or `{`, \
                          an unterminated string or block comment, or a character that is \
                          not a Rust token"
                    .into(),
            });
        }
    }
    let Cx { d, mut diags, .. } = cx;
    let spec = finish(d, path, &mut diags);
    diags.sort_by_key(|d| (d.span.start, d.span.end));
    diags.dedup();
    match spec {
        Some(spec) if diags.is_empty() => Ok(spec),
        _ => {
            let mut err = SourceError::new(path, source);
            if diags.is_empty() {
                // Unreachable by construction (a missing item always adds a diagnostic), but a
                // bare failure without a message would be worse than this one.
                err.push(loc.end(), "incomplete body");
            }
            err.diagnostics = diags;
            Err(err)
        }
    }
}

/// Bracket nesting accepted in a file. proc-macro2's lexer and syn's token buffer recurse
/// per level, so absurd nesting would overflow the stack before any depth check of ours.
const MAX_NESTING: usize = 128;

/// Byte offset of the first bracket nested deeper than [`MAX_NESTING`], skipping comments and
/// strings (roughly: this is a guard, the tokenizer has the last word).
fn too_deep(src: &str) -> Option<usize> {
    let b = src.as_bytes();
    let (mut depth, mut i) = (0usize, 0usize);
    while i < b.len() {
        match (b[i], b.get(i + 1)) {
            (b'/', Some(b'/')) => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            (b'/', Some(b'*')) => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 1;
            }
            (b'"', _) => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
            }
            (b'(' | b'[' | b'{', _) => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(i);
                }
            }
            (b')' | b']' | b'}', _) => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

// ---------------------------------------------------------------------------------------------
// Spans

/// Turns proc-macro2 spans into [`SrcSpan`]s of this source. Byte offsets are recomputed from
/// line and column because `Span::byte_range` is relative to a per-thread source map that
/// accumulates every string ever tokenised on the thread.
struct Locator<'s> {
    src: &'s str,
    line_starts: Vec<usize>,
    /// Nodes of the expression being parsed (see [`MAX_NODES`]).
    nodes: Cell<usize>,
}

impl<'s> Locator<'s> {
    fn new(src: &'s str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(src.match_indices('\n').map(|(i, _)| i + 1));
        Locator {
            src,
            line_starts,
            nodes: Cell::new(0),
        }
    }

    /// Byte offset of a 1-based line and 0-based char column.
    fn offset(&self, line: usize, column: usize) -> usize {
        let Some(&start) = line.checked_sub(1).and_then(|l| self.line_starts.get(l)) else {
            return self.src.len();
        };
        self.src[start..]
            .char_indices()
            .nth(column)
            .map_or(self.src.len(), |(b, _)| start + b)
    }

    /// The empty span at a byte offset.
    fn at(&self, offset: usize) -> SrcSpan {
        let offset = offset.min(self.src.len());
        let l = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[l];
        let column = self.src.get(start..offset).map_or(0, |s| s.chars().count());
        SrcSpan {
            start: offset,
            end: offset,
            line: l + 1,
            column: column + 1,
        }
    }

    fn end(&self) -> SrcSpan {
        self.at(self.src.len())
    }

    fn span(&self, s: Span) -> SrcSpan {
        // `call_site` marks "end of input" in syn's errors at the top level.
        if s.byte_range() == (0..0) {
            return self.end();
        }
        let (a, b) = (s.start(), s.end());
        let start = self.offset(a.line, a.column);
        let end = self.offset(b.line, b.column).max(start);
        SrcSpan {
            start,
            end,
            line: a.line,
            column: a.column + 1,
        }
    }
}

/// From the start of `a` to the end of `b`.
fn join(a: SrcSpan, b: SrcSpan) -> SrcSpan {
    SrcSpan {
        end: b.end.max(a.end),
        ..a
    }
}

fn pos(s: SrcSpan) -> String {
    format!("{}:{}", s.line, s.column)
}

fn set_span(e: &mut ScalarExpr, s: SrcSpan) {
    match e {
        ScalarExpr::Neg(_, sp) | ScalarExpr::Bin(_, _, _, sp) | ScalarExpr::Call(_, _, sp) => {
            *sp = s
        }
        _ => {}
    }
}

// ---------------------------------------------------------------------------------------------
// Parsing state

/// The coordinate name written in `at(x = ..)` or `at x = ..`, checked against the line's.
type Station = Option<(String, SrcSpan)>;

/// What the items parsed so far declared; checked and assembled by [`finish`].
#[derive(Default)]
struct Draft {
    name: Option<(String, SrcSpan)>,
    /// The body's closing brace: where "missing item" errors point.
    close: Option<SrcSpan>,
    motion: Option<(Motion, SrcSpan)>,
    /// The origin and, for `at(x = ..)`, the coordinate name used.
    origin: Option<(Origin, SrcSpan, Station)>,
    params: Vec<Param>,
    line: Option<LineDomain>,
    mass_per_length: Option<(ScalarExpr, SrcSpan)>,
    fields: Vec<FieldSpec>,
    strain_energy: Option<(ScalarExpr, SrcSpan)>,
    hub: Option<Hub>,
    /// Loads and, for forces, the coordinate name used after `at`.
    loads: Vec<(LoadSpec, Station)>,
    /// Names whose declaration failed to parse: not reported again as unknown where used.
    broken: HashSet<String>,
    /// Item keys seen, parsed or not (a broken required item is not also "missing").
    attempted: HashSet<&'static str>,
}

struct Cx<'a> {
    loc: &'a Locator<'a>,
    d: Draft,
    diags: Vec<Diagnostic>,
}

impl Cx<'_> {
    fn syn_error(&mut self, e: syn::Error) {
        for m in e {
            let mut span = self.loc.span(m.span());
            if m.to_string().starts_with("expected `;`") {
                span = self.loc.at(span.end);
            }
            self.diags.push(Diagnostic {
                span,
                message: m.to_string(),
            });
        }
    }

    fn error(&mut self, span: SrcSpan, message: impl Into<String>) {
        self.diags.push(Diagnostic {
            span,
            message: message.into(),
        });
    }

    fn sp(&self, s: Span) -> SrcSpan {
        self.loc.span(s)
    }

    fn duplicate(&mut self, what: &str, second: SrcSpan, first: SrcSpan) {
        self.error(
            second,
            format!("duplicate {what} (first given at {})", pos(first)),
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Token helpers

fn err(span: Span, msg: impl std::fmt::Display) -> syn::Error {
    syn::Error::new(span, msg)
}

/// Runs `f` on the inside of `g` as a parse of its own. syn's `parenthesized!` would share the
/// parent's "unexpected token" state, so an inner error that we recover from would resurface
/// as a spurious error at the end; a separate parse keeps recovery local.
fn in_group<T>(g: &Group, f: impl FnOnce(ParseStream) -> syn::Result<T>) -> syn::Result<T> {
    let close = g.span_close();
    let res = f.parse2(g.stream());
    LAST.set(Some(g.span()));
    res.map_err(|e| {
        // End-of-input errors inside the group carry `call_site`; point them at the `)`.
        let mut out: Option<syn::Error> = None;
        for m in e {
            let m = if m.span().byte_range() == (0..0) {
                err(close, m)
            } else {
                m
            };
            match &mut out {
                None => out = Some(m),
                Some(o) => o.combine(m),
            }
        }
        out.unwrap_or_else(|| err(close, "parse error"))
    })
}

fn next_span(input: ParseStream) -> Span {
    input.cursor().span()
}

thread_local! {
    /// Span of the token consumed last, so that a missing `;` is reported just after the
    /// value it should end (as rustc does), not at the next item, possibly lines below.
    static LAST: Cell<Option<Span>> = const { Cell::new(None) };
}

fn take(input: ParseStream) -> syn::Result<TokenTree> {
    let tt = input.parse::<TokenTree>()?;
    LAST.set(Some(tt.span()));
    Ok(tt)
}

fn peek_punct(input: ParseStream, ch: char) -> bool {
    input
        .cursor()
        .punct()
        .is_some_and(|(p, _)| p.as_char() == ch)
}

fn peek_ident(input: ParseStream, name: &str) -> bool {
    input.cursor().ident().is_some_and(|(i, _)| i == name)
}

/// Any identifier, keywords included (`in`, `as`, `if` are ours to judge).
fn expect_ident(input: ParseStream, msg: &str) -> syn::Result<Ident> {
    match input.cursor().ident() {
        Some((i, _)) => {
            take(input)?;
            Ok(i)
        }
        None => Err(err(next_span(input), found(input, msg))),
    }
}

/// The message plus what was found instead, e.g. "expected `;`, found `param`".
fn found(input: ParseStream, msg: &str) -> String {
    match input.cursor().token_tree() {
        None => format!("{msg}, found the end of the input"),
        Some((TokenTree::Group(g), _)) => {
            let open = match g.delimiter() {
                Delimiter::Parenthesis => "(",
                Delimiter::Brace => "{",
                Delimiter::Bracket => "[",
                Delimiter::None => "group",
            };
            format!("{msg}, found `{open}`")
        }
        Some((t, _)) => format!("{msg}, found `{t}`"),
    }
}

/// A single-character punctuation that is not the start of a longer operator (`::`, `==`,
/// `=>`, `..=`); returns its span.
fn expect_punct(input: ParseStream, ch: char, msg: &str) -> syn::Result<Span> {
    if let Some((p, rest)) = input.cursor().punct() {
        let next = if p.spacing() == Spacing::Joint {
            rest.punct().map(|(q, _)| q.as_char())
        } else {
            None
        };
        let glued = match ch {
            ':' => next == Some(':'),
            '=' => matches!(next, Some('=' | '>')),
            _ => false,
        };
        if p.as_char() == ch && !glued {
            take(input)?;
            return Ok(p.span());
        }
    }
    Err(err(next_span(input), found(input, msg)))
}

/// On failure the error sits on the previous token; [`Cx::syn_error`] moves it to its end.
fn expect_semi(input: ParseStream, after: &str) -> syn::Result<Span> {
    expect_punct(input, ';', &format!("expected `;` after {after}")).map_err(|e| match LAST.get() {
        Some(last) => err(last, e),
        None => e,
    })
}

fn expect_group(input: ParseStream, delim: Delimiter, msg: &str) -> syn::Result<Group> {
    if input.cursor().group(delim).is_some()
        && let TokenTree::Group(g) = take(input)?
    {
        return Ok(g);
    }
    Err(err(next_span(input), found(input, msg)))
}

fn expect_end(input: ParseStream, msg: &str) -> syn::Result<()> {
    if input.is_empty() {
        Ok(())
    } else {
        Err(err(next_span(input), found(input, msg)))
    }
}

/// Accepts `///` doc comments (which the tokenizer turns into `#[doc = ".."]`), and `//!` with
/// `inner`; rejects any other attribute.
fn skip_doc_attrs(input: ParseStream, inner: bool) -> syn::Result<()> {
    while peek_punct(input, '#') {
        let attrs = if inner
            && input
                .cursor()
                .punct()
                .is_some_and(|(_, r)| r.punct().is_some())
        {
            syn::Attribute::parse_inner(input)?
        } else {
            syn::Attribute::parse_outer(input)?
        };
        for a in attrs {
            if !a.path().is_ident("doc") {
                let span = a.pound_token.span;
                return Err(err(
                    span,
                    "attributes are not allowed; only `///` doc comments, which are ignored",
                ));
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Items

fn parse_top(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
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

fn parse_items(input: ParseStream, cx: &mut Cx) {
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

fn parse_item(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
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
        other => {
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

fn list(items: &[&str]) -> String {
    items
        .iter()
        .map(|s| format!("`{s}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn parse_axis(g: &Group, allowed: &[&str]) -> syn::Result<Axis> {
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

fn parse_field(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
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
        });
    }
    Ok(())
}

fn parse_hub_args(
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

fn parse_load(input: ParseStream, cx: &mut Cx) -> syn::Result<()> {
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
                LoadKind::Force { dir, at },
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

/// An integer literal without suffix, optionally negated (`-2`); returns it and its span.
fn int_literal(c: ParseStream, msg: &str) -> syn::Result<(i64, Span)> {
    let neg = if peek_punct(c, '-') {
        Some(take(c)?.span())
    } else {
        None
    };
    let Some((lit, _)) = c.cursor().literal() else {
        return Err(err(next_span(c), found(c, msg)));
    };
    take(c)?;
    let span = neg.and_then(|n| n.join(lit.span())).unwrap_or(lit.span());
    match syn::Lit::new(lit) {
        syn::Lit::Int(i) if i.suffix().is_empty() => {
            let v: i64 = i
                .base10_parse()
                .map_err(|_| err(span, "integer out of range"))?;
            Ok((if neg.is_some() { -v } else { v }, span))
        }
        _ => Err(err(
            span,
            format!("{msg} (an integer literal without suffix)"),
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Expressions

/// Operands and operators allowed in one expression. Every later pass recurses over the tree
/// (as does its `Drop`), so a long chain must not reach the depth of the thread's stack.
const MAX_NODES: usize = 512;

fn parse_expr(input: ParseStream, loc: &Locator) -> syn::Result<ScalarExpr> {
    loc.nodes.set(0);
    parse_binary(input, loc, 1, 0)
}

fn count_node(input: ParseStream, loc: &Locator) -> syn::Result<()> {
    loc.nodes.set(loc.nodes.get() + 1);
    if loc.nodes.get() > MAX_NODES {
        return Err(err(
            next_span(input),
            format!("expression longer than {MAX_NODES} operands and operators"),
        ));
    }
    Ok(())
}

fn parse_binary(
    input: ParseStream,
    loc: &Locator,
    min_prec: u8,
    depth: usize,
) -> syn::Result<ScalarExpr> {
    let mut lhs = parse_unary(input, loc, depth)?;
    while let Some((op, prec)) = peek_binop(input)? {
        if prec < min_prec {
            break;
        }
        count_node(input, loc)?;
        take(input)?;
        // Left associative: the right operand binds only tighter operators.
        let rhs = parse_binary(input, loc, prec + 1, depth)?;
        let span = join(lhs.span(), rhs.span());
        lhs = ScalarExpr::Bin(op, Box::new(lhs), Box::new(rhs), span);
    }
    Ok(lhs)
}

/// The binary operator next in the input, `None` where the expression ends, or an error for
/// Rust operators and postfix forms the DSL does not have.
fn peek_binop(input: ParseStream) -> syn::Result<Option<(BinOp, u8)>> {
    let c = input.cursor();
    if let Some((i, _)) = c.ident() {
        if i == "as" {
            return Err(err(
                i.span(),
                format!("casts (`as`) are not allowed; {ALLOWED}"),
            ));
        }
        return Ok(None);
    }
    if let Some((_, sp, _)) = c.group(Delimiter::Bracket) {
        return Err(err(
            sp.join(),
            format!("indexing is not allowed; {ALLOWED}"),
        ));
    }
    if let Some((_, sp, _)) = c.group(Delimiter::Parenthesis) {
        return Err(err(
            sp.join(),
            "expected an operator before `(`; only `sin cos sqrt exp powi dx dx2` can be called",
        ));
    }
    let Some((p, rest)) = c.punct() else {
        return Ok(None);
    };
    let ch = p.as_char();
    let next = if p.spacing() == Spacing::Joint {
        rest.punct().map(|(q, _)| q.as_char())
    } else {
        None
    };
    let span = match rest.punct() {
        Some((q, _)) if next.is_some() => p.span().join(q.span()).unwrap_or(p.span()),
        _ => p.span(),
    };
    let op = match (ch, next) {
        ('*', Some('*')) => {
            return Err(err(span, "`**` is not allowed; write `powi(base, k)`"));
        }
        ('^', _) => return Err(err(span, "`^` is not allowed; write `powi(base, k)`")),
        ('+' | '-' | '*' | '/' | '%' | '&' | '|' | '<' | '>', Some('=')) | ('-', Some('>')) => {
            return Err(err(
                span,
                format!("`{ch}{}` is not allowed; {ALLOWED}", next.unwrap_or(' ')),
            ));
        }
        ('+', _) => (BinOp::Add, 1),
        ('-', _) => (BinOp::Sub, 1),
        ('*', _) => (BinOp::Mul, 2),
        ('/', _) => (BinOp::Div, 2),
        // `..` ends a line bound; `;` `,` end the expression; a lone `=` is the caller's.
        ('.', Some('.')) | (';' | ',', _) | ('=', None) => return Ok(None),
        ('.', _) => {
            return Err(err(
                span,
                "method calls and field access are not allowed: write `powi(x, 2)`, not \
                 `x.powi(2)`",
            ));
        }
        _ => {
            let op = match next {
                Some(n) => format!("{ch}{n}"),
                None => ch.to_string(),
            };
            return Err(err(span, format!("`{op}` is not allowed; {ALLOWED}")));
        }
    };
    Ok(Some(op))
}

fn parse_unary(input: ParseStream, loc: &Locator, depth: usize) -> syn::Result<ScalarExpr> {
    count_node(input, loc)?;
    if depth > MAX_DEPTH {
        return Err(err(
            next_span(input),
            format!("expression nested more than {MAX_DEPTH} deep"),
        ));
    }
    if peek_punct(input, '-') {
        let minus = loc.span(take(input)?.span());
        let e = parse_unary(input, loc, depth + 1)?;
        let span = join(minus, e.span());
        return Ok(ScalarExpr::Neg(Box::new(e), span));
    }
    parse_primary(input, loc, depth)
}

const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "yield",
];

fn parse_primary(input: ParseStream, loc: &Locator, depth: usize) -> syn::Result<ScalarExpr> {
    let c = input.cursor();
    if let Some((lit, _)) = c.literal() {
        take(input)?;
        return number(lit, loc);
    }
    if let Some((id, rest)) = c.ident() {
        take(input)?;
        let name = id.to_string();
        if RUST_KEYWORDS.contains(&name.as_str()) {
            return Err(err(
                id.span(),
                format!("`{name}` is not allowed in an expression; {ALLOWED}"),
            ));
        }
        if rest.group(Delimiter::Parenthesis).is_some() {
            return parse_call(id, input, loc, depth);
        }
        if let Some((p, r)) = rest.punct() {
            if p.as_char() == '!' {
                return Err(err(p.span(), format!("macros are not allowed; {ALLOWED}")));
            }
            let path = p.as_char() == ':'
                && p.spacing() == Spacing::Joint
                && r.punct().is_some_and(|(q, _)| q.as_char() == ':');
            if path {
                return Err(err(
                    p.span(),
                    format!("paths (`::`) are not allowed; {ALLOWED}"),
                ));
            }
        }
        return Ok(ScalarExpr::Name(name, loc.span(id.span())));
    }
    if let Some((tt, _)) = c.token_tree() {
        if let TokenTree::Group(g) = tt {
            take(input)?;
            return match g.delimiter() {
                Delimiter::Parenthesis => {
                    let mut e = in_group(&g, |c: ParseStream| {
                        if c.is_empty() {
                            return Err(err(g.span(), "expected an expression inside `( )`"));
                        }
                        let e = parse_binary(c, loc, 1, depth + 1)?;
                        expect_end(c, "expected `)`; tuples are not allowed")?;
                        Ok(e)
                    })?;
                    set_span(&mut e, loc.span(g.span()));
                    Ok(e)
                }
                Delimiter::Bracket => {
                    Err(err(g.span(), format!("arrays are not allowed; {ALLOWED}")))
                }
                _ => Err(err(g.span(), format!("blocks are not allowed; {ALLOWED}"))),
            };
        }
        return Err(err(
            tt.span(),
            format!("expected a number, a name, `-` or `(`, found `{tt}`; {ALLOWED}"),
        ));
    }
    Err(err(
        next_span(input),
        "expected an expression, found the end of the input",
    ))
}

fn number(lit: Literal, loc: &Locator) -> syn::Result<ScalarExpr> {
    let span = lit.span();
    let (digits, suffix) = match syn::Lit::new(lit) {
        syn::Lit::Int(i) => (i.base10_digits().to_string(), i.suffix().to_string()),
        syn::Lit::Float(f) => (f.base10_digits().to_string(), f.suffix().to_string()),
        _ => {
            return Err(err(
                span,
                format!("only numeric literals are allowed; {ALLOWED}"),
            ));
        }
    };
    if !suffix.is_empty() {
        return Err(err(
            span,
            format!("literal suffixes (`{suffix}`) are not allowed; write e.g. `2.0`"),
        ));
    }
    match digits.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(ScalarExpr::Num(v, loc.span(span))),
        _ => Err(err(span, "number out of the range of f64")),
    }
}

fn parse_call(
    id: Ident,
    input: ParseStream,
    loc: &Locator,
    depth: usize,
) -> syn::Result<ScalarExpr> {
    let name = id.to_string();
    let func = match name.as_str() {
        "sin" => Some(Func::Sin),
        "cos" => Some(Func::Cos),
        "sqrt" => Some(Func::Sqrt),
        "exp" => Some(Func::Exp),
        "powi" => Some(Func::Powi),
        "dx" | "dx2" => None,
        _ => {
            return Err(err(
                id.span(),
                format!(
                    "unknown function `{name}`{}; the functions are `sin`, `cos`, `sqrt`, \
                     `exp`, `powi(e, k)`, and `dx(w)`, `dx2(w)` of a field",
                    did_you_mean(&name, FUNCTIONS.iter().copied())
                ),
            ));
        }
    };
    let TokenTree::Group(g) = take(input)? else {
        return Err(err(id.span(), "expected `(`"));
    };
    let span = join(loc.span(id.span()), loc.span(g.span_close()));
    match func {
        Some(Func::Powi) => in_group(&g, |c: ParseStream| {
            let base = parse_binary(c, loc, 1, depth + 1)?;
            expect_punct(
                c,
                ',',
                "expected `,` and an integer exponent, as in `powi(x, 2)`",
            )?;
            let (k, kspan) = int_literal(c, "the exponent of `powi` must be an integer literal")?;
            let k = i32::try_from(k).map_err(|_| err(kspan, "exponent out of range"))?;
            expect_end(c, "expected `)`: `powi` takes two arguments")?;
            Ok(ScalarExpr::Call(
                Func::Powi,
                vec![base, ScalarExpr::Num(f64::from(k), loc.span(kspan))],
                span,
            ))
        }),
        Some(f) => in_group(&g, |c: ParseStream| {
            let arg = parse_binary(c, loc, 1, depth + 1)?;
            expect_end(c, &format!("expected `)`: `{name}` takes one argument"))?;
            Ok(ScalarExpr::Call(f, vec![arg], span))
        }),
        None => in_group(&g, |c: ParseStream| {
            let msg = format!("the argument of `{name}` must be a field's name, as in `{name}(w)`");
            let field = expect_ident(c, &msg)?;
            expect_end(c, &msg)?;
            Ok(ScalarExpr::FieldDeriv {
                field: field.to_string(),
                order: if name == "dx" { 1 } else { 2 },
                span,
            })
        }),
    }
}

// ---------------------------------------------------------------------------------------------
// Names and completeness

/// What an expression may refer to where it stands.
struct Scope<'a> {
    /// Where the expression stands, for messages ("a parameter's value").
    place: &'a str,
    params: &'a [Param],
    /// Parameters declared after this point (named in the error when used too early).
    later: &'a [Param],
    line_var: Option<&'a str>,
    allow_line_var: bool,
    fields: &'a [FieldSpec],
    allow_fields: bool,
    broken: &'a HashSet<String>,
}

fn check_expr(e: &mut ScalarExpr, s: &Scope, out: &mut Vec<Diagnostic>) {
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
                        format!("the line coordinate `{n}` cannot be used in {}", s.place),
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
                        "parameter `{n}` is used before its declaration at {}",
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

/// Checks names across items (which may come in any order) and assembles the spec when every
/// required item is there.
fn finish(mut d: Draft, path: &Path, out: &mut Vec<Diagnostic>) -> Option<BodySpec> {
    let (name, name_span) = d.name.take()?;
    // Without the braces nothing inside was read: "missing" would only add noise.
    let close = d.close?;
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
            message: format!("body `{name}` is missing {}", missing.join("; ")),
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
                message: format!("expected the line coordinate `{lv}`, found `{v}`"),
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
    if let Some((Origin::At(e), _, var)) = &mut d.origin {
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
        check_expr(&mut h.inertia, &s, out);
    }
    for (l, var) in &mut d.loads {
        if let LoadKind::Force { at, .. } = &mut l.kind {
            check_station(var, out);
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

    Some(BodySpec {
        name,
        name_span,
        path: path.to_path_buf(),
        motion: d.motion?.0,
        origin: d.origin?.0,
        params,
        line: d.line?,
        mass_per_length: d.mass_per_length?.0,
        fields,
        strain_energy: d.strain_energy?.0,
        hub: d.hub,
        loads: d.loads.into_iter().map(|(l, _)| l).collect(),
    })
}

// ---------------------------------------------------------------------------------------------
// Suggestions

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// "; did you mean `x`?" for the closest candidate within a third of the name's length
/// (at least one edit), or nothing.
fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let limit = (name.chars().count() / 3).max(1);
    candidates
        .filter(|c| *c != name)
        .map(|c| (levenshtein(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map_or_else(String::new, |(_, c)| format!(" (did you mean `{c}`?)"))
}
