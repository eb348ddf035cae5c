//! Hand-written declarations of Ipopt's C interface (`/usr/include/coin/IpStdCInterface.h`,
//! Ipopt 3.11, about ten functions), and [`Handle`], which owns an `IpoptProblem`.

use std::ffi::{c_char, c_int, c_void, CString};

use super::OptionValue;
use crate::SolverError;

pub(super) type Index = c_int;
pub(super) type Number = f64;
pub(super) type Bool = c_int;
pub(super) type UserDataPtr = *mut c_void;

pub(super) const TRUE: Bool = 1;
pub(super) const FALSE: Bool = 0;

/// Opaque `struct IpoptProblemInfo`.
#[repr(C)]
pub(super) struct IpoptProblemInfo {
    _private: [u8; 0],
}
pub(super) type IpoptProblem = *mut IpoptProblemInfo;

pub(super) type EvalF = extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub(super) type EvalGradF =
    extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub(super) type EvalG =
    extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, UserDataPtr) -> Bool;
pub(super) type EvalJacG = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub(super) type EvalH = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub(super) type IntermediateCb = extern "C" fn(
    Index,
    Index,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Index,
    UserDataPtr,
) -> Bool;

extern "C" {
    pub(super) fn CreateIpoptProblem(
        n: Index,
        x_l: *mut Number,
        x_u: *mut Number,
        m: Index,
        g_l: *mut Number,
        g_u: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: EvalF,
        eval_g: EvalG,
        eval_grad_f: EvalGradF,
        eval_jac_g: EvalJacG,
        eval_h: EvalH,
    ) -> IpoptProblem;
    pub(super) fn FreeIpoptProblem(problem: IpoptProblem);
    pub(super) fn AddIpoptStrOption(
        problem: IpoptProblem,
        keyword: *mut c_char,
        val: *mut c_char,
    ) -> Bool;
    pub(super) fn AddIpoptNumOption(
        problem: IpoptProblem,
        keyword: *mut c_char,
        val: Number,
    ) -> Bool;
    pub(super) fn AddIpoptIntOption(
        problem: IpoptProblem,
        keyword: *mut c_char,
        val: c_int,
    ) -> Bool;
    pub(super) fn SetIntermediateCallback(
        problem: IpoptProblem,
        cb: Option<IntermediateCb>,
    ) -> Bool;
    pub(super) fn IpoptSolve(
        problem: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_l: *mut Number,
        mult_x_u: *mut Number,
        user_data: UserDataPtr,
    ) -> c_int;
}

/// Frees the Ipopt problem on every path out of `solve`.
pub(super) struct Handle(pub(super) IpoptProblem);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from CreateIpoptProblem, is non-null and is freed once.
        unsafe { FreeIpoptProblem(self.0) }
    }
}

impl Handle {
    /// Sets one option; an error names it when Ipopt rejects it.
    pub(super) fn set(
        &self,
        solver: &str,
        name: &str,
        value: &OptionValue,
    ) -> Result<(), SolverError> {
        let invalid = |hint: &str| SolverError::InvalidOption {
            solver: solver.to_string(),
            name: name.to_string(),
            value: value.to_string(),
            hint: Some(hint.to_string()),
        };
        let key = CString::new(name).map_err(|_| invalid("the name holds a NUL byte"))?;
        let ok = match value {
            OptionValue::Str(v) => {
                let val = CString::new(v.as_str()).map_err(|_| invalid("the value holds a NUL"))?;
                // SAFETY: valid problem; both strings are NUL-terminated and outlive the call,
                // which copies them (the C API takes `char*` but does not write).
                unsafe {
                    AddIpoptStrOption(self.0, key.as_ptr().cast_mut(), val.as_ptr().cast_mut())
                }
            }
            // SAFETY: valid problem and NUL-terminated key, copied by the call.
            OptionValue::Int(v) => unsafe {
                AddIpoptIntOption(self.0, key.as_ptr().cast_mut(), *v)
            },
            // SAFETY: valid problem and NUL-terminated key, copied by the call.
            OptionValue::Num(v) => unsafe {
                AddIpoptNumOption(self.0, key.as_ptr().cast_mut(), *v)
            },
        };
        if ok == FALSE {
            return Err(invalid(
                "Ipopt does not know it, or it has another type (string, integer or number), \
                 or the value is out of its range",
            ));
        }
        Ok(())
    }
}
