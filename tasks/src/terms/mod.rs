//! What a problem is made of, as a user writes it: cost terms in Rust or as expressions
//! ([`costs`], [`expr`]), and the setting of one arm that a term sees ([`setting`]).

pub mod costs;
pub mod expr;
pub mod setting;
