//! The `.body` language: Rust tokens (so `//` comments, literals and spans come from
//! proc-macro2), parsed with `syn` into a [`Declared`] body: a planar [`BodySpec`]
//! ([`parse_body`] reads only these) or a [`crate::spec::SpatialBodySpec`]
//! ([`parse_declared`] reads both).
//!
//! Grammar (items in any order inside the braces; `//` and `/* */` comments are dropped by the
//! tokenizer, `///` and `//!` doc comments are accepted and ignored). A planar body:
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
//!          | "load" IDENT ":" "torque" "(" ("x" | "y" | "z") ")" ("at" IDENT "=" expr)? ";"
//!          | "load" IDENT ":" "force" "(" DIR ")" "at" IDENT "=" expr ";"
//!          | "mass" IDENT ":" "point" "(" "mass" "=" expr ")" "at" IDENT "=" expr ";"
//!          | "variants" ":" "modes" "=" "[" INT ("," INT)* ","? "]" ";"
//!          | "reference" ":" "modes" "=" INT ";"
//!          | "orders" ":" "[" ORDER ("," ORDER)* ","? "]" ";"     ORDER = zero | first | full
//!          | "stiffening" ":" "geometric" ";"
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
//! A spatial body (`motion: spatial;`) has a hub and appendages instead of one line:
//!
//! ```text
//! item    := "motion" ":" "spatial" ";"
//!          | "origin" ":" "at" "(" vec3 ")" ";"                 (optional; default [0, 0, 0])
//!          | "param" IDENT "=" expr ";"
//!          | "hub" "(" shubarg ("," shubarg)* ","? ")" ";"     (optional; all three, once each)
//!          | "appendage" IDENT "{" ("///"* appitem)* "}"       (one or more, names unique)
//!          | "load" IDENT ":" "torque" "(" ("x" | "y" | "z") ")" ";"
//!          | "load" IDENT ":" "force" "(" SDIR ")" "at" IDENT "(" IDENT "=" expr ")" ";"
//!          | "load" IDENT ":" "gravity" "(" ("inertial_x" | "inertial_y" | "inertial_z") ")" ";"
//!          | "variants" ":" "modes" "=" "[" INT ("," INT)* ","? "]" ";"
//!          | "reference" ":" "modes" "=" INT ";"
//!          | "orders" ":" "[" ORDER ("," ORDER)* ","? "]" ";"     ORDER = zero | first | full
//! shubarg := "mass" "=" expr | "center" "=" vec3 | "inertia" "=" "[" vec3 "," vec3 "," vec3 "]"
//! appitem := "root" "=" vec3 ";"
//!          | "direction" "=" "-"? ("x" | "y" | "z") ";"
//!          | "line" IDENT "in" expr ".." expr ";"
//!          | "mass_per_length" "=" expr ";"
//!          | "polar_mass_moment" "=" expr ";"                  (optional; needed by torsion)
//!          | "field" IDENT ":" ("transverse" "(" ("x" | "y" | "z") ")" | "torsion" | "axial")
//!            "=" (family | "clamped_free_rod" "(" "modes" "=" INT ")" | table) ";"
//!          | "strain_energy" "=" expr ";"
//!          | "modal_table" "=" STRING ";"              (path relative to the `.body` file)
//! table   := "table" ("(" "modes" "=" INT ")")?
//! vec3    := "[" expr "," expr "," expr ","? "]"
//! SDIR    := DIR | "body_z" | "inertial_z"
//! ```
//!
//! Required in a planar body: motion, origin, line, mass_per_length, at least one field,
//! strain_energy; the `IDENT` after `at` must be the line coordinate. Names: a parameter sees
//! earlier parameters; line bounds, the origin, the hub, point masses and load stations see all
//! parameters; mass_per_length also the line coordinate; strain_energy also the fields (bare
//! `w` is the field's value).
//!
//! In a spatial body every appendage requires root, direction, line, mass_per_length, at least
//! one field and strain_energy; or, with `modal_table`, root, direction, line and at least one
//! field, every field `table` (the table has the masses, shapes and stiffness:
//! `mass_per_length`, `polar_mass_moment` and `strain_energy` are refused there, and so are
//! analytic families; `table` without `modal_table` is refused, and so is `table` in a planar
//! body: modal tables are supported on spatial appendages). A transverse field's axis is across the line (not its
//! `direction`), torsion and axial fields act along it (their [`crate::spec::FieldSpec`]
//! direction is the line's axis); `clamped_free_rod` is for torsion and axial fields only (its
//! functions have a nonzero root slope: no clamped bending); a torsion field needs
//! `polar_mass_moment`; one field per kind and direction in an appendage. Field names are
//! unique across the body, appendage names too. Names: an appendage's mass_per_length and
//! polar_mass_moment see the parameters and its line coordinate, its strain_energy also its own
//! fields; roots, bounds, the origin, the hub and force stations see the parameters. In
//! `force(..) at APP(s = e)`, `APP` is a declared appendage and `s` its line coordinate.
//! Torques are couples on the body frame (no station). The items of a planar body that have no
//! place here (a top-level line, mass_per_length, field or strain_energy, point masses,
//! stiffening, a scalar hub inertia, `mass_center` or a station origin) are refused where they
//! are, and so are the spatial items in a planar body (appendages, gravity, z directions,
//! a hub's centre or tensor, a point origin, an appendage station); torques about x or y in
//! a planar body are left to `body::integrate`, which refuses them.
//!
//! `mass tip: point(mass = 0.5) at x = L;` adds a point mass on the line at that station
//! (several allowed, names unique). It has no rotary inertia (`inertia` is refused): one at a
//! station of the flexible line would turn with the element, which the equations do not model;
//! the hub's sits at the origin and is fine. `variants: modes = [1, 2, 8];` asks the build for
//! the same body with each of these mode counts in every field, besides the body itself:
//! each in 1..=[`MAX_MODES`] and listed once; one equal to the body's own count is the body
//! itself, which the builder does not generate twice. `reference: modes = 32;` asks for one more
//! module, `<stem>_n32`, with the full model only: the reference the chart and the planner
//! measure truncation against, so it must hold more modes than the body and every variant: at
//! least every field's own count, more coordinates than the body's own, more than every
//! variant's count (a spatial body's `table` fields must then give their count).
//! `stiffening: geometric;` asks for every module (the reference too) also with the geometric
//! stiffening of theory §6.1 (module `<name>_stiff`): the quadratic foreshortening of the line,
//! so that the axial pre-stress of the rigid motion stiffens bending in the full and the
//! first-order equations.
//!
//! Physical sense (positive lengths and masses, stations on the line, a positive definite
//! stiffness, a symmetric positive inertia tensor) is checked by the integrals, which evaluate
//! the expressions.
//!
//! Syntax errors are recovered from at the next `;` or item keyword (inside an appendage, at
//! the next of its item keywords), and name checks run over everything that parsed, so one
//! [`SourceError`] carries every problem in the file. Without a `motion` item a body with
//! appendages is judged as spatial (and the item reported missing).

mod attach;
mod expr;
mod items;
mod lex;
mod names;
mod spatial;
mod state;
mod suggest;
mod tokens;

use crate::error::{Diagnostic, SourceError};
use crate::spec::{BodySpec, Declared, SrcSpan};
use items::parse_top;
use lex::{Locator, MAX_NESTING, too_deep, unbalanced};
use names::finish;
use proc_macro2::TokenStream;
use state::{Cx, Draft};
use std::path::Path;
use std::str::FromStr;
use syn::parse::{ParseStream, Parser};
use tokens::LAST;

/// Largest number of modes a field or a variant may declare (the one limit, in `spec`).
pub use crate::spec::MAX_MODES;

/// Parenthesis and unary-minus nesting allowed in one expression; deeper input is rejected
/// rather than risking a stack overflow in the recursive descent.
const MAX_DEPTH: usize = 64;

/// The items of a planar body, in the order its messages list them.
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
    "mass",
    "variants",
    "reference",
    "orders",
    "stiffening",
];

/// The top-level items of a spatial body.
const SPATIAL_KEYS: &[&str] = &[
    "motion",
    "origin",
    "param",
    "hub",
    "appendage",
    "load",
    "variants",
    "reference",
    "orders",
];

/// Every top-level key of either motion kind (parsed, then judged against the motion).
const TOP_KEYS: &[&str] = &[
    "motion",
    "origin",
    "param",
    "line",
    "mass_per_length",
    "field",
    "strain_energy",
    "hub",
    "load",
    "mass",
    "variants",
    "reference",
    "orders",
    "stiffening",
    "appendage",
];

/// Top-level items a spatial body does not take (its lines are appendages).
const PLANAR_ONLY: &[&str] = &[
    "line",
    "mass_per_length",
    "field",
    "strain_energy",
    "mass",
    "stiffening",
];

/// The items inside `appendage NAME { .. }`.
const APPENDAGE_KEYS: &[&str] = &[
    "root",
    "direction",
    "line",
    "mass_per_length",
    "polar_mass_moment",
    "field",
    "strain_energy",
    "modal_table",
];

const FUNCTIONS: &[&str] = &["sin", "cos", "sqrt", "exp", "powi", "dx", "dx2"];

/// Families of a bending (transverse) field.
const FAMILIES: &[&str] = &["free_free_beam", "clamped_free_beam", "polynomial"];

/// Families of a torsion or axial field: the bending ones and the fixed-free rod's.
const ROD_FAMILIES: &[&str] = &[
    "free_free_beam",
    "clamped_free_beam",
    "polynomial",
    "clamped_free_rod",
];

/// Force directions of a planar body, and of a spatial one.
const FORCE_DIRS: &[&str] = &["body_x", "body_y", "inertial_x", "inertial_y"];
const SPATIAL_FORCE_DIRS: &[&str] = &[
    "body_x",
    "body_y",
    "body_z",
    "inertial_x",
    "inertial_y",
    "inertial_z",
];

const ALLOWED: &str = "expressions may use numbers, names, `+ - * /`, unary `-`, parentheses, \
     `sin cos sqrt exp` (one argument), `powi(e, k)` (k an integer literal), and in \
     `strain_energy` a field `w`, `dx(w)`, `dx2(w)`";

/// Reads and parses a planar `.body` file; returns the spec and the source text (for later
/// errors). A read failure becomes a [`SourceError`] with an empty span and the I/O message.
pub fn parse_file(path: &Path) -> Result<(BodySpec, String), SourceError> {
    let source = read(path)?;
    let spec = parse_body(path, &source)?;
    Ok((spec, source))
}

/// Reads and parses a `.body` file of either motion kind; returns it and the source text.
pub fn parse_declared_file(path: &Path) -> Result<(Declared, String), SourceError> {
    let source = read(path)?;
    let spec = parse_declared(path, &source)?;
    Ok((spec, source))
}

fn read(path: &Path) -> Result<String, SourceError> {
    std::fs::read_to_string(path).map_err(|e| {
        SourceError::single(
            path,
            "",
            SrcSpan::default(),
            format!("cannot read `{}`: {e}", path.display()),
        )
    })
}

/// Parses the text of a planar `.body` file. `path` is only recorded (in the spec and in
/// errors). Every syntax and name error found is returned together, sorted by position. A
/// spatial body is refused at its `motion` item (after its own errors, if any): it is read by
/// [`parse_declared`].
pub fn parse_body(path: &Path, source: &str) -> Result<BodySpec, SourceError> {
    match parse_declared(path, source)? {
        Declared::Planar(spec) => Ok(spec),
        Declared::Spatial(spec) => {
            let loc = Locator::new(source);
            let at = motion_span(source, &loc).unwrap_or(spec.name_span);
            Err(SourceError::single(
                path,
                source,
                at,
                format!(
                    "body `{}` is spatial (`motion: spatial;`); `parse_body` reads planar bodies only; read it with `dsl::parse_declared`",
                    spec.name
                ),
            ))
        }
    }
}

/// Where `spatial` of the first `motion: spatial` is, if the tokens say so.
fn motion_span(source: &str, loc: &Locator) -> Option<SrcSpan> {
    let tokens = TokenStream::from_str(source).ok()?;
    let body = tokens.into_iter().find_map(|t| match t {
        proc_macro2::TokenTree::Group(g) if g.delimiter() == proc_macro2::Delimiter::Brace => {
            Some(g)
        }
        _ => None,
    })?;
    let toks: Vec<proc_macro2::TokenTree> = body.stream().into_iter().collect();
    toks.windows(3).find_map(|w| match w {
        [
            proc_macro2::TokenTree::Ident(m),
            proc_macro2::TokenTree::Punct(_),
            proc_macro2::TokenTree::Ident(v),
        ] if m == "motion" && v == "spatial" => Some(loc.span(v.span())),
        _ => None,
    })
}

/// Parses the text of a `.body` file of either motion kind: `motion: planar;` gives what
/// [`parse_body`] gives, `motion: spatial;` a [`crate::spec::SpatialBodySpec`]. Every syntax and name
/// error found is returned together, sorted by position.
pub fn parse_declared(path: &Path, source: &str) -> Result<Declared, SourceError> {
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
            // The lexer stops where it notices; an unbalanced bracket is better shown where
            // it was opened.
            let (span, message) = match unbalanced(source) {
                Some((at, why)) => (
                    loc.at_char(at),
                    format!("cannot split the file into tokens: {why}"),
                ),
                None => (
                    loc.span(span),
                    "cannot split the file into tokens here: an unterminated string or block \
                     comment, or a character that is not a Rust token"
                        .to_string(),
                ),
            };
            cx.diags.push(Diagnostic { span, message });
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
