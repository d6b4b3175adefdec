//! System-size linear algebra. This is the only module that touches faer (its API changes between
//! minor versions); everything else sees plain slices and the types defined here.
//!
//! - [`DenseLu`]: an allocation-free LU with partial pivoting of a square block, written here (not
//!   faer's) so that its bits do not depend on the CPU's SIMD (see `factor_kernel`), with
//!   finiteness and pivot checks (a pivoted factorization otherwise returns NaN silently on a
//!   singular matrix).
//! - [`BlockArrowLu`]: the Newton matrix of the lander is block-arrow shaped (each leg couples only
//!   to itself and to the cabin): it is factorized block by block with a Schur complement on the
//!   border, so the cost grows linearly with the number of legs.
//! - [`independent_rows`]: rank-revealing selection of independent constraint rows (faer's
//!   column-pivoted QR of `J^T`).
pub mod eigen;
pub mod general;

use faer::Mat;

/// Errors of the linear algebra layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LinalgError {
    #[error("matrix is singular or ill-conditioned (pivot {pivot} has magnitude {value:e})")]
    Singular { pivot: usize, value: f64 },
    #[error("matrix has a non-finite entry")]
    NonFinite,
    #[error("matrix entry ({row}, {col}) = {value:e} lies outside the block-arrow pattern")]
    Pattern { row: usize, col: usize, value: f64 },
}

/// A dense square matrix in column-major storage, with its LU in place.
pub struct DenseLu {
    n: usize,
    max_rhs: usize,
    a: Square,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    work: Vec<f64>,
    factored: bool,
}

impl std::fmt::Debug for DenseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "DenseLu({}x{}, factored: {})", self.n, self.n, self.factored)
    }
}

impl Clone for DenseLu {
    fn clone(&self) -> Self {
        let mut c = DenseLu::new(self.n, self.max_rhs);
        c.a.v.copy_from_slice(&self.a.v);
        c.perm.copy_from_slice(&self.perm);
        c.perm_inv.copy_from_slice(&self.perm_inv);
        c.factored = self.factored;
        c
    }
}

impl DenseLu {
    /// Workspace for an `n x n` matrix and right-hand sides of up to `max_rhs` columns.
    pub fn new(n: usize, max_rhs: usize) -> Self {
        DenseLu { n, max_rhs: max_rhs.max(1), a: Square::zeros(n), perm: vec![0; n], perm_inv: vec![0; n], work: vec![0.0; n], factored: false }
    }
    pub fn dim(&self) -> usize {
        self.n
    }
    /// Set entry (i, j) of the matrix to be factored.
    #[inline]
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.a[(i, j)] = v;
        self.factored = false;
    }
    /// Entry (i, j) of the matrix (before factorization).
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.a[(i, j)]
    }
    /// Fill the matrix with zeros.
    pub fn clear(&mut self) {
        self.a.fill(0.0);
        self.factored = false;
    }
    /// Factorize in place. Fails on non-finite entries or a relative pivot below `1e-14`.
    pub fn factor(&mut self) -> Result<(), LinalgError> {
        let n = self.n;
        let mut amax = 0.0f64;
        let mut finite = true;
        for j in 0..n {
            // branch-free over the column (NaN fails `abs <= MAX`)
            for &v in self.a.col_as_slice(j) {
                finite &= v.abs() <= f64::MAX;
                amax = amax.max(v.abs());
            }
        }
        if !finite {
            return Err(LinalgError::NonFinite);
        }
        self.factor_kernel();
        for k in 0..n {
            let d = self.a[(k, k)];
            if !d.is_finite() || d.abs() <= 1e-14 * amax.max(f64::MIN_POSITIVE) {
                return Err(LinalgError::Singular { pivot: k, value: d });
            }
        }
        self.factored = true;
        Ok(())
    }
    /// The LU with partial pivoting in place (LAPACK's unblocked right-looking `getf2`): at step
    /// `k` the row with the largest magnitude in column `k` (the first of equal ones) is swapped
    /// up, the column below the pivot is divided by it, and the trailing block receives the rank-1
    /// update column by column. Written here rather than taken from faer: faer picks its SIMD
    /// kernels at run time (AVX2, AVX-512, NEON, scalar), each summing in another order, so the
    /// same FMU gave other bits on another CPU (aarch64 against x86-64: 3.9e-4 relative after 2 s
    /// of landing, issue 16). Every operation here is an element-wise `a - l u` in a fixed order,
    /// so the compiler's vectorisation cannot change a bit: the same results on every platform.
    fn factor_kernel(&mut self) {
        let n = self.n;
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..n {
            let col = self.a.col_as_slice(k);
            let mut piv = k;
            let mut best = col[k].abs();
            for (i, v) in col.iter().enumerate().skip(k + 1) {
                if v.abs() > best {
                    best = v.abs();
                    piv = i;
                }
            }
            if piv != k {
                for j in 0..n {
                    let c = self.a.col_as_slice_mut(j);
                    c.swap(k, piv);
                }
                self.perm.swap(k, piv);
            }
            let d = self.a[(k, k)];
            if d == 0.0 || !d.is_finite() {
                // singular: reported by the pivot check after the factorization
                continue;
            }
            let inv = 1.0 / d;
            for v in &mut self.a.col_as_slice_mut(k)[k + 1..n] {
                *v *= inv;
            }
            for j in k + 1..n {
                let ukj = self.a[(k, j)];
                if ukj == 0.0 {
                    continue;
                }
                let (lk, cj) = self.a.two_cols(k, j);
                axpy(&mut cj[k + 1..n], &lk[k + 1..n], -ukj);
            }
        }
        for (i, &p) in self.perm.iter().enumerate() {
            self.perm_inv[p] = i;
        }
    }

    /// Solve `A X = B` in place for the `nrhs` columns of the column-major `n x nrhs` slice `b`.
    fn solve_cols(&mut self, b: &mut [f64], nrhs: usize) {
        let n = self.n;
        for c in 0..nrhs {
            self.solve_in_place(&mut b[c * n..(c + 1) * n]);
        }
    }

    /// Solve `A x = b` in place. The triangular solves are plain loops: for the
    /// small blocks of this model (n <= ~60, one right-hand side) faer's per-call dispatch costs
    /// more than the arithmetic. Uses `tmp`-free in-place substitution.
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        debug_assert!(self.factored);
        let n = self.n;
        // x = P b  (row i of P A is row perm[i] of A)
        let y = &mut self.work[..n];
        for i in 0..n {
            y[i] = b[self.perm[i]];
        }
        // L y = P b, unit lower (column-major factors: a[(i, j)], i > j).
        // (Columns as slices: contiguous, bounds checked once, vectorised.) Two columns per pass
        // where both multipliers are nonzero: every y[i] receives the same operations in the
        // same order as one column at a time, so the result is bitwise the same.
        let mut j = 0;
        while j < n {
            let yj = y[j];
            if j + 1 < n && yj != 0.0 {
                let c0 = self.a.col_as_slice(j);
                y[j + 1] += -yj * c0[j + 1];
                let yk = y[j + 1];
                if yk != 0.0 {
                    axpy2(&mut y[j + 2..n], &c0[j + 2..n], -yj, &self.a.col_as_slice(j + 1)[j + 2..n], -yk);
                    j += 2;
                    continue;
                }
                axpy(&mut y[j + 2..n], &c0[j + 2..n], -yj);
                j += 2;
                continue;
            }
            if yj != 0.0 {
                axpy(&mut y[j + 1..n], &self.a.col_as_slice(j)[j + 1..n], -yj);
            }
            j += 1;
        }
        // U x = y, two columns per pass likewise
        let mut j = n;
        while j > 0 {
            let jj = j - 1;
            let col = self.a.col_as_slice(jj);
            y[jj] /= col[jj];
            let yj = y[jj];
            if jj >= 1 && yj != 0.0 {
                let km = jj - 1;
                y[km] += -yj * col[km];
                let c1 = self.a.col_as_slice(km);
                y[km] /= c1[km];
                let yk = y[km];
                if yk != 0.0 {
                    axpy2(&mut y[..km], &col[..km], -yj, &c1[..km], -yk);
                } else {
                    axpy(&mut y[..km], &col[..km], -yj);
                }
                j -= 2;
                continue;
            }
            if yj != 0.0 {
                axpy(&mut y[..jj], &col[..jj], -yj);
            }
            j -= 1;
        }
        b[..n].copy_from_slice(y);
    }
}

/// A dense square matrix, column-major.
#[derive(Clone)]
struct Square {
    n: usize,
    v: Vec<f64>,
}

impl Square {
    fn zeros(n: usize) -> Square {
        Square { n, v: vec![0.0; n * n] }
    }
    #[inline]
    fn col_as_slice(&self, j: usize) -> &[f64] {
        &self.v[j * self.n..(j + 1) * self.n]
    }
    #[inline]
    fn col_as_slice_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.v[j * self.n..(j + 1) * self.n]
    }
    /// Columns `k` (read) and `j` (written), `k < j`.
    #[inline]
    fn two_cols(&mut self, k: usize, j: usize) -> (&[f64], &mut [f64]) {
        debug_assert!(k < j);
        let n = self.n;
        let (left, right) = self.v.split_at_mut(j * n);
        (&left[k * n..(k + 1) * n], &mut right[..n])
    }
    fn fill(&mut self, x: f64) {
        self.v.fill(x);
    }
}

impl std::ops::Index<(usize, usize)> for Square {
    type Output = f64;
    #[inline]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.v[j * self.n + i]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Square {
    #[inline]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.v[j * self.n + i]
    }
}

/// `y += s x` over equal-length slices, in chunks of four (which the compiler vectorises).
#[inline]
fn axpy(y: &mut [f64], x: &[f64], s: f64) {
    let n = y.len().min(x.len());
    let (y, x) = (&mut y[..n], &x[..n]);
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (yy, xx) in (&mut yc).zip(&mut xc) {
        yy[0] += s * xx[0];
        yy[1] += s * xx[1];
        yy[2] += s * xx[2];
        yy[3] += s * xx[3];
    }
    for (yy, xx) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *yy += s * xx;
    }
}

/// Whether any entry is nonzero (or NaN): `-0.0` counts as zero, as for `v != 0.0`. The
/// magnitudes' bits are OR-ed in chunks of eight (which the compiler vectorises).
#[inline]
fn any_nonzero(x: &[f64]) -> bool {
    const MAG: u64 = !(1u64 << 63);
    let mut c = x.chunks_exact(8);
    for ch in &mut c {
        let mut acc = 0u64;
        for v in ch {
            acc |= v.to_bits() & MAG;
        }
        if acc != 0 {
            return true;
        }
    }
    c.remainder().iter().any(|v| v.to_bits() & MAG != 0)
}

/// `y += s x + t z` over equal-length slices, each element as `(y + s x) + t z` (the order of two
/// [`axpy`] calls), in chunks of four.
#[inline]
fn axpy2(y: &mut [f64], x: &[f64], s: f64, z: &[f64], t: f64) {
    let n = y.len().min(x.len()).min(z.len());
    let (y, x, z) = (&mut y[..n], &x[..n], &z[..n]);
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    let mut zc = z.chunks_exact(4);
    for ((yy, xx), zz) in (&mut yc).zip(&mut xc).zip(&mut zc) {
        yy[0] = (yy[0] + s * xx[0]) + t * zz[0];
        yy[1] = (yy[1] + s * xx[1]) + t * zz[1];
        yy[2] = (yy[2] + s * xx[2]) + t * zz[2];
        yy[3] = (yy[3] + s * xx[3]) + t * zz[3];
    }
    for ((yy, xx), zz) in yc.into_remainder().iter_mut().zip(xc.remainder()).zip(zc.remainder()) {
        *yy = (*yy + s * xx) + t * zz;
    }
}

/// LU of a block-arrow matrix: unknowns split into groups that couple only to themselves and to a
/// border set. Off-pattern entries are checked and reported, never silently dropped.
#[derive(Clone, Debug)]
pub struct BlockArrowLu {
    n: usize,
    groups: Vec<Vec<usize>>,
    border: Vec<usize>,
    /// Group index of each unknown (`usize::MAX` = border).
    owner: Vec<usize>,
    /// Per group: the column ranges of the other groups (sorted, merged), where the group's rows
    /// must be zero.
    foreign: Vec<Vec<std::ops::Range<usize>>>,
    blocks: Vec<DenseLu>,
    /// Per group: `D_g^{-1} A[g, border]`, column-major `n_g x n_b`.
    x: Vec<Vec<f64>>,
    /// Per group: `A[border, g]`, row-major `n_b x n_g`.
    r: Vec<Vec<f64>>,
    schur: DenseLu,
    tmp_g: Vec<Vec<f64>>,
    tmp_b: Vec<f64>,
}

impl BlockArrowLu {
    /// `groups` and `border` must partition `0..n`.
    pub fn new(n: usize, groups: Vec<Vec<usize>>, border: Vec<usize>) -> Self {
        let mut owner = vec![usize::MAX; n];
        for (g, idx) in groups.iter().enumerate() {
            for &i in idx {
                owner[i] = g;
            }
        }
        let foreign = (0..groups.len())
            .map(|g| {
                let mut ranges: Vec<std::ops::Range<usize>> = Vec::new();
                for (col, &o) in owner.iter().enumerate() {
                    if o == usize::MAX || o == g {
                        continue;
                    }
                    match ranges.last_mut() {
                        Some(r) if r.end == col => r.end = col + 1,
                        _ => ranges.push(col..col + 1),
                    }
                }
                ranges
            })
            .collect();
        let nb = border.len();
        let blocks = groups.iter().map(|g| DenseLu::new(g.len(), nb.max(1))).collect();
        let x = groups.iter().map(|g| vec![0.0; g.len() * nb]).collect();
        let r = groups.iter().map(|g| vec![0.0; g.len() * nb]).collect();
        let tmp_g = groups.iter().map(|g| vec![0.0; g.len()]).collect();
        BlockArrowLu { n, groups, border, owner, foreign, blocks, x, r, schur: DenseLu::new(nb, 1), tmp_g, tmp_b: vec![0.0; nb] }
    }

    pub fn dim(&self) -> usize {
        self.n
    }

    /// Factorize the row-major dense `n x n` matrix `a`.
    pub fn factor(&mut self, a: &[f64]) -> Result<(), LinalgError> {
        let n = self.n;
        debug_assert_eq!(a.len(), n * n);
        // Pattern check: no coupling between two different groups (each group's rows are zero in
        // the other groups' column ranges).
        for (row, &gr) in self.owner.iter().enumerate() {
            if gr == usize::MAX {
                continue;
            }
            let arow = &a[row * n..(row + 1) * n];
            for r in &self.foreign[gr] {
                if any_nonzero(&arow[r.clone()]) {
                    let col = r.start + arow[r.clone()].iter().position(|&v| v != 0.0).expect("found");
                    return Err(LinalgError::Pattern { row, col, value: arow[col] });
                }
            }
        }
        let nb = self.border.len();
        // Schur complement starts as A[b, b].
        self.schur.clear();
        for (bi, &i) in self.border.iter().enumerate() {
            for (bj, &j) in self.border.iter().enumerate() {
                self.schur.set(bi, bj, a[i * n + j]);
            }
        }
        for g in 0..self.groups.len() {
            let idx = &self.groups[g];
            let ng = idx.len();
            let blk = &mut self.blocks[g];
            for (li, &i) in idx.iter().enumerate() {
                for (lj, &j) in idx.iter().enumerate() {
                    blk.a[(li, lj)] = a[i * n + j];
                }
            }
            blk.factored = false;
            blk.factor()?;
            // X = D^{-1} A[g, b]
            let x = &mut self.x[g];
            for (bj, &j) in self.border.iter().enumerate() {
                for (li, &i) in idx.iter().enumerate() {
                    x[bj * ng + li] = a[i * n + j];
                }
            }
            if nb > 0 {
                blk.solve_cols(x, nb);
            }
            // R = A[b, g]; S -= R X
            let r = &mut self.r[g];
            for (bi, &i) in self.border.iter().enumerate() {
                for (lj, &j) in idx.iter().enumerate() {
                    r[bi * ng + lj] = a[i * n + j];
                }
            }
            for bi in 0..nb {
                let rrow = &r[bi * ng..(bi + 1) * ng];
                for bj in 0..nb {
                    let xcol = &x[bj * ng..(bj + 1) * ng];
                    let s: f64 = rrow.iter().zip(xcol).map(|(p, q)| p * q).sum();
                    if s != 0.0 {
                        let cur = self.schur.a[(bi, bj)];
                        self.schur.a[(bi, bj)] = cur - s;
                    }
                }
            }
        }
        if nb > 0 {
            self.schur.factor()?;
        }
        Ok(())
    }

    /// Solve `A x = b` in place (after [`factor`](Self::factor)).
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let nb = self.border.len();
        for (bi, &i) in self.border.iter().enumerate() {
            self.tmp_b[bi] = b[i];
        }
        for g in 0..self.groups.len() {
            let idx = &self.groups[g];
            let ng = idx.len();
            let y = &mut self.tmp_g[g];
            for (li, &i) in idx.iter().enumerate() {
                y[li] = b[i];
            }
            self.blocks[g].solve_in_place(y);
            let r = &self.r[g];
            for bi in 0..nb {
                let s: f64 = r[bi * ng..(bi + 1) * ng].iter().zip(y.iter()).map(|(p, q)| p * q).sum();
                self.tmp_b[bi] -= s;
            }
        }
        if nb > 0 {
            self.schur.solve_in_place(&mut self.tmp_b);
        }
        for (bi, &i) in self.border.iter().enumerate() {
            b[i] = self.tmp_b[bi];
        }
        for g in 0..self.groups.len() {
            let idx = &self.groups[g];
            let ng = idx.len();
            let y = &mut self.tmp_g[g];
            let x = &self.x[g];
            for bj in 0..nb {
                let xb = self.tmp_b[bj];
                if xb != 0.0 {
                    axpy(&mut y[..ng], &x[bj * ng..(bj + 1) * ng], -xb);
                }
            }
            for (li, &i) in idx.iter().enumerate() {
                b[i] = y[li];
            }
        }
    }
}

/// Rank-revealing selection of independent rows of the row-major `rows x cols` matrix `j`
/// (column-pivoted QR of `j^T`). A row is dependent when its pivot falls below `rel_tol` times the
/// largest. Returns (independent rows in ascending order, dependent rows in ascending order).
pub fn independent_rows(j: &[f64], rows: usize, cols: usize, rel_tol: f64) -> (Vec<usize>, Vec<usize>) {
    let jt = Mat::<f64>::from_fn(cols, rows, |c, r| j[r * cols + c]);
    let qr = jt.col_piv_qr();
    let rmat = qr.R();
    let (fwd, _) = qr.P().arrays();
    let k = rows.min(cols);
    let r00 = if k > 0 { rmat[(0, 0)].abs() } else { 0.0 };
    let mut indep = Vec::new();
    let mut dep = Vec::new();
    for (p, &row) in fwd.iter().enumerate() {
        let d = if p < k { rmat[(p, p)].abs() } else { 0.0 };
        if p < k && d.is_finite() && d > rel_tol * r00 {
            indep.push(row);
        } else {
            dep.push(row);
        }
    }
    indep.sort_unstable();
    dep.sort_unstable();
    (indep, dep)
}

/// Minimum-norm multipliers of a redundant constraint set. Given the Jacobian rows of one group
/// (row-major `rows x cols`) split into independent rows `I` and dependent rows `D`, a multiplier
/// vector `lambda` (any solution of `J^T lambda = f`) is replaced by the unique minimum-norm one by
/// projecting out the left null space of `J`, spanned by `e_d - J_I-combination` of each dependent
/// row. All work arrays are sized at construction.
#[derive(Clone, Debug)]
pub struct MinNormProjector {
    rows: usize,
    cols: usize,
    indep: Vec<usize>,
    dep: Vec<usize>,
    gram_i: DenseLu,
    gram_n: DenseLu,
    /// Null-space basis, column-major `rows x n_dep`.
    nmat: Vec<f64>,
    tmp: Vec<f64>,
    tmp2: Vec<f64>,
}

impl MinNormProjector {
    pub fn new(rows: usize, cols: usize, indep: Vec<usize>, dep: Vec<usize>) -> Self {
        let (ni, nd) = (indep.len(), dep.len());
        MinNormProjector {
            rows,
            cols,
            gram_i: DenseLu::new(ni, 1),
            gram_n: DenseLu::new(nd, 1),
            nmat: vec![0.0; rows * nd],
            tmp: vec![0.0; ni.max(nd)],
            tmp2: vec![0.0; nd],
            indep,
            dep,
        }
    }
    /// Project `lambda` (length `rows`) onto the row space of `j` (row-major `rows x cols`).
    pub fn project(&mut self, j: &[f64], lambda: &mut [f64]) -> Result<(), LinalgError> {
        let (ni, nd, cols) = (self.indep.len(), self.dep.len(), self.cols);
        if nd == 0 {
            return Ok(());
        }
        let dot = |a: usize, b: usize| -> f64 { j[a * cols..(a + 1) * cols].iter().zip(&j[b * cols..(b + 1) * cols]).map(|(x, y)| x * y).sum() };
        // Symmetric: each dot once (dot(a, b) and dot(b, a) are the same sum, bit for bit).
        for (p, &a) in self.indep.iter().enumerate() {
            for (q, &b) in self.indep.iter().enumerate().take(p + 1) {
                let x = dot(a, b);
                self.gram_i.set(p, q, x);
                self.gram_i.set(q, p, x);
            }
        }
        self.gram_i.factor()?;
        self.nmat.fill(0.0);
        for (c, &d) in self.dep.iter().enumerate() {
            for (p, &a) in self.indep.iter().enumerate() {
                self.tmp[p] = dot(a, d);
            }
            self.gram_i.solve_in_place(&mut self.tmp[..ni]);
            let col = &mut self.nmat[c * self.rows..(c + 1) * self.rows];
            col[d] = 1.0;
            for (p, &a) in self.indep.iter().enumerate() {
                col[a] = -self.tmp[p];
            }
        }
        // lambda -= N (N^T N)^{-1} N^T lambda
        for c1 in 0..nd {
            let n1 = &self.nmat[c1 * self.rows..(c1 + 1) * self.rows];
            self.tmp2[c1] = n1.iter().zip(lambda.iter()).map(|(x, y)| x * y).sum();
            for c2 in 0..=c1 {
                let n2 = &self.nmat[c2 * self.rows..(c2 + 1) * self.rows];
                let x: f64 = n1.iter().zip(n2).map(|(x, y)| x * y).sum();
                self.gram_n.set(c1, c2, x);
                self.gram_n.set(c2, c1, x);
            }
        }
        self.gram_n.factor()?;
        self.gram_n.solve_in_place(&mut self.tmp2);
        for c in 0..nd {
            let w = self.tmp2[c];
            let col = &self.nmat[c * self.rows..(c + 1) * self.rows];
            for (l, x) in lambda.iter_mut().zip(col) {
                *l -= w * x;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }

    #[test]
    fn dense_lu_solves_and_detects_singular() {
        let mut s = 7u64;
        let n = 9;
        let mut lu = DenseLu::new(n, 1);
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = lcg(&mut s) + if i == j { 3.0 } else { 0.0 };
                lu.set(i, j, a[i * n + j]);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum()).collect();
        lu.factor().unwrap();
        lu.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12);
        }
        // Singular: two equal rows.
        let mut lu = DenseLu::new(3, 1);
        for j in 0..3 {
            lu.set(0, j, j as f64 + 1.0);
            lu.set(1, j, j as f64 + 1.0);
            lu.set(2, j, (j * j) as f64);
        }
        assert!(matches!(lu.factor(), Err(LinalgError::Singular { .. })));
        let mut lu = DenseLu::new(2, 1);
        lu.set(0, 0, f64::NAN);
        assert_eq!(lu.factor(), Err(LinalgError::NonFinite));
    }

    #[test]
    fn block_arrow_matches_dense_solution_and_rejects_bad_pattern() {
        let mut s = 11u64;
        let groups = vec![vec![0, 1, 2], vec![5, 6], vec![3, 7, 8]];
        let border = vec![4, 9];
        let n = 10;
        let mut owner = vec![usize::MAX; n];
        for (g, idx) in groups.iter().enumerate() {
            for &i in idx {
                owner[i] = g;
            }
        }
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let ok = owner[i] == usize::MAX || owner[j] == usize::MAX || owner[i] == owner[j];
                if ok {
                    a[i * n + j] = lcg(&mut s) + if i == j { 4.0 } else { 0.0 };
                }
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| a[i * n + j] * x[j]).sum()).collect();
        let mut ba = BlockArrowLu::new(n, groups.clone(), border.clone());
        ba.factor(&a).unwrap();
        ba.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-12, "{i}: {} vs {}", b[i], x[i]);
        }
        a[5] = 1.0; // row 0, column 5: outside the pattern
        assert!(matches!(ba.factor(&a), Err(LinalgError::Pattern { row: 0, col: 5, .. })));
    }

    #[test]
    fn independent_rows_and_min_norm_projection() {
        // Rows 0..3 independent, row 3 = row0 + row1, row 4 = 2 row2.
        let cols = 5;
        let base = [[1.0, 2.0, 0.0, 1.0, 0.5], [0.0, 1.0, 3.0, 0.0, 1.0], [2.0, 0.0, 1.0, 1.0, 0.0]];
        let mut j = vec![0.0; 5 * cols];
        for c in 0..cols {
            j[c] = base[0][c];
            j[cols + c] = base[1][c];
            j[2 * cols + c] = base[2][c];
            j[3 * cols + c] = base[0][c] + base[1][c];
            j[4 * cols + c] = 2.0 * base[2][c];
        }
        let (ind, dep) = independent_rows(&j, 5, cols, 1e-10);
        assert_eq!(ind.len(), 3);
        assert_eq!(dep.len(), 2);
        // Any multiplier vector -> the min-norm one with the same J^T lambda.
        let mut lam = vec![1.0, -2.0, 0.5, 3.0, -1.0];
        let f: Vec<f64> = (0..cols).map(|c| (0..5).map(|r| j[r * cols + c] * lam[r]).sum()).collect();
        let mut p = MinNormProjector::new(5, cols, ind, dep);
        p.project(&j, &mut lam).unwrap();
        let f2: Vec<f64> = (0..cols).map(|c| (0..5).map(|r| j[r * cols + c] * lam[r]).sum()).collect();
        for c in 0..cols {
            assert!((f[c] - f2[c]).abs() < 1e-12);
        }
        // Min-norm: orthogonal to the null vectors (1,1,0,-1,0) and (0,0,2,0,-1).
        assert!((lam[0] + lam[1] - lam[3]).abs() < 1e-12);
        assert!((2.0 * lam[2] - lam[4]).abs() < 1e-12);
    }
}
