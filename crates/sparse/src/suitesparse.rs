//! SuiteSparse LDL + AMD behind [`Factor`]: the only unsafe code of this
//! crate, each call into C on arrays this module owns and sized as the C
//! functions document.

use std::os::raw::c_int;
use std::ptr;

use crate::pattern::Pattern;
use crate::{Factor, FactorError, Inertia};

const NAME: &str = "suitesparse-ldl";

/// Debian's SuiteSparse LDL over one pattern, ordered by SuiteSparse AMD.
#[derive(Debug, Clone)]
pub struct SuiteSparseLdl {
    perm: Vec<usize>,
    source: Vec<usize>,
    cp: Vec<c_int>,
    ci: Vec<c_int>,
    cx: Vec<f64>,
    lp: Vec<c_int>,
    parent: Vec<c_int>,
    lnz: Vec<c_int>,
    li: Vec<c_int>,
    lx: Vec<f64>,
    d: Vec<f64>,
    y: Vec<f64>,
    pattern: Vec<c_int>,
    flag: Vec<c_int>,
}

fn index(i: usize, what: &str) -> Result<c_int, FactorError> {
    c_int::try_from(i)
        .map_err(|_| FactorError::TooLarge(NAME, format!("{what} {i} exceeds the C int range")))
}

impl SuiteSparseLdl {
    /// Orders `pattern` by SuiteSparse AMD and analyses it by `ldl_symbolic`.
    pub fn new(pattern: &Pattern) -> Result<SuiteSparseLdl, FactorError> {
        let n = pattern.n();
        let ni = index(n, "order")?;
        index(pattern.nonzeros(), "non-zero count")?;
        let ap: Vec<c_int> = pattern.col_start().iter().map(|&v| v as c_int).collect();
        let ai: Vec<c_int> = pattern.rows().iter().map(|&v| v as c_int).collect();
        let mut p = vec![0 as c_int; n];
        let mut control = [0.0; suitesparse_sys::AMD_CONTROL];
        let mut info = [0.0; suitesparse_sys::AMD_INFO];
        let status = if n == 0 {
            suitesparse_sys::AMD_OK
        } else {
            // SAFETY: ap has n + 1 entries, ai has ap[n] entries (a valid
            // compressed-column pattern with sorted rows), p has n entries;
            // control and info have the sizes amd.h asks for.
            unsafe {
                suitesparse_sys::amd_defaults(control.as_mut_ptr());
                suitesparse_sys::amd_order(
                    ni,
                    ap.as_ptr(),
                    ai.as_ptr(),
                    p.as_mut_ptr(),
                    control.as_mut_ptr(),
                    info.as_mut_ptr(),
                )
            }
        };
        if status != suitesparse_sys::AMD_OK && status != suitesparse_sys::AMD_OK_BUT_JUMBLED {
            return Err(FactorError::TooLarge(
                NAME,
                format!("amd_order returned {status}"),
            ));
        }
        let c = pattern.permuted(p.iter().map(|&v| v as usize).collect());
        let mut cp: Vec<c_int> = c.col_start.iter().map(|&v| v as c_int).collect();
        let mut ci: Vec<c_int> = c.rows.iter().map(|&v| v as c_int).collect();
        let mut lp = vec![0 as c_int; n + 1];
        let mut parent = vec![0 as c_int; n];
        let mut lnz = vec![0 as c_int; n];
        let mut flag = vec![0 as c_int; n];
        // SAFETY: cp/ci are the permuted upper triangle (n + 1 and cp[n]
        // entries); lp has n + 1 entries, parent, lnz and flag n each; null
        // P and Pinv mean "no permutation", which ldl.h allows.
        unsafe {
            suitesparse_sys::ldl_symbolic(
                ni,
                cp.as_mut_ptr(),
                ci.as_mut_ptr(),
                lp.as_mut_ptr(),
                parent.as_mut_ptr(),
                lnz.as_mut_ptr(),
                flag.as_mut_ptr(),
                ptr::null_mut(),
                ptr::null_mut(),
            );
        }
        let nnz = lp[n] as usize;
        Ok(SuiteSparseLdl {
            perm: c.perm,
            source: c.source,
            cx: vec![0.0; ci.len()],
            cp,
            ci,
            lp,
            parent,
            lnz,
            li: vec![0; nnz],
            lx: vec![0.0; nnz],
            d: vec![0.0; n],
            y: vec![0.0; n],
            pattern: vec![0; n],
            flag,
        })
    }
}

impl Factor for SuiteSparseLdl {
    fn name(&self) -> &'static str {
        NAME
    }

    fn factor(&mut self, values: &[f64]) -> Result<Inertia, FactorError> {
        let n = self.d.len();
        for (q, &p) in self.source.iter().enumerate() {
            self.cx[q] = values[p];
        }
        // SAFETY: every array has the length ldl_numeric documents for the
        // pattern analysed by ldl_symbolic in `new` (lp/parent/lnz from it,
        // li/lx of lp[n] entries, d/y/pattern/flag of n); null P and Pinv.
        let done = unsafe {
            suitesparse_sys::ldl_numeric(
                n as c_int,
                self.cp.as_mut_ptr(),
                self.ci.as_mut_ptr(),
                self.cx.as_mut_ptr(),
                self.lp.as_mut_ptr(),
                self.parent.as_mut_ptr(),
                self.lnz.as_mut_ptr(),
                self.li.as_mut_ptr(),
                self.lx.as_mut_ptr(),
                self.d.as_mut_ptr(),
                self.y.as_mut_ptr(),
                self.pattern.as_mut_ptr(),
                self.flag.as_mut_ptr(),
                ptr::null_mut(),
                ptr::null_mut(),
            )
        };
        if done != n as c_int {
            return Err(FactorError::Singular(done.max(0) as usize));
        }
        let mut inertia = Inertia::default();
        for (k, &dk) in self.d.iter().enumerate() {
            if !dk.is_finite() {
                return Err(FactorError::Singular(k));
            }
            if dk > 0.0 {
                inertia.positive += 1;
            } else {
                inertia.negative += 1;
            }
        }
        Ok(inertia)
    }

    fn solve(&self, rhs: &mut [f64]) {
        let n = self.d.len();
        let mut x: Vec<f64> = self.perm.iter().map(|&i| rhs[i]).collect();
        let (lp, li, lx, d) = (
            self.lp.as_ptr() as *mut c_int,
            self.li.as_ptr() as *mut c_int,
            self.lx.as_ptr() as *mut f64,
            self.d.as_ptr() as *mut f64,
        );
        // SAFETY: x has n entries; lp/li/lx/d are this factorisation's
        // arrays with the lengths ldl.h documents. The solve routines take
        // non-const pointers but only read L and D (ldl.c writes nothing but
        // X), so handing out pointers derived from shared slices is sound.
        unsafe {
            suitesparse_sys::ldl_lsolve(n as c_int, x.as_mut_ptr(), lp, li, lx);
            suitesparse_sys::ldl_dsolve(n as c_int, x.as_mut_ptr(), d);
            suitesparse_sys::ldl_ltsolve(n as c_int, x.as_mut_ptr(), lp, li, lx);
        }
        for (k, &i) in self.perm.iter().enumerate() {
            rhs[i] = x[k];
        }
    }

    fn factor_nonzeros(&self) -> usize {
        self.lp[self.d.len()] as usize
    }
}
