//! The syntax of cost expressions: tokens and a recursive-descent parser into [`Ast`], every
//! node with the column where it starts (1-based, in characters).
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := '-' unary | power
//! power   := atom ('^' unary)?                 (right-associative: a^b^c = a^(b^c))
//! atom    := NUMBER | NAME | NAME '(' args ')' | '(' expr ')'
//! args    := arg (',' arg)*
//! arg     := NAME '=' expr '..' expr           (an index range: `j = 1..7`)
//!          | NAME 'in' '[' NAME (',' NAME)* ']' (a list of points: `p in [elbow, wrist]`)
//!          | expr
//! ```
//!
//! Bounded (issue 25, item 6): the parser keeps an explicit count of its nesting (each pair of
//! parentheses, call, `-` and `^` is a level) and of the nodes it has made, and refuses an
//! expression nested more than [`MAX_DEPTH`] deep or of more than [`MAX_NODES`] nodes before
//! its own recursion or the tree can grow further: no input overflows the stack.

/// The deepest nesting of an expression: each pair of parentheses, function call, `-`, `^`
/// and chain of `+ -` or `* /` is a level (checked again on the checked tree, `expr.rs`). The
/// evaluator recurses once per level: with the Hessian's hyper-dual numbers a level takes about
/// 18 kB of stack in the dev profile (a chain of 110 nested levels overflowed a thread's 2 MiB),
/// so 32 levels use at most some 600 kB. The shipped expression (`toy-vehicle-low-elbows.toml`)
/// nests 5 deep.
pub const MAX_DEPTH: usize = 32;

/// The most nodes (numbers, names, operators, calls, ranges) of one expression: `sq(q(1) -
/// q0(1)) + ...` is 8 nodes a term, so a chain of 12,000 such terms stays within it; write
/// longer sums with `sum`. The parsed and the checked trees take some 20 MB at most.
pub const MAX_NODES: usize = 100_000;

/// The most tokens (numbers, names, symbols) of one expression, so that lexing a long text
/// stops early: four per node allows every node its parentheses and commas.
pub const MAX_TOKENS: usize = 4 * MAX_NODES;

/// The message of an expression nested too deep.
pub fn too_deep() -> String {
    format!(
        "the expression is nested more than {MAX_DEPTH} levels deep, the limit of an expression \
         (each pair of parentheses, function call, `-`, `^` and chain of `+ -` or `* /` is a level)"
    )
}

/// A parse or check error: the column (1-based, in characters) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// 1-based column in the expression.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ExprError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "column {}: {}", self.column, self.message)
    }
}

fn err<T>(column: usize, message: impl Into<String>) -> Result<T, ExprError> {
    Err(ExprError {
        column,
        message: message.into(),
    })
}

/// A binary operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^`
    Pow,
}

/// A parsed expression node.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    /// 1-based column where the node starts.
    pub column: usize,
    /// What it is.
    pub kind: AstKind,
}

/// A chain of `a + b + c ...` is a left-deep tree, as deep as it is long: it is dropped in a
/// loop, not by the recursion of the fields' own drops (issue 25, item 6).
impl Drop for Ast {
    fn drop(&mut self) {
        let mut stack = Vec::new();
        take_children(&mut self.kind, &mut stack);
        while let Some(mut a) = stack.pop() {
            take_children(&mut a.kind, &mut stack);
        }
    }
}

/// Moves the children of `k` onto `out`, leaving `k` a leaf.
fn take_children(k: &mut AstKind, out: &mut Vec<Ast>) {
    match std::mem::replace(k, AstKind::Num(0.0)) {
        AstKind::Neg(a) => out.push(*a),
        AstKind::Bin(_, a, b) | AstKind::Range(_, a, b) => {
            out.push(*a);
            out.push(*b);
        }
        AstKind::Call(_, args) => out.extend(args),
        AstKind::Num(_) | AstKind::Name(_) | AstKind::List(..) => {}
    }
}

/// The kinds of [`Ast`] nodes.
#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    /// A number.
    Num(f64),
    /// A name: a parameter, a constant, a point, an object, a bound index.
    Name(String),
    /// `name(args)`.
    Call(String, Vec<Ast>),
    /// `-a`.
    Neg(Box<Ast>),
    /// `a op b`.
    Bin(Op, Box<Ast>, Box<Ast>),
    /// `name = a..b` (only as an argument).
    Range(String, Box<Ast>, Box<Ast>),
    /// `name in [p, q, ...]` (only as an argument), each name with its column.
    List(String, Vec<(String, usize)>),
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Sym(&'static str),
    End,
}

fn lex(text: &str) -> Result<Vec<(Tok, usize)>, ExprError> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if out.len() >= MAX_TOKENS {
            return err(
                col,
                format!(
                    "the expression has more than {MAX_TOKENS} tokens (numbers, names, symbols), \
                     the limit of an expression; write long sums with `sum`"
                ),
            );
        }
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            while i < chars.len() && chars[i].is_ascii_digit() {
                i += 1;
            }
            // A decimal point, unless it starts `..`.
            if i < chars.len() && chars[i] == '.' && chars.get(i + 1) != Some(&'.') {
                i += 1;
                while i < chars.len() && chars[i].is_ascii_digit() {
                    i += 1;
                }
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let s: String = chars[start..i].iter().collect();
            match s.parse::<f64>() {
                Ok(v) => out.push((Tok::Num(v), col)),
                Err(_) => return err(col, format!("`{s}` is not a number")),
            }
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push((Tok::Name(chars[start..i].iter().collect()), col));
        } else {
            let two: String = chars[i..(i + 2).min(chars.len())].iter().collect();
            if two == ".." {
                out.push((Tok::Sym(".."), col));
                i += 2;
                continue;
            }
            let sym = match c {
                '+' => "+",
                '-' => "-",
                '*' => "*",
                '/' => "/",
                '^' => "^",
                '(' => "(",
                ')' => ")",
                '[' => "[",
                ']' => "]",
                ',' => ",",
                '=' => "=",
                _ => return err(col, format!("unexpected character `{c}`")),
            };
            out.push((Tok::Sym(sym), col));
            i += 1;
        }
    }
    out.push((Tok::End, chars.len() + 1));
    Ok(out)
}

struct Parser {
    toks: Vec<(Tok, usize)>,
    pos: usize,
    /// The nesting now (explicit, so that the recursion is bounded by [`MAX_DEPTH`]).
    depth: usize,
    /// The nodes made so far.
    nodes: usize,
}

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number {v}"),
        Tok::Name(n) => format!("`{n}`"),
        Tok::Sym(s) => format!("`{s}`"),
        Tok::End => "the end of the expression".into(),
    }
}

impl Parser {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }
    fn col(&self) -> usize {
        self.toks[self.pos].1
    }
    fn next(&mut self) -> (Tok, usize) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }
    fn is(&self, s: &str) -> bool {
        matches!(self.peek(), Tok::Sym(x) if *x == s)
    }
    fn expect(&mut self, s: &str) -> Result<(), ExprError> {
        if self.is(s) {
            self.next();
            Ok(())
        } else {
            err(
                self.col(),
                format!("expected `{s}`, found {}", describe(self.peek())),
            )
        }
    }

    /// A new node, counted against [`MAX_NODES`].
    fn node(&mut self, column: usize, kind: AstKind) -> Result<Ast, ExprError> {
        self.count(column)?;
        Ok(Ast { column, kind })
    }

    /// Counts one node (at `column`) against [`MAX_NODES`].
    fn count(&mut self, column: usize) -> Result<(), ExprError> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return err(
                column,
                format!(
                    "the expression has more than {MAX_NODES} nodes (numbers, names, operators, \
                     calls), the limit of an expression; write long sums with `sum`"
                ),
            );
        }
        Ok(())
    }

    /// Runs `f` one level deeper, refused past [`MAX_DEPTH`].
    fn nested<T>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<T, ExprError>,
    ) -> Result<T, ExprError> {
        if self.depth >= MAX_DEPTH {
            return err(self.col(), too_deep());
        }
        self.depth += 1;
        let r = f(self);
        self.depth -= 1;
        r
    }

    fn expr(&mut self) -> Result<Ast, ExprError> {
        self.nested(|p| {
            let mut a = p.term()?;
            while p.is("+") || p.is("-") {
                let op = if p.is("+") { Op::Add } else { Op::Sub };
                p.next();
                let b = p.term()?;
                a = p.node(a.column, AstKind::Bin(op, Box::new(a), Box::new(b)))?;
            }
            Ok(a)
        })
    }

    fn term(&mut self) -> Result<Ast, ExprError> {
        let mut a = self.unary()?;
        while self.is("*") || self.is("/") {
            let op = if self.is("*") { Op::Mul } else { Op::Div };
            self.next();
            let b = self.unary()?;
            a = self.node(a.column, AstKind::Bin(op, Box::new(a), Box::new(b)))?;
        }
        Ok(a)
    }

    fn unary(&mut self) -> Result<Ast, ExprError> {
        if self.is("-") {
            let column = self.col();
            self.next();
            let a = self.nested(|p| p.unary())?;
            return self.node(column, AstKind::Neg(Box::new(a)));
        }
        let a = self.atom()?;
        if self.is("^") {
            self.next();
            let b = self.nested(|p| p.unary())?;
            return self.node(a.column, AstKind::Bin(Op::Pow, Box::new(a), Box::new(b)));
        }
        Ok(a)
    }

    fn atom(&mut self) -> Result<Ast, ExprError> {
        let (t, column) = self.next();
        match t {
            Tok::Num(v) => self.node(column, AstKind::Num(v)),
            Tok::Name(n) => {
                if self.is("(") {
                    self.next();
                    let mut args = Vec::new();
                    if !self.is(")") {
                        loop {
                            args.push(self.arg()?);
                            if self.is(",") {
                                self.next();
                            } else {
                                break;
                            }
                        }
                    }
                    self.expect(")")?;
                    self.node(column, AstKind::Call(n, args))
                } else {
                    self.node(column, AstKind::Name(n))
                }
            }
            Tok::Sym("(") => {
                let a = self.expr()?;
                self.expect(")")?;
                Ok(a)
            }
            t => err(column, format!("expected a value, found {}", describe(&t))),
        }
    }

    fn arg(&mut self) -> Result<Ast, ExprError> {
        let column = self.col();
        if let Tok::Name(n) = self.peek().clone() {
            let after = &self.toks[(self.pos + 1).min(self.toks.len() - 1)].0;
            if matches!(after, Tok::Sym("=")) {
                self.next();
                self.next();
                let a = self.expr()?;
                self.expect("..")?;
                let b = self.expr()?;
                return self.node(column, AstKind::Range(n, Box::new(a), Box::new(b)));
            }
            if matches!(after, Tok::Name(k) if k == "in") {
                self.next();
                self.next();
                self.expect("[")?;
                let mut items = Vec::new();
                loop {
                    match self.next() {
                        (Tok::Name(p), c) => {
                            self.count(c)?;
                            items.push((p, c));
                        }
                        (t, c) => {
                            return err(c, format!("expected a point, found {}", describe(&t)))
                        }
                    }
                    if self.is(",") {
                        self.next();
                    } else {
                        break;
                    }
                }
                self.expect("]")?;
                return self.node(column, AstKind::List(n, items));
            }
        }
        self.expr()
    }
}

/// Parses an expression.
pub fn parse(text: &str) -> Result<Ast, ExprError> {
    let toks = lex(text)?;
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        nodes: 0,
    };
    if matches!(p.peek(), Tok::End) {
        return err(1, "the expression is empty");
    }
    let a = p.expr()?;
    if !matches!(p.peek(), Tok::End) {
        return err(
            p.col(),
            format!("unexpected {} after the expression", describe(p.peek())),
        );
    }
    Ok(a)
}
