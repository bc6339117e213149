//! C ABI bridge from slung (C++) to the Clarabel interior-point solver.
//!
//! Solves   minimize 1/2 x'Px + q'x   s.t.  A x + s = b,  s in K
//! where K is a product of cones listed in order (zero, nonnegative, second-order).
//! P is given as the upper triangle in CSC form, A in CSC form (0-based indices).
//! The C++ side (src/team/convex.cpp) owns all memory; nothing here allocates memory the
//! caller must free.
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use std::os::raw::c_int;
use std::sync::atomic::{AtomicI32, Ordering};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Cone kinds, matching `slung::team::ConeKind` in include/slung/team/convex.hpp.
pub const SLUNG_CONE_ZERO: u32 = 0;
pub const SLUNG_CONE_NONNEG: u32 = 1;
pub const SLUNG_CONE_SOC: u32 = 2;

#[repr(C)]
pub struct SlungClarabelSettings {
    pub max_iter: u32,
    pub time_limit: f64, // [s], <= 0 means unlimited
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    pub tol_feas: f64,
    pub tol_infeas_abs: f64,
    pub tol_infeas_rel: f64,
    pub verbose: c_int,
    pub equilibrate: c_int,
    pub presolve: c_int,
    pub refine_max_iter: u32, // iterative refinement steps per KKT solve (Clarabel default 10)
    pub refine_reltol: f64,   // its relative stopping tolerance (default 1e-13)
    /// Null, or a flag that another thread may set (non-zero) to stop the solve at its next
    /// iteration (status 11, callback terminated).
    pub cancel: *const AtomicI32,
}

#[repr(C)]
pub struct SlungClarabelInfo {
    /// 0 unsolved, 1 solved, 2 primal infeasible, 3 dual infeasible, 4 almost solved,
    /// 5 almost primal infeasible, 6 almost dual infeasible, 7 max iterations, 8 max time,
    /// 9 numerical error, 10 insufficient progress, 11 callback terminated.
    pub status: u32,
    pub iterations: u32,
    pub obj_val: f64,
    pub solve_time: f64, // [s]
    pub r_prim: f64,
    pub r_dual: f64,
}

fn status_code(s: SolverStatus) -> u32 {
    match s {
        SolverStatus::Unsolved => 0,
        SolverStatus::Solved => 1,
        SolverStatus::PrimalInfeasible => 2,
        SolverStatus::DualInfeasible => 3,
        SolverStatus::AlmostSolved => 4,
        SolverStatus::AlmostPrimalInfeasible => 5,
        SolverStatus::AlmostDualInfeasible => 6,
        SolverStatus::MaxIterations => 7,
        SolverStatus::MaxTime => 8,
        SolverStatus::NumericalError => 9,
        SolverStatus::InsufficientProgress => 10,
        SolverStatus::CallbackTerminated => 11,
    }
}

unsafe fn slice<'a, T>(p: *const T, len: usize) -> &'a [T] {
    if len == 0 || p.is_null() {
        &[]
    } else {
        std::slice::from_raw_parts(p, len)
    }
}

unsafe fn csc(
    m: usize,
    n: usize,
    colptr: *const usize,
    rowval: *const usize,
    nzval: *const f64,
) -> Result<CscMatrix<f64>, c_int> {
    if colptr.is_null() {
        return Err(-2);
    }
    let cp = slice(colptr, n + 1).to_vec();
    let nnz = cp[n];
    if cp[0] != 0 || cp.windows(2).any(|w| w[0] > w[1]) {
        return Err(-3);
    }
    let rv = slice(rowval, nnz).to_vec();
    if rv.iter().any(|&r| r >= m) {
        return Err(-4);
    }
    let nz = slice(nzval, nnz).to_vec();
    Ok(CscMatrix::new(m, n, cp, rv, nz))
}

/// Returns 0 when the solver ran (see `info.status`), a negative code on malformed input:
/// -1 panic inside the solver, -2 null pointer, -3 bad column pointers, -4 row index out of
/// range, -5 bad cone description, -6 Clarabel rejected the data or settings.
///
/// # Safety
/// All pointers must reference arrays of the documented lengths: colptr n+1 (P: n+1 too),
/// rowval/nzval colptr[n], q n, b m, cone_types/cone_dims n_cones, x n, z and s m.
#[no_mangle]
pub unsafe extern "C" fn slung_clarabel_solve(
    n: usize,
    m: usize,
    p_colptr: *const usize,
    p_rowval: *const usize,
    p_nzval: *const f64,
    q: *const f64,
    a_colptr: *const usize,
    a_rowval: *const usize,
    a_nzval: *const f64,
    b: *const f64,
    n_cones: usize,
    cone_types: *const u32,
    cone_dims: *const usize,
    settings: *const SlungClarabelSettings,
    x_out: *mut f64,
    z_out: *mut f64,
    s_out: *mut f64,
    info_out: *mut SlungClarabelInfo,
) -> c_int {
    let r = catch_unwind(AssertUnwindSafe(|| -> c_int {
        if settings.is_null() || info_out.is_null() {
            return -2;
        }
        let st = &*settings;
        let pm = match csc(n, n, p_colptr, p_rowval, p_nzval) {
            Ok(p) => p,
            Err(e) => return e,
        };
        let am = match csc(m, n, a_colptr, a_rowval, a_nzval) {
            Ok(a) => a,
            Err(e) => return e,
        };
        let qv = slice(q, n).to_vec();
        let bv = slice(b, m).to_vec();
        if qv.len() != n || bv.len() != m {
            return -2;
        }
        let types = slice(cone_types, n_cones);
        let dims = slice(cone_dims, n_cones);
        let mut cones: Vec<SupportedConeT<f64>> = Vec::with_capacity(n_cones);
        let mut total = 0usize;
        for (&t, &d) in types.iter().zip(dims.iter()) {
            total += d;
            cones.push(match t {
                SLUNG_CONE_ZERO => SupportedConeT::ZeroConeT(d),
                SLUNG_CONE_NONNEG => SupportedConeT::NonnegativeConeT(d),
                SLUNG_CONE_SOC => SupportedConeT::SecondOrderConeT(d),
                _ => return -5,
            });
        }
        if total != m {
            return -5;
        }
        let mut s = DefaultSettings::<f64>::default();
        s.max_iter = st.max_iter;
        s.time_limit = if st.time_limit > 0.0 { st.time_limit } else { f64::INFINITY };
        s.tol_gap_abs = st.tol_gap_abs;
        s.tol_gap_rel = st.tol_gap_rel;
        s.tol_feas = st.tol_feas;
        s.tol_infeas_abs = st.tol_infeas_abs;
        s.tol_infeas_rel = st.tol_infeas_rel;
        s.verbose = st.verbose != 0;
        s.equilibrate_enable = st.equilibrate != 0;
        s.presolve_enable = st.presolve != 0;
        s.iterative_refinement_max_iter = st.refine_max_iter;
        s.iterative_refinement_reltol = st.refine_reltol;
        let mut solver = match DefaultSolver::new(&pm, &qv, &am, &bv, &cones, s) {
            Ok(sv) => sv,
            Err(_) => return -6,
        };
        if !st.cancel.is_null() {
            let flag = st.cancel as usize; // a raw pointer is not Send: its address is
            solver.set_termination_callback(move |_info: &DefaultInfo<f64>| {
                unsafe { (*(flag as *const AtomicI32)).load(Ordering::Relaxed) != 0 }
            });
        }
        solver.solve();
        let sol = &solver.solution;
        if !x_out.is_null() {
            std::slice::from_raw_parts_mut(x_out, n).copy_from_slice(&sol.x);
        }
        if !z_out.is_null() {
            std::slice::from_raw_parts_mut(z_out, m).copy_from_slice(&sol.z);
        }
        if !s_out.is_null() {
            std::slice::from_raw_parts_mut(s_out, m).copy_from_slice(&sol.s);
        }
        let info = &mut *info_out;
        info.status = status_code(sol.status);
        info.iterations = sol.iterations;
        info.obj_val = sol.obj_val;
        info.solve_time = sol.solve_time;
        info.r_prim = sol.r_prim;
        info.r_dual = sol.r_dual;
        0
    }));
    r.unwrap_or(-1)
}

/// Version string of the bridge (static, NUL-terminated).
#[no_mangle]
pub extern "C" fn slung_clarabel_version() -> *const std::os::raw::c_char {
    concat!("slung_clarabel ", env!("CARGO_PKG_VERSION"), " (clarabel 0.11)\0").as_ptr()
        as *const std::os::raw::c_char
}
