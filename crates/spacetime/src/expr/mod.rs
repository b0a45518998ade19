//! A small expression language for user-typed formulas, e.g. metric components
//! such as `-(1 - 2*M/r)` or `r^2*sin(theta)^2`.
//!
//! The pipeline is
//!
//! 1. a hand-written tokenizer and recursive-descent parser that produce an
//!    abstract syntax tree ([`Expr`]), resolving identifiers against a
//!    [`Context`] of variables (supplied at evaluation time) and named
//!    parameters (folded to constants);
//! 2. a compiler that flattens one or several trees into a single [`Tape`]: a
//!    straight-line (SSA) instruction list with constant folding and
//!    common-subexpression sharing, so that e.g. the `1 - 2*M/r` that appears
//!    in both `g_tt` and `g_rr` is evaluated once;
//! 3. an evaluator generic over [`num_dual::DualNum`], so that the same tape
//!    yields plain values (`f64`) or exact first derivatives by forward-mode
//!    automatic differentiation (`Dual64`, `DualSVec64<N>`, ...).
//!
//! # Grammar
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary (('^' | '**') unary)?        right-associative
//! primary := number | identifier | identifier '(' args ')' | '(' expr ')'
//! args    := expr (',' expr)*
//! ```
//!
//! Exponentiation binds tighter than unary minus (`-r^2` is `-(r^2)`) and is
//! right-associative (`2^3^2` is `2^9`). Numbers are `1`, `2.5`, `1e-3`, `.5`.
//! Functions: `sin cos tan asin acos atan atan2(y, x) sinh cosh tanh exp log ln
//! sqrt abs pow(a, b) min(a, b) max(a, b)` (`log` is the natural logarithm).
//! Constants: `pi`, `e`. There is no implicit multiplication.
//!
//! Errors ([`ExprError`]) carry the 0-based character position of the problem
//! and print the expression with a caret under it.

use num_dual::DualNum;
use std::collections::HashMap;
use std::fmt;

mod parse;
mod tape;

use parse::*;
pub use tape::Tape;
pub(crate) use tape::{atan2, atan2_with_value};

/// Deepest syntax tree accepted. Evaluation is iterative, but compiling and
/// dropping the tree recurse, so the depth is bounded to keep the stack safe
/// on any input.
const MAX_TREE_DEPTH: usize = 1000;
/// Deepest bracket / prefix-operator nesting accepted by the parser (each level
/// costs several parser stack frames).
const MAX_NESTING: usize = 256;
/// Variables are tracked in a `u64` dependency mask.
const MAX_VARIABLES: usize = 64;

/// Named constants that are always available.
const CONSTANTS: &[(&str, f64)] = &[("pi", std::f64::consts::PI), ("e", std::f64::consts::E)];

/// An error found while building a [`Context`] or parsing an expression.
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    /// The text the error refers to (the expression, or the offending name).
    pub expression: String,
    /// 0-based character (not byte) position in `expression`; `None` for
    /// errors that are not tied to a place, such as a bad parameter name.
    pub position: Option<usize>,
    /// Human-readable description.
    pub message: String,
}

impl ExprError {
    fn at(expression: &str, position: usize, message: impl Into<String>) -> Self {
        ExprError {
            expression: expression.to_owned(),
            position: Some(position),
            message: message.into(),
        }
    }

    fn general(expression: &str, message: impl Into<String>) -> Self {
        ExprError {
            expression: expression.to_owned(),
            position: None,
            message: message.into(),
        }
    }
}

/// Writes `expression`, a caret line under `position` (when known) and the
/// message. Control characters are shown as spaces so that the caret, which is
/// counted in characters, stays aligned.
pub(crate) fn write_caret_report(
    f: &mut fmt::Formatter<'_>,
    expression: &str,
    position: Option<usize>,
    message: &str,
    indent: &str,
) -> fmt::Result {
    let shown: String = expression
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    writeln!(f, "{indent}{shown}")?;
    if let Some(p) = position {
        writeln!(f, "{indent}{}^", " ".repeat(p))?;
    }
    write!(f, "{message}")
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_caret_report(f, &self.expression, self.position, &self.message, "")
    }
}

impl std::error::Error for ExprError {}

// ---------------------------------------------------------------------------
// Functions
// ---------------------------------------------------------------------------

/// One-argument functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Func1 {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Exp,
    Ln,
    Sqrt,
    Abs,
}

/// Two-argument functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Func2 {
    Atan2,
    Pow,
    Min,
    Max,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Func {
    One(Func1),
    Two(Func2),
}

impl Func {
    fn arity(self) -> usize {
        match self {
            Func::One(_) => 1,
            Func::Two(_) => 2,
        }
    }
}

const FUNCTIONS: &[(&str, Func)] = &[
    ("sin", Func::One(Func1::Sin)),
    ("cos", Func::One(Func1::Cos)),
    ("tan", Func::One(Func1::Tan)),
    ("asin", Func::One(Func1::Asin)),
    ("acos", Func::One(Func1::Acos)),
    ("atan", Func::One(Func1::Atan)),
    ("sinh", Func::One(Func1::Sinh)),
    ("cosh", Func::One(Func1::Cosh)),
    ("tanh", Func::One(Func1::Tanh)),
    ("exp", Func::One(Func1::Exp)),
    ("log", Func::One(Func1::Ln)),
    ("ln", Func::One(Func1::Ln)),
    ("sqrt", Func::One(Func1::Sqrt)),
    ("abs", Func::One(Func1::Abs)),
    ("atan2", Func::Two(Func2::Atan2)),
    ("pow", Func::Two(Func2::Pow)),
    ("min", Func::Two(Func2::Min)),
    ("max", Func::Two(Func2::Max)),
];

fn lookup_function(name: &str) -> Option<Func> {
    FUNCTIONS.iter().find(|(n, _)| *n == name).map(|&(_, f)| f)
}

fn lookup_constant(name: &str) -> Option<f64> {
    CONSTANTS.iter().find(|(n, _)| *n == name).map(|&(_, v)| v)
}

// ---------------------------------------------------------------------------
// Context
// ---------------------------------------------------------------------------

/// The names an expression may use: variables (values supplied at evaluation
/// time, in this order) and parameters (fixed values folded into the tape).
#[derive(Debug, Clone, PartialEq)]
pub struct Context {
    variables: Vec<String>,
    parameters: Vec<(String, f64)>,
}

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl Context {
    /// Builds a context.
    ///
    /// Every name must be an identifier (`[A-Za-z_][A-Za-z0-9_]*`), unique,
    /// and must not shadow a built-in function or constant (`pi`, `e`), so
    /// that an expression always means what it reads as. Parameter values
    /// must be finite. At most 64 variables.
    pub fn new<V, P>(variables: &[V], parameters: &[(P, f64)]) -> Result<Context, ExprError>
    where
        V: AsRef<str>,
        P: AsRef<str>,
    {
        if variables.len() > MAX_VARIABLES {
            return Err(ExprError::general(
                "",
                format!("at most {MAX_VARIABLES} variables are supported"),
            ));
        }
        let mut seen: Vec<&str> = Vec::new();
        let names = variables
            .iter()
            .map(|v| (v.as_ref(), "variable"))
            .chain(parameters.iter().map(|(p, _)| (p.as_ref(), "parameter")));
        for (name, kind) in names {
            if !is_identifier(name) {
                return Err(ExprError::general(
                    name,
                    format!(
                        "{kind} name `{name}` is not a valid identifier \
                         (letters, digits and `_`, not starting with a digit)"
                    ),
                ));
            }
            if lookup_function(name).is_some() {
                return Err(ExprError::general(
                    name,
                    format!("{kind} `{name}` clashes with the built-in function `{name}`"),
                ));
            }
            if lookup_constant(name).is_some() {
                return Err(ExprError::general(
                    name,
                    format!("{kind} `{name}` clashes with the built-in constant `{name}`"),
                ));
            }
            if seen.contains(&name) {
                return Err(ExprError::general(
                    name,
                    format!(
                        "the name `{name}` is defined more than once (as variable or parameter)"
                    ),
                ));
            }
            seen.push(name);
        }
        for (name, value) in parameters {
            if !value.is_finite() {
                return Err(ExprError::general(
                    name.as_ref(),
                    format!(
                        "parameter `{}` has the non-finite value {value}",
                        name.as_ref()
                    ),
                ));
            }
        }
        Ok(Context {
            variables: variables.iter().map(|v| v.as_ref().to_owned()).collect(),
            parameters: parameters
                .iter()
                .map(|(p, v)| (p.as_ref().to_owned(), *v))
                .collect(),
        })
    }

    /// The variable names, in evaluation order.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    fn variable_index(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v == name)
    }

    fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(p, _)| p == name)
            .map(|&(_, v)| v)
    }

    /// Names usable as values, for did-you-mean suggestions.
    fn value_names(&self) -> impl Iterator<Item = &str> {
        self.variables
            .iter()
            .map(String::as_str)
            .chain(self.parameters.iter().map(|(p, _)| p.as_str()))
            .chain(CONSTANTS.iter().map(|&(c, _)| c))
    }
}

// ---------------------------------------------------------------------------
// Did-you-mean
// ---------------------------------------------------------------------------

/// The hint appended to an unknown name's message ([`crate::suggest::did_you_mean`]).
fn hint(s: Option<&str>) -> String {
    s.map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default()
}

// Expr
// ---------------------------------------------------------------------------

/// A parsed expression, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    root: Node,
    n_vars: usize,
    tape: Tape,
}

impl Expr {
    /// Parses `src` against `ctx`.
    pub fn parse(src: &str, ctx: &Context) -> Result<Expr, ExprError> {
        let tokens = tokenize(src)?;
        let mut p = Parser {
            src,
            ctx,
            tokens,
            at: 0,
            nesting: 0,
        };
        let (root, _) = p.expr()?;
        let t = p.peek().clone();
        if t.tok != Tok::End {
            let msg = match t.tok {
                Tok::RParen => "unmatched `)`".to_owned(),
                Tok::Num(_) | Tok::Ident(_) | Tok::LParen => format!(
                    "unexpected {} after a complete expression (missing operator? \
                     implicit multiplication is not supported, write `*`)",
                    t.tok.describe()
                ),
                other => format!(
                    "unexpected {} after a complete expression",
                    other.describe()
                ),
            };
            return Err(ExprError::at(src, t.pos, msg));
        }
        let mut expr = Expr {
            source: src.to_owned(),
            root,
            n_vars: ctx.variables.len(),
            tape: Tape {
                ops: Vec::new(),
                outputs: Vec::new(),
                output_deps: Vec::new(),
                n_vars: 0,
            },
        };
        expr.tape = Tape::compile(&[&expr]);
        Ok(expr)
    }

    /// The source text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether the expression depends on variable `var` (after folding).
    pub fn depends_on(&self, var: usize) -> bool {
        self.tape.depends_on(0, var)
    }

    /// Evaluates with any dual-number type (or `f64`): pass seeded duals to
    /// get exact derivatives.
    ///
    /// # Panics
    /// If `vars` is shorter than the context's variable list.
    pub fn eval<D: DualNum<Primitive = f64> + Copy>(&self, vars: &[D]) -> D {
        let mut out = [D::from(0.0)];
        self.tape.eval_into(vars, &mut out);
        out[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    fn ctx(vars: &[&str]) -> Context {
        Context::new(vars, &[("M", 1.0), ("a_spin", 0.5)]).expect("valid context")
    }

    fn val(src: &str) -> f64 {
        Expr::parse(src, &ctx(&["x", "r"]))
            .unwrap_or_else(|e| panic!("{e}"))
            .eval(&[0.7, 2.0])
    }

    fn err(src: &str) -> ExprError {
        match Expr::parse(src, &ctx(&["t", "r", "theta", "phi"])) {
            Ok(_) => panic!("`{src}` should not parse"),
            Err(e) => e,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(val("2^3^2"), 512.0);
        assert_eq!(val("2**3**2"), 512.0);
        assert_eq!(val("-2^2"), -4.0);
        assert_eq!(val("(-2)^2"), 4.0);
        assert_eq!(val("1-2-3"), -4.0);
        assert_eq!(val("2*3+4"), 10.0);
        assert_eq!(val("2+3*4"), 14.0);
        assert_eq!(val("8/4/2"), 1.0);
        assert_eq!(val("2^-1"), 0.5);
        assert_eq!(val("-r^2"), -4.0);
        assert_eq!(val("--3"), 3.0);
        assert_eq!(val("+3 - -2"), 5.0);
        assert_eq!(val("2*-3"), -6.0);
        assert_eq!(val("(1+2)*(3+4)"), 21.0);
        assert_eq!(val("2^3*2"), 16.0);
        assert_eq!(val("r^2/r"), 2.0);
    }

    #[test]
    fn numbers_constants_parameters() {
        assert_eq!(val("1e-3"), 1e-3);
        assert_eq!(val(".5"), 0.5);
        assert_eq!(val("5."), 5.0);
        assert_eq!(val("2.5E+2"), 250.0);
        assert_eq!(val("pi"), std::f64::consts::PI);
        assert_eq!(val("e"), std::f64::consts::E);
        assert_eq!(val("2*M/r"), 1.0);
        assert_eq!(val("a_spin*4"), 2.0);
        assert_eq!(val("x"), 0.7);
    }

    #[test]
    fn function_values() {
        let x: f64 = 0.7;
        let cases: &[(&str, f64)] = &[
            ("sin(x)", x.sin()),
            ("cos(x)", x.cos()),
            ("tan(x)", x.tan()),
            ("asin(x)", x.asin()),
            ("acos(x)", x.acos()),
            ("atan(x)", x.atan()),
            ("atan2(x, -1)", x.atan2(-1.0)),
            ("sinh(x)", x.sinh()),
            ("cosh(x)", x.cosh()),
            ("tanh(x)", x.tanh()),
            ("exp(x)", x.exp()),
            ("log(x)", x.ln()),
            ("ln(x)", x.ln()),
            ("sqrt(x)", x.sqrt()),
            ("abs(-x)", x),
            ("pow(x, 3)", x.powi(3)),
            ("pow(2, x)", 2f64.powf(x)),
            ("x^x", x.powf(x)),
            ("min(x, 1)", x),
            ("max(x, 1)", 1.0),
            ("(-2)^3", -8.0),
        ];
        for (src, want) in cases {
            assert!(
                close(val(src), *want, 1e-15),
                "{src}: {} vs {want}",
                val(src)
            );
        }
    }

    /// d/dx of `f(x)` via `Dual64` against hand-written derivatives.
    #[test]
    fn function_derivatives_are_exact() {
        type F = fn(f64) -> f64;
        let cases: &[(&str, F)] = &[
            ("sin(x)", |x| x.cos()),
            ("cos(x)", |x| -x.sin()),
            ("tan(x)", |x| 1.0 / x.cos().powi(2)),
            ("asin(x)", |x| 1.0 / (1.0 - x * x).sqrt()),
            ("acos(x)", |x| -1.0 / (1.0 - x * x).sqrt()),
            ("atan(x)", |x| 1.0 / (1.0 + x * x)),
            ("atan2(x, 0.3)", |x| 0.3 / (x * x + 0.09)),
            ("atan2(0.3, x)", |x| -0.3 / (x * x + 0.09)),
            ("atan2(x, 0)", |_| 0.0),
            ("atan2(1, x)", |x| -1.0 / (x * x + 1.0)),
            ("sinh(x)", |x| x.cosh()),
            ("cosh(x)", |x| x.sinh()),
            ("tanh(x)", |x| 1.0 - x.tanh().powi(2)),
            ("exp(2*x)", |x| 2.0 * (2.0 * x).exp()),
            ("log(x)", |x| 1.0 / x),
            ("ln(3*x)", |x| 1.0 / x),
            ("sqrt(x)", |x| 0.5 / x.sqrt()),
            ("abs(x - 1)", |x| if x < 1.0 { -1.0 } else { 1.0 }),
            ("x^3", |x| 3.0 * x * x),
            ("x^-2", |x| -2.0 / x.powi(3)),
            ("x^2.5", |x| 2.5 * x.powf(1.5)),
            ("pow(2, x)", |x| 2f64.ln() * 2f64.powf(x)),
            ("x^x", |x| x.powf(x) * (x.ln() + 1.0)),
            ("min(x, 0.5)", |x| if x < 0.5 { 1.0 } else { 0.0 }),
            ("max(x^2, 0.5)", |x| if x * x > 0.5 { 2.0 * x } else { 0.0 }),
            ("1/(1-2*M/x)", |x| -2.0 / (x - 2.0).powi(2)),
            ("sin(x)^2*x^2", |x| {
                2.0 * x.sin() * x.cos() * x * x + 2.0 * x * x.sin().powi(2)
            }),
        ];
        let c = ctx(&["x"]);
        for (src, df) in cases {
            let e = Expr::parse(src, &c).unwrap_or_else(|e| panic!("{e}"));
            for &x in &[0.2, 0.45, 0.8] {
                let d = e.eval(&[Dual64::from_re(x).derivative()]);
                let want = df(x);
                assert!(
                    close(d.eps, want, 1e-13),
                    "{src} at {x}: {} vs {want}",
                    d.eps
                );
                assert!(close(d.re, e.eval(&[x]), 1e-15));
            }
        }
    }

    #[test]
    fn gradient_with_vector_duals() {
        use num_dual::DualSVec64;
        let c = ctx(&["x", "r"]);
        let e = Expr::parse("x^2*r + sin(x*r)", &c).unwrap();
        let (x, r) = (0.3, 1.7);
        let d = e.eval(&[
            DualSVec64::<2>::from_re(x).derivative(0),
            DualSVec64::<2>::from_re(r).derivative(1),
        ]);
        let g = d.eps.0.expect("derivative present");
        assert!(close(g[0], 2.0 * x * r + r * (x * r).cos(), 1e-14));
        assert!(close(g[1], x * x + x * (x * r).cos(), 1e-14));
    }

    #[test]
    fn error_positions_and_messages() {
        // (source, the character the error points at where checked, what the message says)
        let cases: &[(&str, Option<usize>, &[&str])] = &[
            ("1 + * 2", Some(4), &["unexpected `*`"]),
            ("sin(r", Some(5), &["missing `)`"]),
            ("(r + 1", Some(6), &["missing `)`"]),
            (
                "2*rr",
                Some(2),
                &["unknown identifier `rr`", "did you mean `r`?"],
            ),
            ("r^2*sin(thtea)", Some(8), &["did you mean `theta`?"]),
            (
                "sn(theta)",
                Some(0),
                &["unknown function `sn`", "did you mean `sin`?"],
            ),
            ("1 + atan2(r)", Some(4), &["takes 2 arguments, found 1"]),
            ("sin(r, theta)", Some(0), &["takes 1 argument, found 2"]),
            ("sin()", None, &["found 0"]),
            ("r r", Some(2), &["implicit multiplication"]),
            ("(r))", Some(3), &["unmatched `)`"]),
            ("", Some(0), &["empty expression"]),
            ("   ", None, &["empty expression"]),
            ("r +", Some(3), &["unexpected end"]),
            ("r # 2", Some(2), &["unexpected character `#`"]),
            ("r(2)", None, &["not a function"]),
            ("2*sin", Some(2), &["is a function"]),
            ("1e999", None, &["too large"]),
            ("3 . 2", Some(2), &[]),
            // Positions are in characters, not bytes.
            ("θ + 1", Some(0), &[]),
            ("(θ) + rr", Some(1), &[]),
        ];
        for &(src, position, needles) in cases {
            let e = err(src);
            if position.is_some() {
                assert_eq!(e.position, position, "{src:?}: {e}");
            }
            for needle in needles {
                assert!(e.message.contains(needle), "{src:?}: {e}");
            }
        }
        // No suggestion where no name is close.
        let e = err("q + 1");
        assert!(!e.message.contains("did you mean"), "{e}");
    }

    #[test]
    fn error_display_has_caret_under_position() {
        let e = err("2*rr");
        let shown = e.to_string();
        let lines: Vec<&str> = shown.lines().collect();
        assert_eq!(lines[0], "2*rr");
        assert_eq!(lines[1], "  ^");
        assert!(lines[2].contains("did you mean `r`?"));
    }

    #[test]
    fn context_rejects_clashing_names() {
        let vars = ["t", "r"];
        for bad in ["pi", "e", "sin", "r", "2x", "", "a-b"] {
            assert!(
                Context::new(&vars, &[(bad, 1.0)]).is_err(),
                "parameter `{bad}` should be rejected"
            );
        }
        assert!(Context::new(&vars, &[("M", f64::NAN)]).is_err());
        assert!(Context::new(&vars, &[("M", 1.0), ("M", 2.0)]).is_err());
        assert!(Context::new(&["t", "t"], &[] as &[(&str, f64)]).is_err());
        assert!(Context::new(&vars, &[("M", 1.0), ("Q_1", 2.0)]).is_ok());
    }

    #[test]
    fn constant_folding_and_sharing() {
        let c = ctx(&["r"]);
        let a = Expr::parse("-(1-2*M/r)", &c).unwrap();
        let b = Expr::parse("1/(1-2*M/r)", &c).unwrap();
        let tape = Tape::compile(&[&a, &b]);
        // 1, 2, r, 2/r, 1-2/r, -(…), 1/(…): `2*M` is folded to 2 and the
        // shared `1-2*M/r` is emitted once.
        assert_eq!(tape.len(), 7, "{tape:?}");
        let mut out = [0.0; 2];
        tape.eval_into(&[4.0], &mut out);
        assert_eq!(out, [-0.5, 2.0]);
        assert!(tape.depends_on(0, 0));
        let k = Expr::parse("sin(pi/2)*M", &c).unwrap();
        assert!(!k.depends_on(0));
        assert_eq!(k.eval(&[0.0]), 1.0);
    }

    /// Small deterministic generator so the test needs no extra crates.
    struct XorShift(u64);
    impl XorShift {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn below(&mut self, n: usize) -> usize {
            (self.next() % n as u64) as usize
        }
    }

    #[test]
    fn random_input_never_panics() {
        let c = ctx(&["t", "r", "theta", "phi"]);
        let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
        let pieces = [
            "r", "theta", "sin", "atan2", "pow", "(", ")", ",", "+", "-", "*", "/", "^", "**", "2",
            ".5", "1e-3", "e", "pi", "M", " ", "rr", "1e", ".", "min", "θ", "\t",
        ];
        for _ in 0..600 {
            let n = rng.below(24);
            let s: String = (0..n).map(|_| pieces[rng.below(pieces.len())]).collect();
            if let Ok(e) = Expr::parse(&s, &c) {
                let _ = e.eval(&[0.1, 3.0, 1.0, 0.5]);
                let _ = e.eval(&[Dual64::from_re(0.1).derivative(); 4]);
            }
        }
        for _ in 0..400 {
            let n = rng.below(32);
            let bytes: Vec<u8> = (0..n).map(|_| rng.next() as u8).collect();
            let s = String::from_utf8_lossy(&bytes);
            let _ = Expr::parse(&s, &c);
        }
    }

    #[test]
    fn deep_input_is_an_error_not_a_crash() {
        let c = ctx(&["r"]);
        let deep = format!("{}r{}", "(".repeat(100_000), ")".repeat(100_000));
        assert!(Expr::parse(&deep, &c).is_err());
        let minus = format!("{}r", "-".repeat(100_000));
        assert!(Expr::parse(&minus, &c).is_err());
        let long = vec!["r"; 100_000].join("+");
        assert!(Expr::parse(&long, &c).is_err());
        let pow = vec!["r"; 100_000].join("^");
        assert!(Expr::parse(&pow, &c).is_err());
        // Moderate sizes are fine.
        let ok = vec!["r"; 500].join("+");
        assert_eq!(Expr::parse(&ok, &c).unwrap().eval(&[1.0]), 500.0);
    }
}
