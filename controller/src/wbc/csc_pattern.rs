//! A fixed sparsity pattern for clarabel's CSC matrices. The pattern is decided once at
//! setup; every tick only rewrites the values in pattern order, which is what clarabel's
//! `update_P`/`update_A` accept without reallocating (explicit zeros are kept).

use clarabel::algebra::CscMatrix;

#[derive(Debug, Clone)]
pub(crate) struct CscPattern {
    pub m: usize,
    pub n: usize,
    pub colptr: Vec<usize>,
    pub rowval: Vec<usize>,
}

impl CscPattern {
    /// The pattern of every (row, col) for which `structural(row, col)` holds.
    pub fn from_fn(m: usize, n: usize, mut structural: impl FnMut(usize, usize) -> bool) -> Self {
        let mut colptr = Vec::with_capacity(n + 1);
        let mut rowval = Vec::new();
        colptr.push(0);
        for c in 0..n {
            for r in 0..m {
                if structural(r, c) {
                    rowval.push(r);
                }
            }
            colptr.push(rowval.len());
        }
        Self {
            m,
            n,
            colptr,
            rowval,
        }
    }

    pub fn nnz(&self) -> usize {
        self.rowval.len()
    }

    /// Writes `value(row, col)` for every structural entry, in CSC order.
    pub fn fill(&self, nzval: &mut [f64], mut value: impl FnMut(usize, usize) -> f64) {
        debug_assert_eq!(nzval.len(), self.nnz());
        for c in 0..self.n {
            let range = self.colptr[c]..self.colptr[c + 1];
            for (v, &r) in nzval[range.clone()].iter_mut().zip(&self.rowval[range]) {
                *v = value(r, c);
            }
        }
    }

    pub fn to_csc(&self, nzval: &[f64]) -> CscMatrix<f64> {
        CscMatrix::new(
            self.m,
            self.n,
            self.colptr.clone(),
            self.rowval.clone(),
            nzval.to_vec(),
        )
    }
}
