//! The full QP over x = [v̇; ρ] written as a clarabel conic problem:
//! ½xᵀPx + qᵀx, A x + s = b with s in {0}^n_eq × R₊^(bounds).
//! Rows: centroidal dynamics (zero cone), then −x ≤ −x_min for every variable,
//! x ≤ x_max for v̇ and (when present) for ρ, then G ρ ≤ h. Used by the dense and
//! reused paths.

use clarabel::solver::SupportedConeT;

use super::csc_pattern::CscPattern;
use super::qp::WbcQp;

/// The dimensions that fix the sparsity pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct FullShape {
    pub nv: usize,
    pub nrho: usize,
    pub n_eq: usize,
    pub has_rho_max: bool,
    pub n_ineq: usize,
}

impl FullShape {
    pub fn of(qp: &WbcQp) -> Self {
        Self {
            nv: qp.nv(),
            nrho: qp.nrho(),
            n_eq: qp.n_eq(),
            has_rho_max: qp.has_rho_max(),
            n_ineq: qp.n_ineq(),
        }
    }
    fn n(&self) -> usize {
        self.nv + self.nrho
    }
    fn n_upper(&self) -> usize {
        if self.has_rho_max {
            self.n()
        } else {
            self.nv
        }
    }
    /// Rows before G ρ ≤ h.
    fn m_bounds(&self) -> usize {
        self.n_eq + self.n() + self.n_upper()
    }
    fn m(&self) -> usize {
        self.m_bounds() + self.n_ineq
    }
}

pub(crate) struct FullProblem {
    pub shape: FullShape,
    pub p_pattern: CscPattern,
    pub a_pattern: CscPattern,
    pub p_val: Vec<f64>,
    pub a_val: Vec<f64>,
    pub q: Vec<f64>,
    pub b: Vec<f64>,
    pub cones: Vec<SupportedConeT<f64>>,
}

impl FullProblem {
    /// P holds the upper triangles of the v̇ and ρ diagonal blocks, which is all of H that
    /// can be nonzero (and what a CSC matrix built from the dense H keeps).
    pub fn new(shape: FullShape) -> Self {
        let (nv, n, n_eq) = (shape.nv, shape.n(), shape.n_eq);
        let p_pattern = CscPattern::from_fn(n, n, |r, c| r <= c && (r < nv) == (c < nv));
        let n_upper = shape.n_upper();
        let a_pattern = CscPattern::from_fn(shape.m(), n, |r, c| {
            if r < n_eq {
                true
            } else if r < n_eq + n {
                r - n_eq == c
            } else if r < shape.m_bounds() {
                r - n_eq - n == c && c < n_upper
            } else {
                c >= nv
            }
        });
        let cones = vec![
            SupportedConeT::ZeroConeT(n_eq),
            SupportedConeT::NonnegativeConeT(n + n_upper + shape.n_ineq),
        ];
        Self {
            shape,
            p_val: vec![0.0; p_pattern.nnz()],
            a_val: vec![0.0; a_pattern.nnz()],
            q: vec![0.0; n],
            b: vec![0.0; shape.m()],
            p_pattern,
            a_pattern,
            cones,
        }
    }

    /// Writes this tick's values; allocation free.
    pub fn fill(&mut self, qp: &WbcQp) {
        let (n_eq, n, nv) = (self.shape.n_eq, self.shape.n(), self.shape.nv);
        let m_bounds = self.shape.m_bounds();
        self.p_pattern
            .fill(&mut self.p_val, |r, c| qp.hessian_entry(r, c));
        self.a_pattern.fill(&mut self.a_val, |r, c| {
            if r < n_eq {
                qp.eq_entry(r, c)
            } else if r < n_eq + n {
                -1.0
            } else if r < m_bounds {
                1.0
            } else {
                qp.ineq_rho[(r - m_bounds, c - nv)]
            }
        });
        for (i, q) in self.q.iter_mut().enumerate() {
            *q = qp.gradient_entry(i);
        }
        self.b[..n_eq].copy_from_slice(qp.eq_rhs.as_slice());
        for i in 0..n {
            self.b[n_eq + i] = -qp.lower_bound(i);
        }
        for i in 0..self.shape.n_upper() {
            self.b[n_eq + n + i] = qp.upper_bound(i);
        }
        self.b[m_bounds..].copy_from_slice(qp.ineq_rhs.as_slice());
    }
}
