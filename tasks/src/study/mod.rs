//! What runs the planner many times and compares: every solver on one model ([`compare`]),
//! regression of optimum values against golden files ([`regress`]), and the derivatives of
//! every term and family against finite differences ([`check_terms`]), and the robustness
//! benchmark on variants of the shipped scenarios ([`robustness`], issue 24).

pub mod check_terms;
pub mod compare;
pub mod regress;
pub mod robustness;
