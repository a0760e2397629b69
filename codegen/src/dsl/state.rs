//! What the items parsed so far declared, and the parse context that collects diagnostics.

use super::lex::{Locator, pos};
use crate::error::Diagnostic;
use crate::spec::{
    Axis, FieldSpec, LineDomain, LoadSpec, ModalTableRef, Motion, Origin, Param, PointMass,
    ScalarExpr, SrcSpan,
};
use proc_macro2::Span;
use std::collections::HashSet;

/// The coordinate name written in `at(x = ..)` or `at x = ..`, checked against the line's.
pub(super) type Station = Option<(String, SrcSpan)>;

/// `origin: ..;` in either form; which one the motion takes is judged in `finish`.
pub(super) enum DraftOrigin {
    /// `mass_center` or `at(x = ..)` (planar), with the coordinate name used.
    Planar(Origin, Station),
    /// `at([x, y, z])` (spatial).
    Point([ScalarExpr; 3]),
}

/// A hub's inertia as written: one number (planar) or a 3×3 tensor (spatial).
pub(super) enum HubInertia {
    Scalar(ScalarExpr),
    Tensor(Box<[[ScalarExpr; 3]; 3]>),
}

/// `hub(..)` of either motion kind; `mass` and `inertia` are required by the syntax, the rest
/// is judged in `finish` once the motion is known.
pub(super) struct DraftHub {
    pub(super) mass: ScalarExpr,
    pub(super) center: Option<([ScalarExpr; 3], SrcSpan)>,
    /// The inertia and where its value is.
    pub(super) inertia: (HubInertia, SrcSpan),
    pub(super) span: SrcSpan,
    /// The closing `)`: where a missing `center` is reported.
    pub(super) close: SrcSpan,
}

/// A load and what `finish` needs to judge it against the motion and the names.
pub(super) struct DraftLoad {
    pub(super) spec: LoadSpec,
    /// For stations, the coordinate name used (`at x = ..`, `at right(s = ..)`).
    pub(super) var: Station,
    /// The direction's span (forces, gravity).
    pub(super) dir_span: Option<SrcSpan>,
    /// The `at` of a torque applied at a station.
    pub(super) at_span: Option<SrcSpan>,
}

/// A field of an appendage with the span of its transverse axis.
pub(super) struct DraftField {
    pub(super) spec: FieldSpec,
    pub(super) axis_span: Option<SrcSpan>,
}

/// `appendage NAME { .. }` as parsed so far.
pub(super) struct DraftAppendage {
    pub(super) name: String,
    pub(super) name_span: SrcSpan,
    /// From `appendage` to the closing `}`.
    pub(super) span: SrcSpan,
    /// The closing `}`: where missing items are reported.
    pub(super) close: SrcSpan,
    pub(super) root: Option<([ScalarExpr; 3], SrcSpan)>,
    /// The axis, its sign, and where the value is.
    pub(super) direction: Option<((Axis, f64), SrcSpan)>,
    pub(super) line: Option<LineDomain>,
    pub(super) mass_per_length: Option<(ScalarExpr, SrcSpan)>,
    pub(super) polar_mass_moment: Option<(ScalarExpr, SrcSpan)>,
    pub(super) fields: Vec<DraftField>,
    pub(super) strain_energy: Option<(ScalarExpr, SrcSpan)>,
    /// `modal_table = "..";` and the key's span.
    pub(super) modal_table: Option<(ModalTableRef, SrcSpan)>,
    /// Item keys seen, parsed or not.
    pub(super) attempted: HashSet<&'static str>,
}

/// What the items parsed so far declared; checked and assembled by [`super::names::finish`].
#[derive(Default)]
pub(super) struct Draft {
    pub(super) name: Option<(String, SrcSpan)>,
    /// The body's closing brace: where "missing item" errors point.
    pub(super) close: Option<SrcSpan>,
    pub(super) motion: Option<(Motion, SrcSpan)>,
    /// The origin in either form, and the item's key span.
    pub(super) origin: Option<(DraftOrigin, SrcSpan)>,
    pub(super) params: Vec<Param>,
    pub(super) line: Option<LineDomain>,
    pub(super) mass_per_length: Option<(ScalarExpr, SrcSpan)>,
    pub(super) fields: Vec<FieldSpec>,
    pub(super) strain_energy: Option<(ScalarExpr, SrcSpan)>,
    pub(super) hub: Option<DraftHub>,
    pub(super) loads: Vec<DraftLoad>,
    /// Point masses and the coordinate name used after `at`.
    pub(super) point_masses: Vec<(PointMass, Station)>,
    /// The valid mode counts of `variants: modes = [..]` and the item's span.
    pub(super) variants: Option<(Vec<(usize, SrcSpan)>, SrcSpan)>,
    /// `stiffening: geometric;`: where it is.
    pub(super) stiffening: Option<SrcSpan>,
    /// `reference: modes = N;`: the count, the item's span and the number's.
    pub(super) reference: Option<(usize, SrcSpan, SrcSpan)>,
    /// `orders: [..];` and the item's span.
    pub(super) orders: Option<(crate::spec::Orders, SrcSpan)>,
    /// Appendages (spatial bodies), in declaration order.
    pub(super) appendages: Vec<DraftAppendage>,
    /// Top-level items only planar bodies have (`line`, `field`, `mass`, ..), parsed: the key
    /// and where it is, refused in a spatial body.
    pub(super) planar_only: Vec<(&'static str, SrcSpan)>,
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
