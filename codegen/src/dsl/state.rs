//! What the items parsed so far declared, and the parse context that collects diagnostics.

use super::lex::{Locator, pos};
use crate::error::Diagnostic;
use crate::spec::{
    FieldSpec, Hub, LineDomain, LoadSpec, Motion, Origin, Param, PointMass, ScalarExpr, SrcSpan,
};
use proc_macro2::Span;
use std::collections::HashSet;

/// The coordinate name written in `at(x = ..)` or `at x = ..`, checked against the line's.
pub(super) type Station = Option<(String, SrcSpan)>;

/// What the items parsed so far declared; checked and assembled by [`super::names::finish`].
#[derive(Default)]
pub(super) struct Draft {
    pub(super) name: Option<(String, SrcSpan)>,
    /// The body's closing brace: where "missing item" errors point.
    pub(super) close: Option<SrcSpan>,
    pub(super) motion: Option<(Motion, SrcSpan)>,
    /// The origin and, for `at(x = ..)`, the coordinate name used.
    pub(super) origin: Option<(Origin, SrcSpan, Station)>,
    pub(super) params: Vec<Param>,
    pub(super) line: Option<LineDomain>,
    pub(super) mass_per_length: Option<(ScalarExpr, SrcSpan)>,
    pub(super) fields: Vec<FieldSpec>,
    pub(super) strain_energy: Option<(ScalarExpr, SrcSpan)>,
    pub(super) hub: Option<Hub>,
    /// Loads and, for forces, the coordinate name used after `at`.
    pub(super) loads: Vec<(LoadSpec, Station)>,
    /// Point masses and the coordinate name used after `at`.
    pub(super) point_masses: Vec<(PointMass, Station)>,
    /// The valid mode counts of `variants: modes = [..]` and the item's span.
    pub(super) variants: Option<(Vec<(usize, SrcSpan)>, SrcSpan)>,
    /// `stiffening: geometric;`: where it is.
    pub(super) stiffening: Option<SrcSpan>,
    /// Names whose declaration failed to parse: not reported again as unknown where used.
    pub(super) broken: HashSet<String>,
    /// Item keys seen, parsed or not (a broken required item is not also "missing").
    pub(super) attempted: HashSet<&'static str>,
}

pub(super) struct Cx<'a> {
    pub(super) loc: &'a Locator<'a>,
    pub(super) d: Draft,
    pub(super) diags: Vec<Diagnostic>,
}

impl Cx<'_> {
    pub(super) fn syn_error(&mut self, e: syn::Error) {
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

    pub(super) fn error(&mut self, span: SrcSpan, message: impl Into<String>) {
        self.diags.push(Diagnostic {
            span,
            message: message.into(),
        });
    }

    pub(super) fn sp(&self, s: Span) -> SrcSpan {
        self.loc.span(s)
    }

    pub(super) fn duplicate(&mut self, what: &str, second: SrcSpan, first: SrcSpan) {
        self.error(
            second,
            format!(
                "duplicate {what} (first given at {}); keep one of them",
                pos(first)
            ),
        );
    }
}
