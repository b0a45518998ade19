//! The tape: syntax trees flattened into one straight-line (SSA) instruction list with
//! constant folding and common-subexpression sharing, and its evaluation on any
//! [`num_dual::DualNum`].

use super::*;

// Tape
// ---------------------------------------------------------------------------

/// Index of an instruction's result in the evaluation scratch.
pub(super) type Slot = u32;

/// One straight-line instruction; operands refer to earlier slots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Op {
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
    pub(super) fn key(&self) -> (u8, u64, u64) {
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
    pub(super) ops: Vec<Op>,
    pub(super) outputs: Vec<Slot>,
    /// Per output: bit `i` set when the output depends on variable `i`.
    pub(super) output_deps: Vec<u64>,
    pub(super) n_vars: usize,
}

/// Incrementally builds a [`Tape`] with folding and sharing.
pub(super) struct Builder {
    pub(super) ops: Vec<Op>,
    pub(super) deps: Vec<u64>,
    pub(super) seen: HashMap<(u8, u64, u64), Slot>,
}

impl Builder {
    pub(super) fn new() -> Self {
        Builder {
            ops: Vec::new(),
            deps: Vec::new(),
            seen: HashMap::new(),
        }
    }

    pub(super) fn constant(&self, s: Slot) -> Option<f64> {
        match self.ops[s as usize] {
            Op::Const(c) => Some(c),
            _ => None,
        }
    }

    pub(super) fn emit(&mut self, op: Op) -> Slot {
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

    pub(super) fn compile(&mut self, node: &Node) -> Slot {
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

    pub(super) fn binary(&mut self, op: BinOp, a: Slot, b: Slot) -> Slot {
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
pub(super) fn remap(op: Op, map: &[Slot]) -> Op {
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
pub(super) fn operands_of(op: Op) -> Vec<Slot> {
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
pub(super) fn pow_var<D: DualNum<Primitive = f64> + Copy>(a: D, b: D) -> D {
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
pub(super) fn apply<D, F>(op: Op, slot: &F, vars: &[D]) -> D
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
