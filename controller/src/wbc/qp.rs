//! The assembled whole-body QP of one tick, kept in the structure the solvers exploit:
//!
//! minimise ½ v̇ᵀ H_v v̇ + g_vᵀ v̇ + ½ ρᵀ (D + UᵀU) ρ + g_ρᵀ ρ
//! subject to  E_v v̇ + E_ρ ρ = e          (centroidal dynamics, paper eq. 1)
//!             v̇_min ≤ v̇ ≤ v̇_max,  ρ_min ≤ ρ (≤ ρ_max)
//!             G ρ ≤ h                  (e.g. the ankle torque limits)
//!
//! There is no v̇–ρ cross term because the centroidal dynamics is kept as an equality
//! (see `formulation`). D is diagonal (ρ regularisation) and U has a few rows (the CoP
//! objectives), so the ρ Hessian is diagonal plus low rank.

use nalgebra::{DMatrix, DVector};

use super::error::{check_finite, WbcError};

#[derive(Debug, Clone)]
pub struct WbcQp {
    /// H_v, nv×nv, symmetric positive definite (only the lower triangle is read by the
    /// reduced path, the full matrix by the others).
    pub h_vdot: DMatrix<f64>,
    pub g_vdot: DVector<f64>,
    /// D, the diagonal of the ρ Hessian, strictly positive.
    pub h_rho_diag: DVector<f64>,
    /// U, k×nρ: the ρ Hessian is D + UᵀU. Unused rows are zero.
    pub h_rho_lowrank: DMatrix<f64>,
    pub g_rho: DVector<f64>,
    /// E_v, n_eq×nv.
    pub eq_vdot: DMatrix<f64>,
    /// E_ρ, n_eq×nρ.
    pub eq_rho: DMatrix<f64>,
    pub eq_rhs: DVector<f64>,
    pub vdot_min: DVector<f64>,
    pub vdot_max: DVector<f64>,
    pub rho_min: DVector<f64>,
    /// Either all finite (upper bounds are constraints) or all +∞ (no upper bounds).
    pub rho_max: DVector<f64>,
    /// G, n_ineq×nρ: general inequality rows on ρ alone (none by default).
    pub ineq_rho: DMatrix<f64>,
    /// h, n_ineq: G ρ ≤ h.
    pub ineq_rhs: DVector<f64>,
}

impl WbcQp {
    pub fn zeros(nv: usize, nrho: usize, n_lowrank: usize, n_eq: usize) -> Self {
        Self {
            h_vdot: DMatrix::zeros(nv, nv),
            g_vdot: DVector::zeros(nv),
            h_rho_diag: DVector::zeros(nrho),
            h_rho_lowrank: DMatrix::zeros(n_lowrank, nrho),
            g_rho: DVector::zeros(nrho),
            eq_vdot: DMatrix::zeros(n_eq, nv),
            eq_rho: DMatrix::zeros(n_eq, nrho),
            eq_rhs: DVector::zeros(n_eq),
            vdot_min: DVector::zeros(nv),
            vdot_max: DVector::zeros(nv),
            rho_min: DVector::zeros(nrho),
            rho_max: DVector::from_element(nrho, f64::INFINITY),
            ineq_rho: DMatrix::zeros(0, nrho),
            ineq_rhs: DVector::zeros(0),
        }
    }

    /// The same QP with `n_ineq` rows of G ρ ≤ h, all zero (0 ≤ 1) until written.
    pub fn with_rho_inequalities(mut self, n_ineq: usize) -> Self {
        self.ineq_rho = DMatrix::zeros(n_ineq, self.nrho());
        self.ineq_rhs = DVector::from_element(n_ineq, 1.0);
        self
    }

    pub fn nv(&self) -> usize {
        self.h_vdot.nrows()
    }
    pub fn nrho(&self) -> usize {
        self.h_rho_diag.len()
    }
    pub fn n_eq(&self) -> usize {
        self.eq_rhs.len()
    }
    pub fn n_lowrank(&self) -> usize {
        self.h_rho_lowrank.nrows()
    }
    pub fn n(&self) -> usize {
        self.nv() + self.nrho()
    }
    pub fn n_ineq(&self) -> usize {
        self.ineq_rhs.len()
    }
    pub fn has_rho_max(&self) -> bool {
        self.rho_max.iter().any(|v| v.is_finite())
    }

    /// Entry (r, c) of the full Hessian over x = [v̇; ρ].
    pub fn hessian_entry(&self, r: usize, c: usize) -> f64 {
        let nv = self.nv();
        match (r < nv, c < nv) {
            (true, true) => self.h_vdot[(r, c)],
            (false, false) => {
                let (i, j) = (r - nv, c - nv);
                let u = &self.h_rho_lowrank;
                let mut s = if i == j { self.h_rho_diag[i] } else { 0.0 };
                for k in 0..u.nrows() {
                    s += u[(k, i)] * u[(k, j)];
                }
                s
            }
            _ => 0.0,
        }
    }

    pub fn gradient_entry(&self, i: usize) -> f64 {
        let nv = self.nv();
        if i < nv {
            self.g_vdot[i]
        } else {
            self.g_rho[i - nv]
        }
    }

    pub fn eq_entry(&self, r: usize, c: usize) -> f64 {
        let nv = self.nv();
        if c < nv {
            self.eq_vdot[(r, c)]
        } else {
            self.eq_rho[(r, c - nv)]
        }
    }

    pub fn lower_bound(&self, i: usize) -> f64 {
        let nv = self.nv();
        if i < nv {
            self.vdot_min[i]
        } else {
            self.rho_min[i - nv]
        }
    }

    pub fn upper_bound(&self, i: usize) -> f64 {
        let nv = self.nv();
        if i < nv {
            self.vdot_max[i]
        } else {
            self.rho_max[i - nv]
        }
    }

    /// The objective ½ xᵀHx + gᵀx at x = [v̇; ρ], evaluated from the structured data
    /// without temporaries (it runs every tick).
    pub fn objective(&self, vdot: &DVector<f64>, rho: &DVector<f64>) -> f64 {
        let nv = self.nv();
        let mut f = 0.0;
        for c in 0..nv {
            let col = self.h_vdot.column(c);
            let mut hv_c = 0.0;
            for r in 0..nv {
                hv_c += col[r] * vdot[r];
            }
            f += vdot[c] * (0.5 * hv_c + self.g_vdot[c]);
        }
        for k in 0..self.n_lowrank() {
            let mut u_rho = 0.0;
            for j in 0..self.nrho() {
                u_rho += self.h_rho_lowrank[(k, j)] * rho[j];
            }
            f += 0.5 * u_rho * u_rho;
        }
        for j in 0..self.nrho() {
            f += rho[j] * (0.5 * self.h_rho_diag[j] * rho[j] + self.g_rho[j]);
        }
        f
    }

    /// Checks dimensions, finiteness and bound consistency, so that a bad tick fails
    /// with a named reason before any solver runs.
    pub fn validate(&self) -> Result<(), WbcError> {
        let (nv, nrho, neq) = (self.nv(), self.nrho(), self.n_eq());
        let dims: [(&'static str, usize, usize); 13] = [
            ("h_vdot columns", nv, self.h_vdot.ncols()),
            ("g_vdot", nv, self.g_vdot.len()),
            ("h_rho_lowrank columns", nrho, self.h_rho_lowrank.ncols()),
            ("g_rho", nrho, self.g_rho.len()),
            ("eq_vdot rows", neq, self.eq_vdot.nrows()),
            ("eq_vdot columns", nv, self.eq_vdot.ncols()),
            ("eq_rho rows", neq, self.eq_rho.nrows()),
            ("eq_rho columns", nrho, self.eq_rho.ncols()),
            (
                "vdot bounds",
                2 * nv,
                self.vdot_min.len() + self.vdot_max.len(),
            ),
            ("rho_min", nrho, self.rho_min.len()),
            ("rho_max", nrho, self.rho_max.len()),
            ("ineq_rho rows", self.n_ineq(), self.ineq_rho.nrows()),
            ("ineq_rho columns", nrho, self.ineq_rho.ncols()),
        ];
        for (what, expected, got) in dims {
            if expected != got {
                return Err(WbcError::Dimension {
                    what,
                    expected,
                    got,
                });
            }
        }
        check_finite("h_vdot", self.h_vdot.iter())?;
        check_finite("g_vdot", self.g_vdot.iter())?;
        check_finite("h_rho_diag", self.h_rho_diag.iter())?;
        check_finite("h_rho_lowrank", self.h_rho_lowrank.iter())?;
        check_finite("g_rho", self.g_rho.iter())?;
        check_finite("eq_vdot", self.eq_vdot.iter())?;
        check_finite("eq_rho", self.eq_rho.iter())?;
        check_finite("eq_rhs", self.eq_rhs.iter())?;
        check_finite("vdot_min", self.vdot_min.iter())?;
        check_finite("vdot_max", self.vdot_max.iter())?;
        check_finite("rho_min", self.rho_min.iter())?;
        check_finite("ineq_rho", self.ineq_rho.iter())?;
        check_finite("ineq_rhs", self.ineq_rhs.iter())?;
        if self.rho_max.iter().any(|v| v.is_nan()) {
            return Err(WbcError::NonFiniteInput("rho_max"));
        }
        let finite_max = self.rho_max.iter().filter(|v| v.is_finite()).count();
        if finite_max != 0 && finite_max != nrho {
            return Err(WbcError::InvalidInput(
                "rho_max must be all finite or all +inf",
            ));
        }
        if self.h_rho_diag.iter().any(|&d| d <= 0.0) {
            return Err(WbcError::InvalidInput(
                "rho regularisation (h_rho_diag) must be positive",
            ));
        }
        for i in 0..self.n() {
            let (lo, hi) = (self.lower_bound(i), self.upper_bound(i));
            if lo > hi {
                return Err(WbcError::CrossedBounds {
                    index: i,
                    min: lo,
                    max: hi,
                });
            }
        }
        Ok(())
    }

    /// Builds the structured QP from a dense one (½xᵀHx + gᵀx, Aeq x = beq, lb ≤ x ≤ ub,
    /// x = [v̇ (nv); ρ]), e.g. a recorded tick. H must have no v̇–ρ coupling; its ρ block
    /// is split exactly into D = λ_min·I plus the low-rank rest of its eigendecomposition.
    #[allow(clippy::too_many_arguments)]
    pub fn from_dense(
        h: &DMatrix<f64>,
        g: &DVector<f64>,
        aeq: &DMatrix<f64>,
        beq: &DVector<f64>,
        lb: &DVector<f64>,
        ub: &DVector<f64>,
        nv: usize,
    ) -> Result<Self, WbcError> {
        let n = g.len();
        for (what, got) in [
            ("H rows", h.nrows()),
            ("H columns", h.ncols()),
            ("Aeq columns", aeq.ncols()),
            ("lb", lb.len()),
            ("ub", ub.len()),
        ] {
            if got != n {
                return Err(WbcError::Dimension {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        if aeq.nrows() != beq.len() {
            return Err(WbcError::Dimension {
                what: "beq",
                expected: aeq.nrows(),
                got: beq.len(),
            });
        }
        if nv > n {
            return Err(WbcError::InvalidInput("nv larger than the problem"));
        }
        check_finite("H", h.iter())?;
        let nrho = n - nv;
        let scale = h.amax().max(1.0);
        for r in 0..nv {
            for c in nv..n {
                if h[(r, c)].abs() > 1e-14 * scale || h[(c, r)].abs() > 1e-14 * scale {
                    return Err(WbcError::InvalidInput(
                        "dense H couples vdot and rho; the structured QP needs them apart",
                    ));
                }
            }
        }
        let h_rr = h.view((nv, nv), (nrho, nrho)).into_owned();
        let eig = h_rr.symmetric_eigen();
        let lambda_min = eig.eigenvalues.min();
        if lambda_min.is_nan() || lambda_min <= 0.0 {
            return Err(WbcError::InvalidInput(
                "rho block of H is not positive definite",
            ));
        }
        let lambda_max = eig.eigenvalues.max();
        let keep: Vec<usize> = (0..nrho)
            .filter(|&i| eig.eigenvalues[i] - lambda_min > 1e-12 * lambda_max)
            .collect();
        let mut qp = Self::zeros(nv, nrho, keep.len(), aeq.nrows());
        qp.h_vdot.copy_from(&h.view((0, 0), (nv, nv)));
        qp.g_vdot.copy_from(&g.rows(0, nv));
        qp.h_rho_diag.fill(lambda_min);
        for (row, &i) in keep.iter().enumerate() {
            let s = (eig.eigenvalues[i] - lambda_min).sqrt();
            for j in 0..nrho {
                qp.h_rho_lowrank[(row, j)] = s * eig.eigenvectors[(j, i)];
            }
        }
        qp.g_rho.copy_from(&g.rows(nv, nrho));
        qp.eq_vdot.copy_from(&aeq.columns(0, nv));
        qp.eq_rho.copy_from(&aeq.columns(nv, nrho));
        qp.eq_rhs.copy_from(beq);
        qp.vdot_min.copy_from(&lb.rows(0, nv));
        qp.vdot_max.copy_from(&ub.rows(0, nv));
        qp.rho_min.copy_from(&lb.rows(nv, nrho));
        qp.rho_max.copy_from(&ub.rows(nv, nrho));
        qp.validate()?;
        Ok(qp)
    }
}
