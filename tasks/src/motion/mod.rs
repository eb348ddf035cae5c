//! The robot in motion: how a problem's variables become postures of one arm-hand and its
//! spheres ([`kin`]), and the movement's profile in time between a start, a bounce and a final
//! posture ([`trajectory`]). Used by every later stage; uses none.

pub mod kin;
pub mod trajectory;
