//! Hand-written declarations of NLopt's C interface (`/usr/include/nlopt.h`, NLopt 2.7), and
//! [`Handle`], which owns an `nlopt_opt`.

use std::ffi::{c_char, c_double, c_int, c_uint, c_void, CStr};

use super::map_status;
use crate::SolverError;

/// Opaque `struct nlopt_opt_s`.
#[repr(C)]
pub(super) struct NloptOptS {
    _private: [u8; 0],
}
pub(super) type NloptOpt = *mut NloptOptS;
pub(super) type NloptResult = c_int;

pub(super) type NloptFunc =
    extern "C" fn(c_uint, *const c_double, *mut c_double, *mut c_void) -> c_double;
pub(super) type NloptMfunc =
    extern "C" fn(c_uint, *mut c_double, c_uint, *const c_double, *mut c_double, *mut c_void);

extern "C" {
    pub(super) fn nlopt_create(algorithm: c_int, n: c_uint) -> NloptOpt;
    pub(super) fn nlopt_destroy(opt: NloptOpt);
    pub(super) fn nlopt_optimize(
        opt: NloptOpt,
        x: *mut c_double,
        opt_f: *mut c_double,
    ) -> NloptResult;
    pub(super) fn nlopt_set_min_objective(
        opt: NloptOpt,
        f: NloptFunc,
        data: *mut c_void,
    ) -> NloptResult;
    pub(super) fn nlopt_set_lower_bounds(opt: NloptOpt, lb: *const c_double) -> NloptResult;
    pub(super) fn nlopt_set_upper_bounds(opt: NloptOpt, ub: *const c_double) -> NloptResult;
    pub(super) fn nlopt_add_inequality_mconstraint(
        opt: NloptOpt,
        m: c_uint,
        fc: NloptMfunc,
        data: *mut c_void,
        tol: *const c_double,
    ) -> NloptResult;
    pub(super) fn nlopt_add_equality_mconstraint(
        opt: NloptOpt,
        m: c_uint,
        h: NloptMfunc,
        data: *mut c_void,
        tol: *const c_double,
    ) -> NloptResult;
    pub(super) fn nlopt_set_xtol_rel(opt: NloptOpt, tol: c_double) -> NloptResult;
    pub(super) fn nlopt_set_xtol_abs1(opt: NloptOpt, tol: c_double) -> NloptResult;
    pub(super) fn nlopt_set_ftol_rel(opt: NloptOpt, tol: c_double) -> NloptResult;
    pub(super) fn nlopt_set_ftol_abs(opt: NloptOpt, tol: c_double) -> NloptResult;
    pub(super) fn nlopt_set_maxeval(opt: NloptOpt, maxeval: c_int) -> NloptResult;
    pub(super) fn nlopt_set_maxtime(opt: NloptOpt, maxtime: c_double) -> NloptResult;
    pub(super) fn nlopt_force_stop(opt: NloptOpt) -> NloptResult;
    pub(super) fn nlopt_get_errmsg(opt: NloptOpt) -> *const c_char;
    pub(super) fn nlopt_algorithm_name(algorithm: c_int) -> *const c_char;
}

/// NLopt's description of an algorithm code (e.g. "Sequential Quadratic Programming (SQP)
/// (local, derivative)").
pub(crate) fn algorithm_name(code: i32) -> String {
    // SAFETY: nlopt_algorithm_name returns a static string (or "UNKNOWN") for any code.
    let ptr = unsafe { nlopt_algorithm_name(code) };
    if ptr.is_null() {
        return String::new();
    }
    // SAFETY: non-null, NUL-terminated static string owned by NLopt.
    unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned()
}

/// Destroys the optimizer on every path out of `solve`.
pub(super) struct Handle(pub(super) NloptOpt);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: the pointer came from nlopt_create, is non-null and is destroyed once.
        unsafe { nlopt_destroy(self.0) }
    }
}

impl Handle {
    /// NLopt's last error message, or empty.
    pub(super) fn errmsg(&self) -> String {
        // SAFETY: valid optimizer; the message is NUL-terminated and owned by it, or null.
        let ptr = unsafe { nlopt_get_errmsg(self.0) };
        if ptr.is_null() {
            String::new()
        } else {
            // SAFETY: non-null NUL-terminated string, copied before the optimizer changes.
            unsafe { CStr::from_ptr(ptr) }
                .to_string_lossy()
                .into_owned()
        }
    }

    /// An error naming `what` when an NLopt setter failed.
    pub(super) fn check(
        &self,
        what: &str,
        value: String,
        code: NloptResult,
    ) -> Result<(), SolverError> {
        if code < 0 {
            let msg = self.errmsg();
            return Err(SolverError::InvalidOption {
                solver: "nlopt".into(),
                name: what.into(),
                value,
                hint: Some(if msg.is_empty() {
                    map_status(code).1.to_string()
                } else {
                    msg
                }),
            });
        }
        Ok(())
    }
}
