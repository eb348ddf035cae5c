//! Declaring a model: variable groups, objective terms and constraint families.

use crate::block::ErasedBlock;
use crate::index::IndexSet;
use crate::vars::{Sel, VarGroup, Vars};
use crate::{Block, ModelError};
use std::sync::Arc;

/// The algebraic class of a term or family, for backends that only take some classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Class {
    /// Affine in the variables.
    Linear,
    /// At most quadratic.
    Quadratic,
    /// Anything else.
    Nonlinear,
    /// Not declared: [`Model::compile`] measures it from exact second derivatives at the start
    /// and at points near it ([`crate::Problem::measured_classes`]) and uses the class found. A
    /// compiled problem never has this class.
    Auto,
}

impl std::fmt::Display for Class {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Class::Linear => "linear",
            Class::Quadratic => "quadratic",
            Class::Nonlinear => "nonlinear",
            Class::Auto => "auto",
        })
    }
}

type ReadsFn = Arc<dyn Fn(&[usize]) -> Vec<Sel> + Send + Sync>;

/// Which variables the blocks of a term or family read.
#[derive(Clone)]
pub(crate) enum Reads {
    /// Every block reads the same variables.
    Same(Vec<Sel>),
    /// Chosen per block from the block's index tuple.
    PerBlock(ReadsFn),
}

/// A declared objective term or constraint family. Clones share the block (a restricted
/// problem, [`crate::Problem::restrict`], evaluates the same blocks as its parent).
#[derive(Clone)]
pub(crate) struct Entry {
    pub name: String,
    pub class: Class,
    /// One block per tuple (for a term, the tuples it sums over).
    pub blocks: IndexSet,
    pub reads: Reads,
    /// The families whose rows a block writes, in order (one for a plain family, several for a
    /// group; none for a term).
    pub members: Vec<Member>,
    pub block: Arc<dyn ErasedBlock>,
}

/// One family of an entry: its rows in every block.
#[derive(Clone)]
pub(crate) struct Member {
    pub name: String,
    /// The full index set, blocks x rows (for labels).
    pub index: IndexSet,
    /// The rows of one block.
    pub rows: IndexSet,
    /// Bounds per row of `index`.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Entry {
    /// Rows one block writes: the members' rows, concatenated.
    pub fn rows_per_block(&self) -> usize {
        self.members.iter().map(|m| m.rows.len()).sum()
    }
}

/// A nonlinear program being declared. [`Model::compile`] turns it into a [`crate::Problem`].
///
/// See the crate documentation for a complete example.
pub struct Model {
    pub(crate) name: String,
    pub(crate) groups: Vec<VarGroup>,
    pub(crate) n_full: usize,
    pub(crate) terms: Vec<Entry>,
    pub(crate) families: Vec<Entry>,
    /// Put before every name declared from now on ([`Model::set_prefix`]).
    pub(crate) prefix: String,
}

fn check_name(kind: &'static str, name: &str) -> Result<(), ModelError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(ModelError::InvalidName {
            kind,
            name: name.to_string(),
        })
    }
}

impl Model {
    /// An empty model.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            groups: Vec::new(),
            n_full: 0,
            terms: Vec::new(),
            families: Vec::new(),
            prefix: String::new(),
        }
    }

    /// Puts `prefix` before the name of every variable group, objective term, constraint
    /// family and group declared from now on (until the next call; `""` for none), so that
    /// code which declares one part of a model with fixed names can declare it twice: the two
    /// arms of a bimanual problem as `right.pose` and `left.pose`. Names given to
    /// [`Model::set_class`] are full names.
    pub fn set_prefix(&mut self, prefix: &str) {
        self.prefix = prefix.to_string();
    }

    fn full(&self, name: &str) -> String {
        format!("{}{name}", self.prefix)
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Starts declaring a group of `len` variables: unbounded, starting at zero, none fixed.
    pub fn variables(&mut self, name: &str, len: usize) -> VarsBuilder<'_> {
        VarsBuilder {
            name: self.full(name),
            model: self,
            lower: vec![f64::NEG_INFINITY; len],
            upper: vec![f64::INFINITY; len],
            start: vec![0.0; len],
            fixed: vec![None; len],
            error: None,
        }
    }

    /// Starts declaring an objective term: a single block by default, see [`TermBuilder::over`].
    pub fn objective<B: Block>(&mut self, name: &str, block: B) -> TermBuilder<'_> {
        TermBuilder {
            name: self.full(name),
            model: self,
            index: IndexSet::scalar(),
            reads: None,
            class: Class::Nonlinear,
            block: Arc::new(block),
        }
    }

    /// Starts declaring a constraint family over `index`. By default every tuple of `index` is
    /// its own block of one row; [`FamilyBuilder::block_dims`] groups rows into blocks.
    pub fn constraints<B: Block>(
        &mut self,
        name: &str,
        index: IndexSet,
        block: B,
    ) -> FamilyBuilder<'_> {
        let dims = index.dims().len();
        FamilyBuilder {
            name: self.full(name),
            model: self,
            index,
            block_dims: dims,
            reads: None,
            class: Class::Nonlinear,
            bounds: RowBounds::Uniform(f64::NEG_INFINITY, 0.0),
            block: Arc::new(block),
        }
    }

    /// Starts declaring a group of families computed by one block per tuple of `blocks` (see
    /// [`GroupBuilder`]).
    pub fn constraint_group<B: Block>(
        &mut self,
        name: &str,
        blocks: IndexSet,
        block: B,
    ) -> GroupBuilder<'_> {
        GroupBuilder {
            name: self.full(name),
            model: self,
            blocks,
            reads: None,
            class: Class::Nonlinear,
            members: Vec::new(),
            block: Arc::new(block),
        }
    }

    /// Changes the declared class of the objective term or constraint family `name` (a group
    /// by any of its members' names: the members share one block, hence one class), e.g. to
    /// [`Class::Auto`] to let [`Model::compile`] measure it.
    pub fn set_class(&mut self, name: &str, class: Class) -> Result<(), ModelError> {
        let entry = self.terms.iter_mut().find(|t| t.name == name).or_else(|| {
            self.families
                .iter_mut()
                .find(|f| f.name == name || f.members.iter().any(|m| m.name == name))
        });
        match entry {
            Some(e) => {
                e.class = class;
                Ok(())
            }
            None => Err(ModelError::UnknownName {
                kind: "objective term or constraint family",
                name: name.to_string(),
            }),
        }
    }

    /// The names of the objective terms, then of the families (a group by its members), in
    /// declaration order.
    pub fn entry_names(&self) -> Vec<String> {
        self.terms
            .iter()
            .map(|t| t.name.clone())
            .chain(
                self.families
                    .iter()
                    .flat_map(|f| f.members.iter().map(|m| m.name.clone())),
            )
            .collect()
    }

    fn name_taken(&self, name: &str) -> Option<&'static str> {
        if self.groups.iter().any(|g| g.name == name) {
            Some("variable group")
        } else if self.terms.iter().any(|t| t.name == name) {
            Some("objective term")
        } else if self
            .families
            .iter()
            .any(|t| t.name == name || t.members.iter().any(|m| m.name == name))
        {
            Some("constraint family")
        } else {
            None
        }
    }

    fn claim(&self, kind: &'static str, name: &str) -> Result<(), ModelError> {
        check_name(kind, name)?;
        match self.name_taken(name) {
            Some(kind) => Err(ModelError::DuplicateName {
                kind,
                name: name.to_string(),
            }),
            None => Ok(()),
        }
    }
}

/// Declares a variable group; finish with [`VarsBuilder::add`].
pub struct VarsBuilder<'m> {
    model: &'m mut Model,
    name: String,
    lower: Vec<f64>,
    upper: Vec<f64>,
    start: Vec<f64>,
    fixed: Vec<Option<f64>>,
    error: Option<ModelError>,
}

impl VarsBuilder<'_> {
    fn set(&mut self, what: &str, dst: usize, v: &[f64]) {
        if v.len() != self.lower.len() && self.error.is_none() {
            self.error = Some(ModelError::DimensionMismatch {
                what: format!("{what} of variable group `{}`", self.name),
                expected: self.lower.len(),
                got: v.len(),
            });
            return;
        }
        let target = match dst {
            0 => &mut self.lower,
            1 => &mut self.upper,
            _ => &mut self.start,
        };
        target.copy_from_slice(v);
    }
    /// The same bounds for every variable of the group.
    pub fn bounds(mut self, lower: f64, upper: f64) -> Self {
        self.lower.fill(lower);
        self.upper.fill(upper);
        self
    }
    /// Lower bounds, one per variable (`-inf` for none).
    pub fn lower(mut self, v: &[f64]) -> Self {
        self.set("lower bounds", 0, v);
        self
    }
    /// Upper bounds, one per variable (`+inf` for none).
    pub fn upper(mut self, v: &[f64]) -> Self {
        self.set("upper bounds", 1, v);
        self
    }
    /// Start values, one per variable.
    pub fn start(mut self, v: &[f64]) -> Self {
        self.set("start", 2, v);
        self
    }
    /// The same start value for every variable.
    pub fn start_all(mut self, v: f64) -> Self {
        self.start.fill(v);
        self
    }
    /// Fixes variable `i` of the group at `value`: it is no longer a variable of the compiled
    /// problem, but blocks still read it.
    pub fn fix(mut self, i: usize, value: f64) -> Self {
        if i < self.fixed.len() {
            self.fixed[i] = Some(value);
        } else if self.error.is_none() {
            self.error = Some(ModelError::VariableOutOfRange {
                what: format!("fix in variable group `{}`", self.name),
                index: i,
                len: self.fixed.len(),
            });
        }
        self
    }

    /// Validates and adds the group.
    pub fn add(self) -> Result<Vars, ModelError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.model.claim("variable group", &self.name)?;
        for i in 0..self.lower.len() {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if lo.is_nan()
                || hi.is_nan()
                || lo > hi
                || lo == f64::INFINITY
                || hi == f64::NEG_INFINITY
            {
                return Err(ModelError::InvalidBounds {
                    what: format!("{}[{i}]", self.name),
                    lower: lo,
                    upper: hi,
                });
            }
            if !self.start[i].is_finite() {
                return Err(ModelError::NonFiniteValue {
                    what: format!("start of {}[{i}]", self.name),
                    value: self.start[i],
                });
            }
            if let Some(v) = self.fixed[i] {
                if !v.is_finite() {
                    return Err(ModelError::NonFiniteValue {
                        what: format!("fixed value of {}[{i}]", self.name),
                        value: v,
                    });
                }
            }
        }
        let len = self.lower.len();
        let vars = Vars {
            group: self.model.groups.len(),
            offset: self.model.n_full,
            len,
        };
        self.model.groups.push(VarGroup {
            name: self.name,
            lower: self.lower,
            upper: self.upper,
            start: self.start,
            fixed: self.fixed,
        });
        self.model.n_full += len;
        Ok(vars)
    }
}

fn check_sels(model: &Model, who: &str, sels: &[Sel]) -> Result<(), ModelError> {
    for s in sels {
        if let Some((index, len)) = s.bad {
            return Err(ModelError::VariableOutOfRange {
                what: format!("variables read by `{who}`"),
                index,
                len,
            });
        }
        if s.start + s.len > model.n_full {
            return Err(ModelError::VariableOutOfRange {
                what: format!("variables read by `{who}`"),
                index: s.start + s.len,
                len: model.n_full,
            });
        }
    }
    Ok(())
}

/// The methods every builder shares: which variables the blocks read, and the class.
macro_rules! reads_and_class {
    ($what:literal) => {
        /// Every block reads these variables, in this order.
        pub fn reads(mut self, sels: &[Sel]) -> Self {
            self.reads = Some(Reads::Same(sels.to_vec()));
            self
        }
        /// The variables read by a block, from the values of its index tuple.
        pub fn reads_with(
            mut self,
            f: impl Fn(&[usize]) -> Vec<Sel> + Send + Sync + 'static,
        ) -> Self {
            self.reads = Some(Reads::PerBlock(Arc::new(f)));
            self
        }
        #[doc = concat!("The class of the ", $what, " (nonlinear unless told).")]
        pub fn class(mut self, class: Class) -> Self {
            self.class = class;
            self
        }
    };
}

/// Declares an objective term; finish with [`TermBuilder::add`].
pub struct TermBuilder<'m> {
    model: &'m mut Model,
    name: String,
    index: IndexSet,
    reads: Option<Reads>,
    class: Class,
    block: Arc<dyn ErasedBlock>,
}

impl TermBuilder<'_> {
    /// The term is the sum of one block per tuple of `index` (like AMPL's `sum {i in I}`).
    pub fn over(mut self, index: IndexSet) -> Self {
        self.index = index;
        self
    }
    reads_and_class!("term");
    /// Validates and adds the term.
    pub fn add(self) -> Result<(), ModelError> {
        self.model.claim("objective term", &self.name)?;
        self.index.validate()?;
        let reads = self.reads.unwrap_or(Reads::Same(Vec::new()));
        if let Reads::Same(s) = &reads {
            check_sels(self.model, &self.name, s)?;
        }
        self.model.terms.push(Entry {
            name: self.name,
            class: self.class,
            blocks: self.index,
            reads,
            members: Vec::new(),
            block: self.block,
        });
        Ok(())
    }
}

type BoundsFn = Box<dyn Fn(&[usize]) -> (f64, f64)>;

enum RowBounds {
    Uniform(f64, f64),
    PerRow(BoundsFn),
}

/// Declares a constraint family; finish with [`FamilyBuilder::add`].
///
/// Rows are `lower <= g(x) <= upper`; by default `g(x) <= 0`.
pub struct FamilyBuilder<'m> {
    model: &'m mut Model,
    name: String,
    index: IndexSet,
    block_dims: usize,
    reads: Option<Reads>,
    class: Class,
    bounds: RowBounds,
    block: Arc<dyn ErasedBlock>,
}

impl FamilyBuilder<'_> {
    /// The first `k` dimensions of the index set choose the block; the others the row within it.
    /// `block_dims(0)` makes the whole family one block.
    pub fn block_dims(mut self, k: usize) -> Self {
        self.block_dims = k;
        self
    }
    reads_and_class!("family");
    /// `lower <= g <= upper` for every row (equality when equal; infinite sides allowed).
    pub fn bounds(mut self, lower: f64, upper: f64) -> Self {
        self.bounds = RowBounds::Uniform(lower, upper);
        self
    }
    /// `g <= upper`.
    pub fn upper(self, upper: f64) -> Self {
        self.bounds(f64::NEG_INFINITY, upper)
    }
    /// `g >= lower`.
    pub fn lower(self, lower: f64) -> Self {
        self.bounds(lower, f64::INFINITY)
    }
    /// `g == value`.
    pub fn equal(self, value: f64) -> Self {
        self.bounds(value, value)
    }
    /// Bounds per row, from the values of the row's full index tuple.
    pub fn bounds_with(mut self, f: impl Fn(&[usize]) -> (f64, f64) + 'static) -> Self {
        self.bounds = RowBounds::PerRow(Box::new(f));
        self
    }

    /// Validates and adds the family.
    pub fn add(self) -> Result<(), ModelError> {
        self.model.claim("constraint family", &self.name)?;
        self.index.validate()?;
        let dims = self.index.dims().len();
        if self.block_dims > dims {
            return Err(ModelError::BlockDims {
                family: self.name,
                block_dims: self.block_dims,
                dims,
            });
        }
        let reads = self.reads.unwrap_or(Reads::Same(Vec::new()));
        if let Reads::Same(s) = &reads {
            check_sels(self.model, &self.name, s)?;
        }
        let (lower, upper) = row_bounds(&self.name, &self.index, &self.bounds)?;
        let (blocks, rows) = self.index.split(self.block_dims);
        self.model.families.push(Entry {
            name: self.name.clone(),
            class: self.class,
            blocks,
            reads,
            members: vec![Member {
                name: self.name,
                index: self.index,
                rows,
                lower,
                upper,
            }],
            block: self.block,
        });
        Ok(())
    }
}

/// The bounds of every row of `index`, checked.
fn row_bounds(
    name: &str,
    index: &IndexSet,
    bounds: &RowBounds,
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let m = index.len();
    let (mut lower, mut upper) = (Vec::with_capacity(m), Vec::with_capacity(m));
    for r in 0..m {
        let (lo, hi) = match bounds {
            RowBounds::Uniform(lo, hi) => (*lo, *hi),
            RowBounds::PerRow(f) => f(&index.tuple(r)),
        };
        if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(ModelError::InvalidBounds {
                what: format!("row {}", crate::index::labelled(name, &index.label(r))),
                lower: lo,
                upper: hi,
            });
        }
        lower.push(lo);
        upper.push(hi);
    }
    Ok((lower, upper))
}

/// Declares a group of constraint families computed by one block per tuple of the group's
/// index set: the block writes the rows of its members one after the other (the first
/// member's rows, then the second's...), so that work they share (the arm's kinematics at one
/// time step) is done once. Each member is a family of its own in every report. Finish with
/// [`GroupBuilder::add`].
pub struct GroupBuilder<'m> {
    model: &'m mut Model,
    name: String,
    blocks: IndexSet,
    reads: Option<Reads>,
    class: Class,
    members: Vec<(String, IndexSet, RowBounds)>,
    block: Arc<dyn ErasedBlock>,
}

impl GroupBuilder<'_> {
    /// A member family `name` with rows `rows` in every block and the same bounds for all.
    pub fn member(mut self, name: &str, rows: IndexSet, lower: f64, upper: f64) -> Self {
        self.members
            .push((name.to_string(), rows, RowBounds::Uniform(lower, upper)));
        self
    }
    /// A member family whose bounds come from each row's full index tuple (the group's index
    /// values, then the member's).
    pub fn member_with(
        mut self,
        name: &str,
        rows: IndexSet,
        f: impl Fn(&[usize]) -> (f64, f64) + 'static,
    ) -> Self {
        self.members
            .push((name.to_string(), rows, RowBounds::PerRow(Box::new(f))));
        self
    }
    reads_and_class!("group (every member)");

    /// Validates and adds the group and its members.
    pub fn add(self) -> Result<(), ModelError> {
        self.model.claim("constraint group", &self.name)?;
        self.blocks.validate()?;
        let reads = self.reads.unwrap_or(Reads::Same(Vec::new()));
        if let Reads::Same(s) = &reads {
            check_sels(self.model, &self.name, s)?;
        }
        let mut members: Vec<Member> = Vec::new();
        for (name, rows, bounds) in self.members {
            let name = self.model.full(&name);
            if name != self.name {
                self.model.claim("constraint family", &name)?;
            }
            if members.iter().any(|m| m.name == name) {
                return Err(ModelError::DuplicateName {
                    kind: "constraint family",
                    name,
                });
            }
            rows.validate()?;
            let index = self.blocks.clone().product(&rows);
            let (lower, upper) = row_bounds(&name, &index, &bounds)?;
            members.push(Member {
                name,
                index,
                rows,
                lower,
                upper,
            });
        }
        self.model.families.push(Entry {
            name: self.name,
            class: self.class,
            blocks: self.blocks,
            reads,
            members,
            block: self.block,
        });
        Ok(())
    }
}
