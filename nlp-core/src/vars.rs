//! Variable groups and selections of variables.

use std::ops::Range;

/// A handle to a group of variables, returned by [`crate::Model::variables`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Vars {
    pub(crate) group: usize,
    pub(crate) offset: usize,
    pub(crate) len: usize,
}

impl Vars {
    /// Number of variables in the group.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether the group is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The whole group.
    pub fn all(&self) -> Sel {
        Sel {
            start: self.offset,
            len: self.len,
            bad: None,
        }
    }
    /// Element `i` of the group.
    pub fn at(&self, i: usize) -> Sel {
        self.range(i..i + 1)
    }
    /// Elements `r` of the group.
    pub fn range(&self, r: Range<usize>) -> Sel {
        if r.end > self.len || r.start > r.end {
            return Sel {
                start: self.offset,
                len: 0,
                bad: Some((r.end.max(r.start), self.len)),
            };
        }
        Sel {
            start: self.offset + r.start,
            len: r.end - r.start,
            bad: None,
        }
    }
    /// Index of element `i` in the model's full variable vector.
    pub fn index(&self, i: usize) -> usize {
        self.offset + i
    }
}

/// A contiguous selection of variables that a block reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sel {
    pub(crate) start: usize,
    pub(crate) len: usize,
    /// (index asked for, length of the group) when the selection was out of range.
    pub(crate) bad: Option<(usize, usize)>,
}

impl From<Vars> for Sel {
    fn from(v: Vars) -> Sel {
        v.all()
    }
}

impl Sel {
    /// Number of variables selected.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether nothing is selected.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}

/// Declared data of one variable group.
#[derive(Clone, Debug)]
pub(crate) struct VarGroup {
    pub name: String,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub start: Vec<f64>,
    /// `Some(value)` for a fixed variable.
    pub fixed: Vec<Option<f64>>,
}
