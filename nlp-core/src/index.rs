//! Index sets: ranges, named members and their products, as in AMPL's `{i in 0..NT, k in SPHERES}`.

use crate::ModelError;
use std::fmt::Write;
use std::ops::{Range, RangeInclusive};

/// One dimension of an index set: a name and its members.
#[derive(Clone, Debug, PartialEq)]
pub struct Dim {
    name: String,
    start: usize,
    len: usize,
    labels: Option<Vec<String>>,
}

impl Dim {
    /// The dimension's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of members.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether it has no member.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The value of member `pos` (for a range `a..b`, `a + pos`; for named members, `pos`).
    pub fn value(&self, pos: usize) -> usize {
        self.start + pos
    }
    fn write_member(&self, pos: usize, s: &mut String) {
        match &self.labels {
            Some(l) => s.push_str(&l[pos]),
            None => {
                let _ = write!(s, "{}", self.start + pos);
            }
        }
    }
}

/// A range of indices for [`IndexSet::range`]: `a..b` or `a..=b`.
pub trait IndexRange {
    /// First value and number of members.
    fn bounds(self) -> (usize, usize);
}
impl IndexRange for Range<usize> {
    fn bounds(self) -> (usize, usize) {
        (self.start, self.end.saturating_sub(self.start))
    }
}
impl IndexRange for RangeInclusive<usize> {
    fn bounds(self) -> (usize, usize) {
        let (a, b) = self.into_inner();
        (a, if b >= a { b - a + 1 } else { 0 })
    }
}

/// A product of dimensions. The empty product has one member, the empty tuple: that is the index
/// set of a scalar constraint or of a single objective term.
///
/// ```
/// use nlp_core::IndexSet;
/// let set = IndexSet::range("i", 0..=2).times_named("k", &["wrist", "palm"]);
/// assert_eq!(set.len(), 6);
/// assert_eq!(set.tuple(3), vec![1, 1]);
/// assert_eq!(set.label(3), "i=1,k=palm");
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IndexSet {
    dims: Vec<Dim>,
    error: Option<String>,
}

impl IndexSet {
    /// The set with the single empty tuple.
    pub fn scalar() -> Self {
        Self::default()
    }
    /// A one-dimensional set over a range.
    pub fn range(name: &str, r: impl IndexRange) -> Self {
        Self::scalar().times(name, r)
    }
    /// A one-dimensional set over named members (their values are positions 0, 1, ...).
    pub fn named(name: &str, members: &[&str]) -> Self {
        Self::scalar().times_named(name, members)
    }
    /// This set times a range.
    pub fn times(mut self, name: &str, r: impl IndexRange) -> Self {
        let (start, len) = r.bounds();
        self.push(Dim {
            name: name.to_string(),
            start,
            len,
            labels: None,
        });
        self
    }
    /// This set times named members.
    pub fn times_named(mut self, name: &str, members: &[&str]) -> Self {
        self.push(Dim {
            name: name.to_string(),
            start: 0,
            len: members.len(),
            labels: Some(members.iter().map(|s| s.to_string()).collect()),
        });
        self
    }
    fn push(&mut self, d: Dim) {
        if d.name.is_empty() || self.dims.iter().any(|x| x.name == d.name) {
            self.error.get_or_insert(format!(
                "dimension name `{}` is empty or used twice",
                d.name
            ));
        }
        self.dims.push(d);
    }
    /// Any error made while building the set.
    pub(crate) fn validate(&self) -> Result<(), ModelError> {
        match &self.error {
            Some(m) => Err(ModelError::IndexSet { message: m.clone() }),
            None => Ok(()),
        }
    }
    /// The dimensions.
    pub fn dims(&self) -> &[Dim] {
        &self.dims
    }
    /// Number of tuples.
    pub fn len(&self) -> usize {
        self.dims.iter().map(|d| d.len).product()
    }
    /// Whether the set has no tuple.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Positions (not values) of tuple `flat`, last dimension fastest.
    fn positions(&self, mut flat: usize) -> Vec<usize> {
        let mut pos = vec![0; self.dims.len()];
        for (p, d) in pos.iter_mut().zip(&self.dims).rev() {
            *p = flat % d.len.max(1);
            flat /= d.len.max(1);
        }
        pos
    }
    /// The values of tuple number `flat` (last dimension fastest).
    pub fn tuple(&self, flat: usize) -> Vec<usize> {
        self.positions(flat)
            .into_iter()
            .zip(&self.dims)
            .map(|(p, d)| d.value(p))
            .collect()
    }
    /// `name=member,...` for tuple number `flat`; empty for the scalar set.
    pub fn label(&self, flat: usize) -> String {
        let mut s = String::new();
        for (i, (p, d)) in self.positions(flat).into_iter().zip(&self.dims).enumerate() {
            if i > 0 {
                s.push(',');
            }
            s.push_str(&d.name);
            s.push('=');
            d.write_member(p, &mut s);
        }
        s
    }
    /// This set times every dimension of `other` (a name used in both is an error).
    pub fn product(mut self, other: &IndexSet) -> Self {
        if let Some(e) = &other.error {
            self.error.get_or_insert(e.clone());
        }
        for d in &other.dims {
            self.push(d.clone());
        }
        self
    }
    /// Splits after the first `k` dimensions.
    pub(crate) fn split(&self, k: usize) -> (IndexSet, IndexSet) {
        let (a, b) = self.dims.split_at(k.min(self.dims.len()));
        (
            IndexSet {
                dims: a.to_vec(),
                error: None,
            },
            IndexSet {
                dims: b.to_vec(),
                error: None,
            },
        )
    }
}

/// `name[label]`, or `name` for a scalar label.
pub(crate) fn labelled(name: &str, label: &str) -> String {
    if label.is_empty() {
        name.to_string()
    } else {
        format!("{name}[{label}]")
    }
}
