//! Expression trees built as `syn` nodes, exactly as `syn` would parse the tokens the emitter
//! writes: the file is printed by `prettyplease` from these trees, so a generated file of a
//! megabyte is not tokenised and parsed again only to be formatted.
//!
//! The emitter writes operands next to each other as token sequences (`a * b`, then `- c * d`);
//! [`binary`] and [`neg`] re-associate the trees the way the parser would read the
//! concatenation (left-associative binary operators, unary minus binding tightest).

use proc_macro2::{Ident, Literal};
use syn::punctuated::Punctuated;
use syn::{BinOp, Expr, ExprBinary, ExprLit, ExprMethodCall, ExprParen, ExprPath, ExprUnary, UnOp};

fn precedence(op: &BinOp) -> u8 {
    match op {
        BinOp::Mul(_) | BinOp::Div(_) => 2,
        _ => 1,
    }
}

/// The tree of the tokens `l op r`.
pub fn binary(l: Expr, op: BinOp, r: Expr) -> Expr {
    // `a + b` followed by `* c` binds `b * c` first.
    if let Expr::Binary(lb) = &l
        && precedence(&lb.op) < precedence(&op)
    {
        let Expr::Binary(lb) = l else { unreachable!() };
        return Expr::Binary(ExprBinary {
            attrs: Vec::new(),
            left: lb.left,
            op: lb.op,
            right: Box::new(binary(*lb.right, op, r)),
        });
    }
    // `l *` followed by `a * b` reads `(l * a) * b` (left-associative).
    if let Expr::Binary(rb) = &r
        && precedence(&rb.op) <= precedence(&op)
    {
        let Expr::Binary(rb) = r else { unreachable!() };
        return Expr::Binary(ExprBinary {
            attrs: Vec::new(),
            left: Box::new(binary(l, op, *rb.left)),
            op: rb.op,
            right: rb.right,
        });
    }
    Expr::Binary(ExprBinary {
        attrs: Vec::new(),
        left: Box::new(l),
        op,
        right: Box::new(r),
    })
}

pub fn add() -> BinOp {
    BinOp::Add(Default::default())
}
pub fn sub() -> BinOp {
    BinOp::Sub(Default::default())
}
pub fn mul() -> BinOp {
    BinOp::Mul(Default::default())
}
pub fn div() -> BinOp {
    BinOp::Div(Default::default())
}

/// The tree of the tokens `-e`: the minus takes the leftmost operand.
pub fn neg(e: Expr) -> Expr {
    match e {
        Expr::Binary(b) => Expr::Binary(ExprBinary {
            left: Box::new(neg(*b.left)),
            ..b
        }),
        e => Expr::Unary(ExprUnary {
            attrs: Vec::new(),
            op: UnOp::Neg(Default::default()),
            expr: Box::new(e),
        }),
    }
}

pub fn paren(e: Expr) -> Expr {
    Expr::Paren(ExprParen {
        attrs: Vec::new(),
        paren_token: Default::default(),
        expr: Box::new(e),
    })
}

pub fn lit(l: Literal) -> Expr {
    Expr::Lit(ExprLit {
        attrs: Vec::new(),
        lit: syn::Lit::new(l),
    })
}

pub fn name(id: &Ident) -> Expr {
    Expr::Path(ExprPath {
        attrs: Vec::new(),
        qself: None,
        path: syn::Path::from(id.clone()),
    })
}

/// `receiver.method(args)`.
pub fn method(receiver: Expr, method: Ident, args: Vec<Expr>) -> Expr {
    Expr::MethodCall(ExprMethodCall {
        attrs: Vec::new(),
        receiver: Box::new(receiver),
        dot_token: Default::default(),
        method,
        turbofish: None,
        paren_token: Default::default(),
        args: args.into_iter().collect::<Punctuated<_, _>>(),
    })
}

/// The tree of `NAME`, `NAME[i]`, `NAME[i][j]`… without a parser (body constants are bound
/// this way by the thousand); `None` for any other shape of tokens.
pub fn indexed_name(tokens: &proc_macro2::TokenStream) -> Option<Expr> {
    use proc_macro2::{Delimiter, TokenTree};
    let mut it = tokens.clone().into_iter();
    let Some(TokenTree::Ident(id)) = it.next() else {
        return None;
    };
    let mut e = name(&id);
    for t in it {
        let TokenTree::Group(g) = t else { return None };
        if g.delimiter() != Delimiter::Bracket {
            return None;
        }
        let mut inner = g.stream().into_iter();
        let (Some(TokenTree::Literal(l)), None) = (inner.next(), inner.next()) else {
            return None;
        };
        e = Expr::Index(syn::ExprIndex {
            attrs: Vec::new(),
            expr: Box::new(e),
            bracket_token: Default::default(),
            index: Box::new(lit(l)),
        });
    }
    Some(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quote::{ToTokens, quote};

    fn parsed(t: proc_macro2::TokenStream) -> Expr {
        syn::parse2(t).unwrap()
    }

    fn same(built: Expr, tokens: proc_macro2::TokenStream) {
        let want = parsed(tokens);
        assert_eq!(built, want, "{}", built.to_token_stream());
    }

    fn v(s: &str) -> Expr {
        name(&proc_macro2::Ident::new(s, proc_macro2::Span::call_site()))
    }

    #[test]
    fn concatenations_reassociate_as_the_parser_reads_them() {
        let ab = binary(v("a"), mul(), v("b"));
        same(binary(v("x"), mul(), ab.clone()), quote!(x * a * b));
        same(binary(ab.clone(), div(), v("c")), quote!(a * b / c));
        same(binary(v("x"), add(), ab.clone()), quote!(x + a * b));
        same(binary(v("x"), sub(), ab.clone()), quote!(x - a * b));
        let sum = binary(v("a"), add(), v("b"));
        same(binary(sum.clone(), mul(), v("c")), quote!(a + b * c));
        same(binary(v("x"), sub(), sum.clone()), quote!(x - a + b));
        same(neg(ab.clone()), quote!(-a * b));
        same(neg(binary(ab, div(), v("c"))), quote!(-a * b / c));
        same(paren(neg(sum)), quote!((-a + b)));
        let call = method(v("a"), format_ident(), vec![]);
        same(neg(call.clone()), quote!(-a.sin()));
        same(binary(v("x"), mul(), call), quote!(x * a.sin()));
        same(lit(Literal::f64_unsuffixed(2.5)), quote!(2.5));
    }

    #[test]
    fn indexed_names_are_what_the_parser_builds() {
        for t in [quote!(M_QQ[3][12]), quote!(PHI_BAR[0]), quote!(MASS)] {
            same(indexed_name(&t).unwrap(), t);
        }
        assert!(indexed_name(&quote!(consts::M)).is_none());
        assert!(indexed_name(&quote!(A[i + 1])).is_none());
    }

    fn format_ident() -> Ident {
        proc_macro2::Ident::new("sin", proc_macro2::Span::call_site())
    }
}
