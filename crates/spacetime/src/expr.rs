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

/// Optimal-string-alignment distance (Levenshtein plus adjacent transposition,
/// so that `thtea` is one edit from `theta`).
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        d[i * w] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(w) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[(i - 1) * w + j] + 1)
                .min(d[i * w + j - 1] + 1)
                .min(d[(i - 1) * w + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[(i - 2) * w + j - 2] + 1);
            }
            d[i * w + j] = v;
        }
    }
    d[a.len() * w + b.len()]
}

/// The closest candidate within edit distance 2; a candidate must also keep
/// some of the name (distance below both lengths) so that one-letter typos do
/// not "suggest" an unrelated one-letter name.
fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let len = name.chars().count();
    candidates
        .filter(|c| *c != name)
        .map(|c| (edit_distance(name, c), c))
        .filter(|&(d, c)| d <= 2 && d < len.max(c.chars().count()))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

fn did_you_mean(s: Option<&str>) -> String {
    s.map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default()
}

// ---------------------------------------------------------------------------
// Tokenizer
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(v) => format!("number `{v}`"),
            Tok::Ident(s) => format!("identifier `{s}`"),
            Tok::Plus => "`+`".into(),
            Tok::Minus => "`-`".into(),
            Tok::Star => "`*`".into(),
            Tok::Slash => "`/`".into(),
            Tok::Caret => "`^`".into(),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Comma => "`,`".into(),
            Tok::End => "end of expression".into(),
        }
    }
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    /// Character position of the token's first character.
    pos: usize,
}

fn tokenize(src: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let tok = match c {
            c if c.is_whitespace() => {
                i += 1;
                continue;
            }
            '0'..='9' | '.' => {
                let mut mantissa_digits = 0;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                    mantissa_digits += 1;
                }
                if i < chars.len() && chars[i] == '.' {
                    i += 1;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                        mantissa_digits += 1;
                    }
                }
                if mantissa_digits == 0 {
                    return Err(ExprError::at(src, start, "a lone `.` is not a number"));
                }
                // An exponent only if digits follow, so that a stray `e` is
                // reported as such rather than swallowed.
                if i < chars.len() && matches!(chars[i], 'e' | 'E') {
                    let mut j = i + 1;
                    if j < chars.len() && matches!(chars[j], '+' | '-') {
                        j += 1;
                    }
                    if j < chars.len() && chars[j].is_ascii_digit() {
                        while j < chars.len() && chars[j].is_ascii_digit() {
                            j += 1;
                        }
                        i = j;
                    }
                }
                let text: String = chars[start..i].iter().collect();
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Tok::Num(v),
                    Ok(_) => {
                        return Err(ExprError::at(
                            src,
                            start,
                            format!("number `{text}` is too large"),
                        ))
                    }
                    Err(_) => {
                        return Err(ExprError::at(
                            src,
                            start,
                            format!("malformed number `{text}`"),
                        ))
                    }
                }
            }
            c if c.is_ascii_alphabetic() || c == '_' => {
                while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                Tok::Ident(chars[start..i].iter().collect())
            }
            '*' if chars.get(i + 1) == Some(&'*') => {
                i += 2;
                Tok::Caret
            }
            '+' | '-' | '*' | '/' | '^' | '(' | ')' | ',' => {
                i += 1;
                match c {
                    '+' => Tok::Plus,
                    '-' => Tok::Minus,
                    '*' => Tok::Star,
                    '/' => Tok::Slash,
                    '^' => Tok::Caret,
                    '(' => Tok::LParen,
                    ')' => Tok::RParen,
                    _ => Tok::Comma,
                }
            }
            other => {
                return Err(ExprError::at(
                    src,
                    start,
                    format!("unexpected character `{other}`"),
                ))
            }
        };
        out.push(Token { tok, pos: start });
    }
    out.push(Token {
        tok: Tok::End,
        pos: chars.len(),
    });
    Ok(out)
}

// ---------------------------------------------------------------------------
// Syntax tree and parser
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Num(f64),
    Var(usize),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

/// A node together with the depth of its tree.
type Sub = (Node, usize);

struct Parser<'a> {
    src: &'a str,
    ctx: &'a Context,
    tokens: Vec<Token>,
    at: usize,
    nesting: usize,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> &Token {
        // The token list always ends with `End` and `at` never moves past it.
        &self.tokens[self.at.min(self.tokens.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if self.at < self.tokens.len() - 1 {
            self.at += 1;
        }
        t
    }

    fn err(&self, pos: usize, msg: impl Into<String>) -> ExprError {
        ExprError::at(self.src, pos, msg)
    }

    fn nest(&mut self, pos: usize) -> Result<(), ExprError> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(self.err(
                pos,
                format!("expression is nested too deeply (limit {MAX_NESTING})"),
            ));
        }
        Ok(())
    }

    fn mk(&self, node: Node, depth: usize, pos: usize) -> Result<Sub, ExprError> {
        if depth > MAX_TREE_DEPTH {
            return Err(self.err(
                pos,
                format!("expression is too long or deep (tree depth limit {MAX_TREE_DEPTH})"),
            ));
        }
        Ok((node, depth))
    }

    fn bin(&self, op: BinOp, a: Sub, b: Sub, pos: usize) -> Result<Sub, ExprError> {
        let depth = 1 + a.1.max(b.1);
        self.mk(Node::Bin(op, Box::new(a.0), Box::new(b.0)), depth, pos)
    }

    fn expr(&mut self) -> Result<Sub, ExprError> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.peek().tok {
                Tok::Plus => BinOp::Add,
                Tok::Minus => BinOp::Sub,
                _ => return Ok(lhs),
            };
            let pos = self.bump().pos;
            let rhs = self.term()?;
            lhs = self.bin(op, lhs, rhs, pos)?;
        }
    }

    fn term(&mut self) -> Result<Sub, ExprError> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Star => BinOp::Mul,
                Tok::Slash => BinOp::Div,
                _ => return Ok(lhs),
            };
            let pos = self.bump().pos;
            let rhs = self.unary()?;
            lhs = self.bin(op, lhs, rhs, pos)?;
        }
    }

    fn unary(&mut self) -> Result<Sub, ExprError> {
        match self.peek().tok {
            Tok::Minus | Tok::Plus => {
                let t = self.bump();
                self.nest(t.pos)?;
                let (inner, depth) = self.unary()?;
                self.nesting -= 1;
                if t.tok == Tok::Plus {
                    Ok((inner, depth))
                } else {
                    self.mk(Node::Neg(Box::new(inner)), depth + 1, t.pos)
                }
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Sub, ExprError> {
        let base = self.primary()?;
        if self.peek().tok != Tok::Caret {
            return Ok(base);
        }
        let pos = self.bump().pos;
        self.nest(pos)?;
        // The exponent may carry its own sign (`2^-1`) and recursing through
        // `unary` makes `^` right-associative.
        let exponent = self.unary()?;
        self.nesting -= 1;
        self.bin(BinOp::Pow, base, exponent, pos)
    }

    fn primary(&mut self) -> Result<Sub, ExprError> {
        let t = self.bump();
        match t.tok {
            Tok::Num(v) => Ok((Node::Num(v), 1)),
            Tok::LParen => {
                self.nest(t.pos)?;
                let inner = self.expr()?;
                self.nesting -= 1;
                self.expect_close(t.pos)?;
                Ok(inner)
            }
            Tok::Ident(name) => {
                if self.peek().tok == Tok::LParen {
                    self.call(&name, t.pos)
                } else {
                    self.value(&name, t.pos)
                }
            }
            Tok::End if self.tokens.len() == 1 => Err(self.err(t.pos, "empty expression")),
            Tok::End => Err(self.err(
                t.pos,
                "unexpected end of expression; expected a number, variable, function call or `(`",
            )),
            other => Err(self.err(
                t.pos,
                format!(
                    "unexpected {}; expected a number, variable, function call or `(`",
                    other.describe()
                ),
            )),
        }
    }

    fn expect_close(&mut self, open_pos: usize) -> Result<(), ExprError> {
        let t = self.peek().clone();
        match t.tok {
            Tok::RParen => {
                self.bump();
                Ok(())
            }
            Tok::End => Err(self.err(
                t.pos,
                format!("missing `)` to close the `(` at position {open_pos}"),
            )),
            other => Err(self.err(
                t.pos,
                format!(
                    "expected `)` to close the `(` at position {open_pos}, found {}",
                    other.describe()
                ),
            )),
        }
    }

    fn value(&self, name: &str, pos: usize) -> Result<Sub, ExprError> {
        if let Some(i) = self.ctx.variable_index(name) {
            return Ok((Node::Var(i), 1));
        }
        if let Some(v) = self.ctx.parameter(name) {
            return Ok((Node::Num(v), 1));
        }
        if let Some(v) = lookup_constant(name) {
            return Ok((Node::Num(v), 1));
        }
        if lookup_function(name).is_some() {
            return Err(self.err(
                pos,
                format!("`{name}` is a function; call it as `{name}(...)`"),
            ));
        }
        let hint = did_you_mean(suggest(name, self.ctx.value_names()));
        Err(self.err(pos, format!("unknown identifier `{name}`{hint}")))
    }

    fn call(&mut self, name: &str, pos: usize) -> Result<Sub, ExprError> {
        let func = match lookup_function(name) {
            Some(f) => f,
            None => {
                if self.ctx.value_names().any(|v| v == name) {
                    return Err(self.err(
                        pos,
                        format!(
                            "`{name}` is not a function (implicit multiplication \
                             is not supported: write `{name}*(...)`)"
                        ),
                    ));
                }
                let hint = did_you_mean(suggest(name, FUNCTIONS.iter().map(|&(n, _)| n)));
                return Err(self.err(pos, format!("unknown function `{name}`{hint}")));
            }
        };
        let open = self.bump().pos; // the `(`
        self.nest(open)?;
        let mut args: Vec<Node> = Vec::new();
        let mut depth = 0;
        if self.peek().tok != Tok::RParen {
            loop {
                let (arg, d) = self.expr()?;
                args.push(arg);
                depth = depth.max(d);
                if self.peek().tok == Tok::Comma {
                    self.bump();
                } else {
                    break;
                }
            }
        }
        self.nesting -= 1;
        let close = self.peek().clone();
        match close.tok {
            Tok::RParen => {
                self.bump();
            }
            Tok::End => {
                return Err(self.err(
                    close.pos,
                    format!("missing `)` to close the call of `{name}` at position {open}"),
                ))
            }
            other => {
                return Err(self.err(
                    close.pos,
                    format!(
                        "expected `,` or `)` in the call of `{name}`, found {}",
                        other.describe()
                    ),
                ))
            }
        }
        if args.len() != func.arity() {
            let n = func.arity();
            return Err(self.err(
                pos,
                format!(
                    "`{name}` takes {n} argument{}, found {}",
                    if n == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        self.mk(Node::Call(func, args), depth + 1, pos)
    }
}

// ---------------------------------------------------------------------------
// Tape
// ---------------------------------------------------------------------------

/// Index of an instruction's result in the evaluation scratch.
type Slot = u32;

/// One straight-line instruction; operands refer to earlier slots.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(u32),
    Neg(Slot),
    Add(Slot, Slot),
    Sub(Slot, Slot),
    Mul(Slot, Slot),
    Div(Slot, Slot),
    /// Integer constant exponent: exact for negative bases, cheap.
    PowI(Slot, i32),
    /// Real constant exponent.
    PowF(Slot, f64),
    /// Variable exponent.
    Pow(Slot, Slot),
    F1(Func1, Slot),
    F2(Func2, Slot, Slot),
}

impl Op {
    /// A hashable identity for common-subexpression sharing (floats by bits).
    fn key(&self) -> (u8, u64, u64) {
        match *self {
            Op::Const(c) => (0, c.to_bits(), 0),
            Op::Var(i) => (1, i.into(), 0),
            Op::Neg(a) => (2, a.into(), 0),
            Op::Add(a, b) => (3, a.into(), b.into()),
            Op::Sub(a, b) => (4, a.into(), b.into()),
            Op::Mul(a, b) => (5, a.into(), b.into()),
            Op::Div(a, b) => (6, a.into(), b.into()),
            Op::PowI(a, n) => (7, a.into(), n as u32 as u64),
            Op::PowF(a, p) => (8, a.into(), p.to_bits()),
            Op::Pow(a, b) => (9, a.into(), b.into()),
            Op::F1(f, a) => (10 + f as u8, a.into(), 0),
            Op::F2(f, a, b) => (40 + f as u8, a.into(), b.into()),
        }
    }
}

/// A compiled, flat program computing one or more outputs from the context's
/// variables. Cheap to evaluate and generic over the number type.
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    ops: Vec<Op>,
    outputs: Vec<Slot>,
    /// Per output: bit `i` set when the output depends on variable `i`.
    output_deps: Vec<u64>,
    n_vars: usize,
}

/// Incrementally builds a [`Tape`] with folding and sharing.
struct Builder {
    ops: Vec<Op>,
    deps: Vec<u64>,
    seen: HashMap<(u8, u64, u64), Slot>,
}

impl Builder {
    fn new() -> Self {
        Builder {
            ops: Vec::new(),
            deps: Vec::new(),
            seen: HashMap::new(),
        }
    }

    fn constant(&self, s: Slot) -> Option<f64> {
        match self.ops[s as usize] {
            Op::Const(c) => Some(c),
            _ => None,
        }
    }

    fn emit(&mut self, op: Op) -> Slot {
        // Fold operations whose operands are all constants.
        let operands = operands_of(op);
        let op = if !operands.is_empty() && operands.iter().all(|&s| self.constant(s).is_some()) {
            let value = |s: Slot| self.constant(s).unwrap_or(f64::NAN);
            Op::Const(apply(op, &value, &[]))
        } else {
            op
        };
        if let Some(&s) = self.seen.get(&op.key()) {
            return s;
        }
        let deps = match op {
            Op::Var(i) => 1u64 << i,
            _ => operands_of(op)
                .iter()
                .fold(0, |m, &s| m | self.deps[s as usize]),
        };
        let slot = Slot::try_from(self.ops.len()).unwrap_or(Slot::MAX);
        self.ops.push(op);
        self.deps.push(deps);
        self.seen.insert(op.key(), slot);
        slot
    }

    fn compile(&mut self, node: &Node) -> Slot {
        match node {
            Node::Num(v) => self.emit(Op::Const(*v)),
            // Variable indices are < MAX_VARIABLES, checked by `Context`.
            Node::Var(i) => self.emit(Op::Var(*i as u32)),
            Node::Neg(a) => {
                let a = self.compile(a);
                self.emit(Op::Neg(a))
            }
            Node::Bin(op, a, b) => {
                let a = self.compile(a);
                let b = self.compile(b);
                self.binary(*op, a, b)
            }
            Node::Call(Func::One(f), args) => {
                let a = self.compile(&args[0]);
                self.emit(Op::F1(*f, a))
            }
            Node::Call(Func::Two(Func2::Pow), args) => {
                let a = self.compile(&args[0]);
                let b = self.compile(&args[1]);
                self.binary(BinOp::Pow, a, b)
            }
            Node::Call(Func::Two(f), args) => {
                let a = self.compile(&args[0]);
                let b = self.compile(&args[1]);
                self.emit(Op::F2(*f, a, b))
            }
        }
    }

    fn binary(&mut self, op: BinOp, a: Slot, b: Slot) -> Slot {
        let (ca, cb) = (self.constant(a), self.constant(b));
        match op {
            // Identities that are exact for every finite and infinite operand.
            BinOp::Add if ca == Some(0.0) => b,
            BinOp::Add | BinOp::Sub if cb == Some(0.0) => a,
            BinOp::Mul if ca == Some(1.0) => b,
            BinOp::Mul | BinOp::Div if cb == Some(1.0) => a,
            BinOp::Add => self.emit(Op::Add(a, b)),
            BinOp::Sub => self.emit(Op::Sub(a, b)),
            BinOp::Mul => self.emit(Op::Mul(a, b)),
            BinOp::Div => self.emit(Op::Div(a, b)),
            BinOp::Pow => match cb {
                Some(p) if ca.is_none() && p.fract() == 0.0 && p.abs() <= 64.0 => {
                    if p == 1.0 {
                        a
                    } else {
                        self.emit(Op::PowI(a, p as i32))
                    }
                }
                Some(p) if ca.is_none() => self.emit(Op::PowF(a, p)),
                _ => self.emit(Op::Pow(a, b)),
            },
        }
    }
}

/// `op` with its operand slots renamed through `map`.
fn remap(op: Op, map: &[Slot]) -> Op {
    let m = |s: Slot| map[s as usize];
    match op {
        Op::Const(_) | Op::Var(_) => op,
        Op::Neg(a) => Op::Neg(m(a)),
        Op::Add(a, b) => Op::Add(m(a), m(b)),
        Op::Sub(a, b) => Op::Sub(m(a), m(b)),
        Op::Mul(a, b) => Op::Mul(m(a), m(b)),
        Op::Div(a, b) => Op::Div(m(a), m(b)),
        Op::PowI(a, n) => Op::PowI(m(a), n),
        Op::PowF(a, p) => Op::PowF(m(a), p),
        Op::Pow(a, b) => Op::Pow(m(a), m(b)),
        Op::F1(f, a) => Op::F1(f, m(a)),
        Op::F2(f, a, b) => Op::F2(f, m(a), m(b)),
    }
}

/// The slots `op` reads.
fn operands_of(op: Op) -> Vec<Slot> {
    match op {
        Op::Const(_) | Op::Var(_) => vec![],
        Op::Neg(a) | Op::PowI(a, _) | Op::PowF(a, _) | Op::F1(_, a) => vec![a],
        Op::Add(a, b)
        | Op::Sub(a, b)
        | Op::Mul(a, b)
        | Op::Div(a, b)
        | Op::Pow(a, b)
        | Op::F2(_, a, b) => vec![a, b],
    }
}

/// `atan2(y, x)` with the exact derivative `(x dy − y dx)/(x² + y²)`.
///
/// num-dual's own `atan2` differentiates `atan(y/x)`, which is NaN where
/// `x = 0` (for example on the equatorial plane for `θ = atan2(ρ, z)`).
/// `u = (x₀ y − y₀ x)/(x₀² + y₀²)` has real part exactly 0 (the two products
/// are the same floating-point number) and exactly the wanted first
/// derivative, so `u + atan2(y₀, x₀)` is the result.
pub(crate) fn atan2<D: DualNum<Primitive = f64> + Copy>(y: D, x: D) -> D {
    atan2_with_value(y, x, y.re().atan2(x.re()))
}

/// [`atan2`] with its real part supplied by the caller (who may already know
/// it), saving the libm call.
pub(crate) fn atan2_with_value<D: DualNum<Primitive = f64> + Copy>(y: D, x: D, value: f64) -> D {
    let (y0, x0) = (y.re(), x.re());
    let r2 = x0 * x0 + y0 * y0;
    if r2 == 0.0 || !r2.is_finite() {
        // Derivative undefined at the origin; keep the value finite.
        return D::from(value);
    }
    (y * x0 - x * y0) / r2 + value
}

/// `a^b` for a variable exponent: `exp(b ln a)` for positive bases; for other
/// bases only integer exponents are real-valued.
fn pow_var<D: DualNum<Primitive = f64> + Copy>(a: D, b: D) -> D {
    if a.re() > 0.0 {
        a.powd(b)
    } else {
        let n = b.re();
        if n.fract() == 0.0 && n.abs() <= i32::MAX as f64 {
            a.powi(n as i32)
        } else {
            D::from(f64::NAN)
        }
    }
}

/// Executes one instruction. `slot` reads earlier results, `vars` are the
/// variable values.
#[inline(always)]
fn apply<D, F>(op: Op, slot: &F, vars: &[D]) -> D
where
    D: DualNum<Primitive = f64> + Copy,
    F: Fn(Slot) -> D,
{
    match op {
        Op::Const(c) => D::from(c),
        Op::Var(i) => vars[i as usize],
        Op::Neg(a) => -slot(a),
        Op::Add(a, b) => slot(a) + slot(b),
        Op::Sub(a, b) => slot(a) - slot(b),
        Op::Mul(a, b) => slot(a) * slot(b),
        Op::Div(a, b) => slot(a) / slot(b),
        Op::PowI(a, n) => slot(a).powi(n),
        Op::PowF(a, p) => slot(a).powf(p),
        Op::Pow(a, b) => pow_var(slot(a), slot(b)),
        Op::F1(f, a) => {
            let x = slot(a);
            match f {
                Func1::Sin => x.sin(),
                Func1::Cos => x.cos(),
                Func1::Tan => x.tan(),
                Func1::Asin => x.asin(),
                Func1::Acos => x.acos(),
                Func1::Atan => x.atan(),
                Func1::Sinh => x.sinh(),
                Func1::Cosh => x.cosh(),
                Func1::Tanh => x.tanh(),
                Func1::Exp => x.exp(),
                Func1::Ln => x.ln(),
                Func1::Sqrt => x.sqrt(),
                // Derivative +1 at 0 (the `x >= 0` branch).
                Func1::Abs => {
                    if x.re() < 0.0 {
                        -x
                    } else {
                        x
                    }
                }
            }
        }
        Op::F2(f, a, b) => {
            let (x, y) = (slot(a), slot(b));
            match f {
                Func2::Atan2 => atan2(x, y),
                Func2::Pow => pow_var(x, y),
                // The derivative is that of the chosen branch.
                Func2::Min => {
                    if y.re() < x.re() {
                        y
                    } else {
                        x
                    }
                }
                Func2::Max => {
                    if y.re() > x.re() {
                        y
                    } else {
                        x
                    }
                }
            }
        }
    }
}

impl Tape {
    /// Compiles several expressions (all parsed against contexts with the same
    /// number of variables) into one tape, sharing common subexpressions.
    /// Output `k` is `exprs[k]`.
    pub fn compile(exprs: &[&Expr]) -> Tape {
        let mut b = Builder::new();
        let outputs: Vec<Slot> = exprs.iter().map(|e| b.compile(&e.root)).collect();
        let output_deps = outputs.iter().map(|&s| b.deps[s as usize]).collect();

        // Drop instructions no output needs (constants made dead by folding),
        // renumbering the survivors; operands always precede their users.
        let mut live = vec![false; b.ops.len()];
        for &s in &outputs {
            live[s as usize] = true;
        }
        for i in (0..b.ops.len()).rev() {
            if live[i] {
                for s in operands_of(b.ops[i]) {
                    live[s as usize] = true;
                }
            }
        }
        let mut new_index = vec![0 as Slot; b.ops.len()];
        let mut ops = Vec::new();
        for (i, &op) in b.ops.iter().enumerate() {
            if live[i] {
                new_index[i] = ops.len() as Slot;
                ops.push(remap(op, &new_index));
            }
        }
        Tape {
            ops,
            outputs: outputs.iter().map(|&s| new_index[s as usize]).collect(),
            output_deps,
            n_vars: exprs.iter().map(|e| e.n_vars).max().unwrap_or(0),
        }
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of instructions (after folding and sharing).
    pub fn len(&self) -> usize {
        self.ops.len()
    }

    /// True when the tape has no instructions (no outputs).
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Whether output `output` depends (syntactically, after constant folding)
    /// on variable `var`.
    pub fn depends_on(&self, output: usize, var: usize) -> bool {
        var < MAX_VARIABLES
            && self
                .output_deps
                .get(output)
                .is_some_and(|m| m & (1u64 << var) != 0)
    }

    /// Evaluates all outputs into `out` (which must have room for
    /// [`n_outputs`](Self::n_outputs) values; extra entries are untouched).
    ///
    /// # Panics
    /// If `vars` has fewer entries than the context had variables, or `out`
    /// is too short (caller bugs, not user input).
    pub fn eval_into<D: DualNum<Primitive = f64> + Copy>(&self, vars: &[D], out: &mut [D]) {
        assert!(
            vars.len() >= self.n_vars,
            "tape needs {} variables, got {}",
            self.n_vars,
            vars.len()
        );
        assert!(out.len() >= self.outputs.len(), "output slice too short");
        let mut slots: Vec<D> = Vec::with_capacity(self.ops.len());
        for &op in &self.ops {
            let v = apply(op, &|s: Slot| slots[s as usize], vars);
            slots.push(v);
        }
        for (o, &s) in out.iter_mut().zip(&self.outputs) {
            *o = slots[s as usize];
        }
    }
}

// ---------------------------------------------------------------------------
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
        let e = err("1 + * 2");
        assert_eq!(e.position, Some(4));
        assert!(e.message.contains("unexpected `*`"), "{e}");

        let e = err("sin(r");
        assert_eq!(e.position, Some(5));
        assert!(e.message.contains("missing `)`"), "{e}");

        let e = err("(r + 1");
        assert_eq!(e.position, Some(6));
        assert!(e.message.contains("missing `)`"), "{e}");

        let e = err("2*rr");
        assert_eq!(e.position, Some(2));
        assert!(e.message.contains("unknown identifier `rr`"), "{e}");
        assert!(e.message.contains("did you mean `r`?"), "{e}");

        let e = err("r^2*sin(thtea)");
        assert_eq!(e.position, Some(8));
        assert!(e.message.contains("did you mean `theta`?"), "{e}");

        let e = err("sn(theta)");
        assert_eq!(e.position, Some(0));
        assert!(e.message.contains("unknown function `sn`"), "{e}");
        assert!(e.message.contains("did you mean `sin`?"), "{e}");

        let e = err("q + 1");
        assert!(!e.message.contains("did you mean"), "{e}");

        let e = err("1 + atan2(r)");
        assert_eq!(e.position, Some(4));
        assert!(e.message.contains("takes 2 arguments, found 1"), "{e}");

        let e = err("sin(r, theta)");
        assert_eq!(e.position, Some(0));
        assert!(e.message.contains("takes 1 argument, found 2"), "{e}");

        let e = err("sin()");
        assert!(e.message.contains("found 0"), "{e}");

        let e = err("r r");
        assert_eq!(e.position, Some(2));
        assert!(e.message.contains("implicit multiplication"), "{e}");

        let e = err("(r))");
        assert_eq!(e.position, Some(3));
        assert!(e.message.contains("unmatched `)`"), "{e}");

        let e = err("");
        assert_eq!(e.position, Some(0));
        assert!(e.message.contains("empty expression"), "{e}");
        let e = err("   ");
        assert!(e.message.contains("empty expression"), "{e}");

        let e = err("r +");
        assert_eq!(e.position, Some(3));
        assert!(e.message.contains("unexpected end"), "{e}");

        let e = err("r # 2");
        assert_eq!(e.position, Some(2));
        assert!(e.message.contains("unexpected character `#`"), "{e}");

        let e = err("r(2)");
        assert!(e.message.contains("not a function"), "{e}");

        let e = err("2*sin");
        assert_eq!(e.position, Some(2));
        assert!(e.message.contains("is a function"), "{e}");

        let e = err("1e999");
        assert!(e.message.contains("too large"), "{e}");

        let e = err("3 . 2");
        assert_eq!(e.position, Some(2));

        // Positions are in characters, not bytes.
        let e = err("θ + 1");
        assert_eq!(e.position, Some(0));
        let e = err("(θ) + rr");
        assert_eq!(e.position, Some(1));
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
