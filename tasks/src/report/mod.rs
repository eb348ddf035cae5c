//! What a person reads of a plan beside its table: the human-likeness summary
//! ([`humanlike`]), the SVG plots ([`plots`]) and the interactive 3D view ([`view`]), drawn from
//! the plan file and the verifier's reading of it.

pub mod humanlike;
pub mod plots;
pub mod view;
