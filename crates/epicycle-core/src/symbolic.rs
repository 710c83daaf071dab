//! Just enough computer algebra to print the equations of motion.
//!
//! Every coefficient in the models is a monomial: a number times a product of named
//! parameters raised to integer powers (`-3 K_t r_c r_s cos(alpha)`). Products and sums
//! of monomials are all that Lagrange's equations of quadratic energies need, so a
//! general computer-algebra crate would be far more than is wanted here.

use serde::Serialize;

/// A named parameter with its numerical value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Symbol {
    /// Plain-text name (`r_c`, `cos(alpha)`).
    pub text: String,
    /// LaTeX name (`r_c`, `\cos\alpha`).
    pub latex: String,
    /// For functions such as `\cos\alpha`: the LaTeX function and its argument, so that
    /// powers print as `\cos^{2}\alpha`.
    pub latex_function: Option<(String, String)>,
    /// Value in SI units.
    pub value: f64,
}

/// The parameters a model's coefficients are written in.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Symbols {
    list: Vec<Symbol>,
}

impl Symbols {
    /// Adds a plain symbol (or returns the existing one with the same text name).
    pub fn add(&mut self, text: &str, latex: &str, value: f64) -> Monomial {
        self.intern(Symbol {
            text: text.into(),
            latex: latex.into(),
            latex_function: None,
            value,
        })
    }

    /// Adds a function symbol such as `cos(alpha)` printed `\cos\alpha`.
    pub fn add_function(
        &mut self,
        function: &str,
        text_arg: &str,
        latex_arg: &str,
        value: f64,
    ) -> Monomial {
        let latex_fn = format!("\\{function}");
        self.intern(Symbol {
            text: format!("{function}({text_arg})"),
            latex: format!("{latex_fn}{latex_arg}"),
            latex_function: Some((latex_fn, latex_arg.into())),
            value,
        })
    }

    fn intern(&mut self, s: Symbol) -> Monomial {
        let id = match self.list.iter().position(|t| t.text == s.text) {
            Some(i) => i,
            None => {
                self.list.push(s);
                self.list.len() - 1
            }
        };
        Monomial {
            coef: 1.0,
            factors: vec![(id, 1)],
        }
    }

    /// All symbols in the order they were added.
    pub fn iter(&self) -> impl Iterator<Item = &Symbol> {
        self.list.iter()
    }

    /// The symbol with index `id`.
    pub fn get(&self, id: usize) -> &Symbol {
        &self.list[id]
    }
}

/// `coef * prod(symbol_id ^ power)`, factors sorted by symbol id, no zero powers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Monomial {
    /// Numerical factor.
    pub coef: f64,
    /// `(symbol id, power)` pairs, sorted by id.
    pub factors: Vec<(usize, i32)>,
}

/// `x^p` by repeated multiplication: the same bits in every build. (`f64::powi` does not
/// promise that: its rounding may differ between an inlined and a called version, which
/// moved the frequencies in the last digits between builds of the same source.)
fn int_pow(x: f64, p: i32) -> f64 {
    let mut r = 1.0;
    for _ in 0..p.unsigned_abs() {
        r *= x;
    }
    if p < 0 {
        1.0 / r
    } else {
        r
    }
}

impl Monomial {
    /// A pure number.
    pub fn number(coef: f64) -> Self {
        Monomial {
            coef,
            factors: Vec::new(),
        }
    }

    /// Product of two monomials.
    pub fn mul(&self, other: &Monomial) -> Monomial {
        let mut factors = self.factors.clone();
        for &(id, p) in &other.factors {
            match factors.iter_mut().find(|(i, _)| *i == id) {
                Some(f) => f.1 += p,
                None => factors.push((id, p)),
            }
        }
        factors.retain(|&(_, p)| p != 0);
        factors.sort_by_key(|&(id, _)| id);
        Monomial {
            coef: self.coef * other.coef,
            factors,
        }
    }

    /// The monomial raised to an integer power.
    pub fn pow(&self, p: i32) -> Monomial {
        Monomial {
            coef: int_pow(self.coef, p),
            factors: self.factors.iter().map(|&(id, q)| (id, q * p)).collect(),
        }
    }

    /// The monomial times a number.
    pub fn scale(&self, c: f64) -> Monomial {
        Monomial {
            coef: self.coef * c,
            factors: self.factors.clone(),
        }
    }

    /// Numerical value.
    pub fn eval(&self, symbols: &Symbols) -> f64 {
        self.factors.iter().fold(self.coef, |acc, &(id, p)| {
            acc * int_pow(symbols.get(id).value, p)
        })
    }

    fn text_body(&self, symbols: &Symbols) -> String {
        let parts: Vec<String> = self
            .factors
            .iter()
            .map(|&(id, p)| {
                let s = &symbols.get(id).text;
                if p == 1 {
                    s.clone()
                } else {
                    format!("{s}^{p}")
                }
            })
            .collect();
        parts.join(" ")
    }

    fn latex_body(&self, symbols: &Symbols) -> String {
        let mut num = Vec::new();
        let mut den = Vec::new();
        for &(id, p) in &self.factors {
            let s = symbols.get(id);
            let target = if p > 0 { &mut num } else { &mut den };
            let q = p.abs();
            target.push(match (&s.latex_function, q) {
                (_, 1) => s.latex.clone(),
                (Some((f, a)), q) => format!("{f}^{{{q}}}{a}"),
                (None, q) => format!("{}^{{{q}}}", s.latex),
            });
        }
        let join = |v: &Vec<String>| v.join(" ");
        match (num.is_empty(), den.is_empty()) {
            (_, true) => join(&num),
            (true, false) => format!("\\frac{{1}}{{{}}}", join(&den)),
            (false, false) => format!("\\frac{{{}}}{{{}}}", join(&num), join(&den)),
        }
    }
}

/// Formats a numerical coefficient compactly: integers without a decimal point.
fn number(c: f64) -> String {
    if (c - c.round()).abs() < 1e-12 * c.abs().max(1.0) && c.abs() < 1e15 {
        format!("{}", c.round() as i64)
    } else {
        format!("{c}")
    }
}

/// A sum of monomials with like terms combined.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Polynomial {
    /// The terms, in the order first met.
    pub terms: Vec<Monomial>,
}

impl Polynomial {
    /// Adds a monomial, combining it with a like term; a term whose coefficient becomes
    /// zero is removed.
    pub fn add(&mut self, m: Monomial) {
        match self.terms.iter_mut().position(|t| t.factors == m.factors) {
            Some(i) => {
                self.terms[i].coef += m.coef;
                let scale = m.coef.abs().max(1.0);
                if self.terms[i].coef.abs() < 1e-12 * scale {
                    self.terms.remove(i);
                }
            }
            None => {
                if m.coef != 0.0 {
                    self.terms.push(m)
                }
            }
        }
    }

    /// True when there are no terms.
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// Numerical value.
    pub fn eval(&self, symbols: &Symbols) -> f64 {
        self.terms.iter().map(|t| t.eval(symbols)).sum()
    }

    /// Plain text, e.g. `I_c + 3 m_p r_c^2`; `None` when zero.
    pub fn text(&self, symbols: &Symbols) -> String {
        self.render(|m| m.text_body(symbols), " ")
    }

    /// LaTeX, e.g. `I_c + 3 m_p r_c^{2}`.
    pub fn latex(&self, symbols: &Symbols) -> String {
        self.render(|m| m.latex_body(symbols), " ")
    }

    fn render(&self, body: impl Fn(&Monomial) -> String, sep: &str) -> String {
        let mut out = String::new();
        for (i, t) in self.terms.iter().enumerate() {
            let b = body(t);
            let neg = t.coef < 0.0;
            let mag = t.coef.abs();
            let coef = if b.is_empty() {
                number(mag)
            } else if (mag - 1.0).abs() < 1e-15 {
                String::new()
            } else {
                format!("{}{sep}", number(mag))
            };
            let sign = match (i, neg) {
                (0, false) => "",
                (0, true) => "-",
                (_, false) => " + ",
                (_, true) => " - ",
            };
            out.push_str(sign);
            out.push_str(&coef);
            out.push_str(&b);
        }
        if out.is_empty() {
            out.push('0');
        }
        out
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// True when there are no terms (same as [`Polynomial::is_zero`]).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// True when a single term is printed (no brackets needed).
    pub fn is_single(&self) -> bool {
        self.terms.len() == 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_combine_powers_and_like_terms() {
        let mut s = Symbols::default();
        let k = s.add("K_t", "K_t", 2.0);
        let r = s.add("r_c", "r_c", 3.0);
        let c = s.add_function("cos", "alpha", "\\alpha", 0.5);
        let rc = r.mul(&c);
        let term = k.mul(&rc).mul(&rc);
        assert_eq!(term.eval(&s), 2.0 * 9.0 * 0.25);
        let mut p = Polynomial::default();
        p.add(term.clone());
        p.add(term.scale(2.0));
        assert_eq!(p.len(), 1);
        assert_eq!(p.text(&s), "3 K_t r_c^2 cos(alpha)^2");
        assert_eq!(p.latex(&s), "3 K_t r_c^{2} \\cos^{2}\\alpha");
        p.add(term.scale(-3.0));
        assert!(p.is_zero());
        assert_eq!(p.text(&s), "0");
    }

    #[test]
    fn negative_powers_print_as_fractions() {
        let mut s = Symbols::default();
        let i = s.add("I_c", "I_c", 2.0);
        let r = s.add("r_c", "r_c", 4.0);
        let m = i.mul(&r.pow(-2));
        assert_eq!(m.eval(&s), 0.125);
        let mut p = Polynomial::default();
        p.add(m.scale(-1.0));
        assert_eq!(p.latex(&s), "-\\frac{I_c}{r_c^{2}}");
        assert_eq!(p.text(&s), "-I_c r_c^-2");
    }
}
