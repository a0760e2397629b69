//! Calculus on expressions: memoised partial derivatives, substitution, linearisation about
//! a point and time derivatives along given rates.

use super::*;

impl Arena {
    /// The partial derivative `∂e/∂s`, memoised per (node, symbol).
    pub fn diff(&mut self, e: Id, s: Sym) -> Id {
        if !self.contains(e, s) {
            return self.zero();
        }
        if let Some(&d) = self.diff_memo.get(&(e, s)) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Const(_) => self.zero(),
            Node::Sym(t) => {
                if t == s {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Add(xs) => {
                // Only the terms holding `s` (a flat sum of n² terms has O(n) of them for
                // each symbol): the zeros would only be dropped again by `add`.
                let holding: Vec<Id> = xs
                    .iter()
                    .copied()
                    .filter(|&x| self.contains(x, s))
                    .collect();
                let ds: Vec<Id> = holding.into_iter().map(|x| self.diff(x, s)).collect();
                self.add(&ds)
            }
            Node::Mul(xs) => {
                let mut terms = Vec::new();
                for i in 0..xs.len() {
                    if !self.contains(xs[i], s) {
                        continue;
                    }
                    let di = self.diff(xs[i], s);
                    let mut fs: Vec<Id> = Vec::with_capacity(xs.len());
                    fs.extend(
                        xs.iter()
                            .enumerate()
                            .filter(|(j, _)| *j != i)
                            .map(|(_, &x)| x),
                    );
                    fs.push(di);
                    terms.push(self.mul(&fs));
                }
                self.add(&terms)
            }
            Node::Pow(b, k) => {
                let db = self.diff(b, s);
                let bk = self.pow(b, k - 1);
                let kk = self.num(f64::from(k));
                self.mul(&[kk, bk, db])
            }
            Node::Call(f, a) => {
                let da = self.diff(a, s);
                let outer = match f {
                    Fun::Sin => self.cos(a),
                    Fun::Cos => {
                        let sa = self.sin(a);
                        self.neg(sa)
                    }
                    Fun::Sqrt => {
                        let r = self.sqrt(a);
                        let ir = self.pow(r, -1);
                        self.scaled(0.5, ir)
                    }
                    Fun::Sinh => self.call(Fun::Cosh, a),
                    Fun::Cosh => self.call(Fun::Sinh, a),
                    Fun::Exp => e,
                };
                self.mul(&[outer, da])
            }
        };
        self.diff_memo.insert((e, s), d);
        d
    }

    /// Substitutes expressions for symbols (simultaneously), rebuilding canonically.
    pub fn subs(&mut self, e: Id, map: &BTreeMap<Sym, Id>) -> Id {
        let mut memo = HashMap::with_hasher(FixedState::default());
        self.subs_memo(e, map, &mut memo)
    }

    /// `subs` over several roots sharing one memo table.
    pub fn subs_all(&mut self, es: &[Id], map: &BTreeMap<Sym, Id>) -> Vec<Id> {
        let mut memo = HashMap::with_hasher(FixedState::default());
        es.iter()
            .map(|&e| self.subs_memo(e, map, &mut memo))
            .collect()
    }

    fn subs_memo(
        &mut self,
        e: Id,
        map: &BTreeMap<Sym, Id>,
        memo: &mut HashMap<Id, Id, FixedState>,
    ) -> Id {
        if !map.keys().any(|&s| self.contains(e, s)) {
            return e;
        }
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Const(_) => e,
            Node::Sym(s) => map.get(&s).copied().unwrap_or(e),
            Node::Add(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.subs_memo(x, map, memo)).collect();
                self.add(&ys)
            }
            Node::Mul(xs) => {
                let ys: Vec<Id> = xs.iter().map(|&x| self.subs_memo(x, map, memo)).collect();
                self.mul(&ys)
            }
            Node::Pow(b, k) => {
                let nb = self.subs_memo(b, map, memo);
                self.pow(nb, k)
            }
            Node::Call(f, a) => {
                let na = self.subs_memo(a, map, memo);
                self.call(f, na)
            }
        };
        memo.insert(e, r);
        r
    }

    /// The first-order directional derivative that the perturbation split is built on:
    /// with `base` a substitution giving the expansion point `y0` and `dir` the perturbation
    /// `y1` of each varied symbol, `f(y0 + ε y1) = f0 + ε f1 + O(ε²)` with
    /// `f0 = f(y0)`, `f1 = Σ_s ∂f/∂s(y0) · y1_s`. Returns `(f0, f1)`.
    pub fn linearize(&mut self, f: Id, base: &BTreeMap<Sym, Id>, dir: &[(Sym, Id)]) -> (Id, Id) {
        let f0 = self.subs(f, base);
        let mut terms = Vec::with_capacity(dir.len());
        for &(s, d) in dir {
            if !self.contains(f, s) || self.is_zero(d) {
                continue;
            }
            let df = self.diff(f, s);
            let df0 = self.subs(df, base);
            terms.push(self.mul2(df0, d));
        }
        let f1 = self.add(&terms);
        (f0, f1)
    }

    /// The time derivative by the chain rule over declared states:
    /// `d/dt f = Σ (∂f/∂s) · rate(s)` for each `(s, rate)` pair.
    pub fn time_derivative(&mut self, f: Id, rates: &[(Sym, Id)]) -> Id {
        let mut terms = Vec::new();
        for &(s, r) in rates {
            if self.contains(f, s) {
                let d = self.diff(f, s);
                terms.push(self.mul2(d, r));
            }
        }
        self.add(&terms)
    }
}
