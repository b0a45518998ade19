//! Tokenizer and recursive-descent parser of the expression language (grammar: the
//! module above), producing the syntax tree the tape compiler reads.

use super::*;

// ---------------------------------------------------------------------------
// Tokenizer
// ---------------------------------------------------------------------------

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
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
    pub(super) fn describe(&self) -> String {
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
pub(super) struct Token {
    pub(super) tok: Tok,
    /// Character position of the token's first character.
    pub(super) pos: usize,
}

pub(super) fn tokenize(src: &str) -> Result<Vec<Token>, ExprError> {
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
pub(super) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Node {
    Num(f64),
    Var(usize),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Call(Func, Vec<Node>),
}

/// A node together with the depth of its tree.
pub(super) type Sub = (Node, usize);

pub(super) struct Parser<'a> {
    pub(super) src: &'a str,
    pub(super) ctx: &'a Context,
    pub(super) tokens: Vec<Token>,
    pub(super) at: usize,
    pub(super) nesting: usize,
}

impl<'a> Parser<'a> {
    pub(super) fn peek(&self) -> &Token {
        // The token list always ends with `End` and `at` never moves past it.
        &self.tokens[self.at.min(self.tokens.len() - 1)]
    }

    pub(super) fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if self.at < self.tokens.len() - 1 {
            self.at += 1;
        }
        t
    }

    pub(super) fn err(&self, pos: usize, msg: impl Into<String>) -> ExprError {
        ExprError::at(self.src, pos, msg)
    }

    pub(super) fn nest(&mut self, pos: usize) -> Result<(), ExprError> {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(self.err(
                pos,
                format!("expression is nested too deeply (limit {MAX_NESTING})"),
            ));
        }
        Ok(())
    }

    pub(super) fn mk(&self, node: Node, depth: usize, pos: usize) -> Result<Sub, ExprError> {
        if depth > MAX_TREE_DEPTH {
            return Err(self.err(
                pos,
                format!("expression is too long or deep (tree depth limit {MAX_TREE_DEPTH})"),
            ));
        }
        Ok((node, depth))
    }

    pub(super) fn bin(&self, op: BinOp, a: Sub, b: Sub, pos: usize) -> Result<Sub, ExprError> {
        let depth = 1 + a.1.max(b.1);
        self.mk(Node::Bin(op, Box::new(a.0), Box::new(b.0)), depth, pos)
    }

    /// One level of left-associative binary operators: `operand (op operand)*`, with
    /// `op_of` naming this level's operators.
    fn left_associative(
        &mut self,
        op_of: fn(&Tok) -> Option<BinOp>,
        operand: fn(&mut Self) -> Result<Sub, ExprError>,
    ) -> Result<Sub, ExprError> {
        let mut lhs = operand(self)?;
        while let Some(op) = op_of(&self.peek().tok) {
            let pos = self.bump().pos;
            let rhs = operand(self)?;
            lhs = self.bin(op, lhs, rhs, pos)?;
        }
        Ok(lhs)
    }

    pub(super) fn expr(&mut self) -> Result<Sub, ExprError> {
        self.left_associative(
            |tok| match tok {
                Tok::Plus => Some(BinOp::Add),
                Tok::Minus => Some(BinOp::Sub),
                _ => None,
            },
            Self::term,
        )
    }

    pub(super) fn term(&mut self) -> Result<Sub, ExprError> {
        self.left_associative(
            |tok| match tok {
                Tok::Star => Some(BinOp::Mul),
                Tok::Slash => Some(BinOp::Div),
                _ => None,
            },
            Self::unary,
        )
    }

    pub(super) fn unary(&mut self) -> Result<Sub, ExprError> {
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

    pub(super) fn power(&mut self) -> Result<Sub, ExprError> {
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

    pub(super) fn primary(&mut self) -> Result<Sub, ExprError> {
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

    pub(super) fn expect_close(&mut self, open_pos: usize) -> Result<(), ExprError> {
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

    pub(super) fn value(&self, name: &str, pos: usize) -> Result<Sub, ExprError> {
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
        let hint = hint(crate::suggest::did_you_mean(name, self.ctx.value_names()));
        Err(self.err(pos, format!("unknown identifier `{name}`{hint}")))
    }

    pub(super) fn call(&mut self, name: &str, pos: usize) -> Result<Sub, ExprError> {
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
                let hint = hint(crate::suggest::did_you_mean(
                    name,
                    FUNCTIONS.iter().map(|&(n, _)| n),
                ));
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
