//! Evaluation of the declared scalar expressions, with every intermediate result finite.

use crate::error::{Diagnostic, SourceError};
use crate::spec::{BinOp, Func, ScalarExpr, SrcSpan};

/// Why an expression has no value: a new diagnostic, or a dependence on a parameter that
/// already failed (reported once, at that parameter).
pub(super) enum EvalError {
    Diag(Diagnostic),
    Poisoned,
}

pub(super) fn diag(span: SrcSpan, message: impl Into<String>) -> EvalError {
    EvalError::Diag(Diagnostic {
        span,
        message: message.into(),
    })
}

/// What names mean while evaluating one expression.
pub(super) struct Scope<'a> {
    pub(super) params: &'a [(String, f64)],
    /// Parameters whose definition failed; uses of them are not reported again.
    pub(super) failed: &'a [String],
    pub(super) line_var: &'a str,
    /// The line coordinate's value, where the expression may depend on it.
    pub(super) line_value: Option<f64>,
    /// The field name and (w, dx(w), dx2(w)), in the strain energy only.
    pub(super) field: Option<(&'a str, [f64; 3])>,
    /// Several fields at once (a spatial appendage's strain energy), when `field` is `None`.
    pub(super) fields: &'a [(&'a str, [f64; 3])],
}

impl<'a> Scope<'a> {
    pub(super) fn constants(params: &'a [(String, f64)], line_var: &'a str) -> Self {
        Scope {
            params,
            failed: &[],
            line_var,
            line_value: None,
            field: None,
            fields: &[],
        }
    }

    pub(super) fn at(&self, x: f64) -> Scope<'a> {
        Scope {
            line_value: Some(x),
            field: None,
            fields: &[],
            ..*self
        }
    }
}

/// Value of `e`; every intermediate result must be finite (reported at the innermost
/// subexpression that is not).
pub(super) fn eval(e: &ScalarExpr, sc: &Scope) -> Result<f64, EvalError> {
    let v = match e {
        ScalarExpr::Num(v, _) => *v,
        ScalarExpr::Name(n, span) => {
            if let Some((_, v)) = sc.params.iter().rev().find(|(p, _)| p == n) {
                *v
            } else if n == sc.line_var {
                match sc.line_value {
                    Some(x) => x,
                    None => {
                        return Err(diag(
                            *span,
                            format!(
                                "the line coordinate `{n}` is only available in \
                                 mass_per_length and strain_energy"
                            ),
                        ));
                    }
                }
            } else if sc.failed.iter().any(|f| f == n) {
                return Err(EvalError::Poisoned);
            } else {
                return Err(diag(
                    *span,
                    format!("unknown name `{n}` (parameters must be declared before use)"),
                ));
            }
        }
        ScalarExpr::Neg(a, _) => -eval(a, sc)?,
        ScalarExpr::Bin(op, ea, eb, _) => {
            let (a, b) = (eval(ea, sc)?, eval(eb, sc)?);
            match op {
                BinOp::Add => a + b,
                BinOp::Sub => a - b,
                BinOp::Mul => a * b,
                BinOp::Div if b == 0.0 => {
                    return Err(diag(
                        eb.span(),
                        format!(
                            "division by zero: this divisor is 0{}; divide by a nonzero value",
                            where_(sc)
                        ),
                    ));
                }
                BinOp::Div => a / b,
            }
        }
        ScalarExpr::Call(f, args, span) => {
            let want = if *f == Func::Powi { 2 } else { 1 };
            if args.len() != want {
                return Err(diag(
                    *span,
                    format!("expected {want} argument(s), found {}", args.len()),
                ));
            }
            let x = eval(&args[0], sc)?;
            match f {
                Func::Sin => x.sin(),
                Func::Cos => x.cos(),
                Func::Sqrt if x < 0.0 => {
                    return Err(diag(
                        *span,
                        format!(
                            "`sqrt` of a negative number ({}){}; its argument must be ≥ 0",
                            shown(x),
                            where_(sc)
                        ),
                    ));
                }
                Func::Sqrt => x.sqrt(),
                Func::Exp => x.exp(),
                Func::Powi => match &args[1] {
                    ScalarExpr::Num(k, _) if k.fract() == 0.0 && k.abs() <= f64::from(i32::MAX) => {
                        x.powi(*k as i32)
                    }
                    other => {
                        return Err(diag(
                            other.span(),
                            "the exponent of `powi` must be an integer literal",
                        ));
                    }
                },
            }
        }
        ScalarExpr::FieldDeriv { field, order, span } => match sc.field {
            None if !sc.fields.is_empty() => match sc.fields.iter().find(|(n, _)| n == field) {
                Some((_, vals)) => match vals.get(usize::from(*order)) {
                    Some(v) => *v,
                    None => {
                        return Err(diag(
                            *span,
                            "only w, dx(w) and dx2(w) may appear in strain_energy",
                        ));
                    }
                },
                None => {
                    return Err(diag(
                        *span,
                        format!("unknown field `{field}` (not a field of this appendage)"),
                    ));
                }
            },
            None => {
                return Err(diag(
                    *span,
                    "a field and its derivatives may appear only in strain_energy",
                ));
            }
            Some((name, vals)) => {
                if field != name {
                    return Err(diag(
                        *span,
                        format!("unknown field `{field}` (the body declares `{name}`)"),
                    ));
                }
                match vals.get(usize::from(*order)) {
                    Some(v) => *v,
                    None => {
                        return Err(diag(
                            *span,
                            "only w, dx(w) and dx2(w) may appear in strain_energy",
                        ));
                    }
                }
            }
        },
    };
    if v.is_finite() {
        Ok(v)
    } else {
        Err(diag(
            e.span(),
            format!(
                "this expression evaluates to {v}{}, not a finite number: every value must \
                 stay within the range of f64 (about ±1.8e308)",
                where_(sc)
            ),
        ))
    }
}

/// " at x = 0.25" where the expression depends on the station, else nothing.
fn where_(sc: &Scope) -> String {
    match sc.line_value {
        Some(x) => format!(" at {} = {}", sc.line_var, shown(x)),
        None => String::new(),
    }
}

/// Collects diagnostics of one file; `take` turns the result of an evaluation into an Option.
pub(super) struct Diags(pub(super) SourceError);

impl Diags {
    pub(super) fn push(&mut self, span: SrcSpan, msg: impl Into<String>) {
        self.0.push(span, msg);
    }

    pub(super) fn take<T>(&mut self, r: Result<T, EvalError>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(EvalError::Diag(d)) => {
                self.0.diagnostics.push(d);
                None
            }
            Err(EvalError::Poisoned) => None,
        }
    }

    /// Err with everything collected so far, if anything.
    pub(super) fn check(&self) -> Result<(), SourceError> {
        if self.0.is_empty() {
            Ok(())
        } else {
            Err(self.0.clone())
        }
    }
}

/// "; `ei` = -700 is negative" for the parameters `e` uses that are negative, else nothing:
/// the likely culprit when a mass or a stiffness comes out negative.
pub(super) fn negative_hint(e: &ScalarExpr, params: &[(String, f64)]) -> String {
    fn names<'e>(e: &'e ScalarExpr, out: &mut Vec<&'e str>) {
        match e {
            ScalarExpr::Name(n, _) if !out.contains(&n.as_str()) => out.push(n),
            ScalarExpr::Neg(a, _) => names(a, out),
            ScalarExpr::Bin(_, a, b, _) => {
                names(a, out);
                names(b, out);
            }
            ScalarExpr::Call(_, args, _) => args.iter().for_each(|a| names(a, out)),
            _ => {}
        }
    }
    let mut used = Vec::new();
    names(e, &mut used);
    let neg: Vec<String> = used
        .iter()
        .filter_map(|n| params.iter().rev().find(|(p, _)| p == n))
        .filter(|(_, v)| *v < 0.0)
        .map(|(p, v)| format!("`{p}` = {}", shown(*v)))
        .collect();
    match neg.as_slice() {
        [] => String::new(),
        [one] => format!("; here {one} is negative"),
        many => format!("; here {} are negative", many.join(", ")),
    }
}

/// A number for a message: at most 8 significant digits (0.30000000000000004 reads 0.3),
/// exponent form outside 1e-4 ..= 1e8.
pub(super) fn shown(v: f64) -> String {
    fn trim(m: &str) -> &str {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        }
    }
    if v == 0.0 || !v.is_finite() {
        // -0 reads as 0 in a message.
        return format!("{}", if v == 0.0 { 0.0 } else { v });
    }
    let e = v.abs().log10().floor() as i32;
    if !(-4..=8).contains(&e) {
        let s = format!("{v:.7e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        return format!("{}e{exp}", trim(mantissa));
    }
    let decimals = (7 - e).max(0) as usize;
    trim(&format!("{v:.decimals$}")).to_string()
}
