//! Raw declarations of SuiteSparse's LDL (2.2) and AMD (2.4) C functions,
//! `int` index versions, as Debian's libsuitesparse-dev 5.12 ships them in
//! `suitesparse/ldl.h` and `suitesparse/amd.h`. The safe wrapper lives in
//! optcon's `sparse` crate.
#![allow(non_camel_case_types)]

use std::os::raw::{c_double, c_int};

/// Size of AMD's `Control` array.
pub const AMD_CONTROL: usize = 5;
/// Size of AMD's `Info` array.
pub const AMD_INFO: usize = 20;
/// `amd_order` succeeded.
pub const AMD_OK: c_int = 0;
/// `amd_order` succeeded on unsorted columns or duplicates.
pub const AMD_OK_BUT_JUMBLED: c_int = 1;

extern "C" {
    /// AMD ordering of the pattern of `A + Aᵀ` (compressed columns).
    pub fn amd_order(
        n: c_int,
        ap: *const c_int,
        ai: *const c_int,
        p: *mut c_int,
        control: *mut c_double,
        info: *mut c_double,
    ) -> c_int;
    /// Fills `control` with AMD's defaults.
    pub fn amd_defaults(control: *mut c_double);

    /// Elimination tree and column counts of `L` for the upper triangle of `A`
    /// (`p`/`pinv` null: no permutation).
    pub fn ldl_symbolic(
        n: c_int,
        ap: *mut c_int,
        ai: *mut c_int,
        lp: *mut c_int,
        parent: *mut c_int,
        lnz: *mut c_int,
        flag: *mut c_int,
        p: *mut c_int,
        pinv: *mut c_int,
    );
    /// Numeric `A = L D Lᵀ`; returns `n` on success, else the column of a zero pivot.
    pub fn ldl_numeric(
        n: c_int,
        ap: *mut c_int,
        ai: *mut c_int,
        ax: *mut c_double,
        lp: *mut c_int,
        parent: *mut c_int,
        lnz: *mut c_int,
        li: *mut c_int,
        lx: *mut c_double,
        d: *mut c_double,
        y: *mut c_double,
        pattern: *mut c_int,
        flag: *mut c_int,
        p: *mut c_int,
        pinv: *mut c_int,
    ) -> c_int;
    /// Solves `L x = b` in place.
    pub fn ldl_lsolve(
        n: c_int,
        x: *mut c_double,
        lp: *mut c_int,
        li: *mut c_int,
        lx: *mut c_double,
    );
    /// Solves `D x = b` in place.
    pub fn ldl_dsolve(n: c_int, x: *mut c_double, d: *mut c_double);
    /// Solves `Lᵀ x = b` in place.
    pub fn ldl_ltsolve(
        n: c_int,
        x: *mut c_double,
        lp: *mut c_int,
        li: *mut c_int,
        lx: *mut c_double,
    );
}
