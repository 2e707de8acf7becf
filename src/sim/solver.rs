//! The implicit system matrix, assembled and factorized with faer's sparse Cholesky.
//!
//! Each sub-step solves A v = b with A = (1 + βα) M + (β β_K + β²) Σ_e R_e K_e R_eᵀ over the
//! nodes outside the actuation box. Cheaper schemes that keep a constant factorization in
//! rotating frames fail on this robot: for a slender body a frame error δ turns into a
//! relative error of order (δ L / R)² in its soft bending modes, and the iteration diverges
//! (we measured it). So the warped stiffness is assembled exactly every sub-step and
//! refactorized; the factorization is cheap because the body is slender and its nodes are
//! numbered along the axis.
//!
//! Nodes are numbered by decreasing distance from the proximal end (no fill-reducing
//! reordering: for a slender body that numbering is already banded, and it measured faster
//! than AMD here), so the nodes outside the box are always a prefix and the system for any
//! insertion is a leading principal block of one fixed lower-triangular CSC pattern: column
//! j holds rows >= j in increasing order, so the m×m block is the first m columns, each cut
//! where its rows reach m (faer's per-column entry counts). The lower triangle is what the
//! supernodal factorization reads, so it takes the values as they are assembled (an upper
//! pattern cost a transposed copy, 11 % of a step). Symbolic analyses are cached per block
//! size and shared by all worlds of a model.

use super::error::Divergence;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};
use nalgebra::Matrix3;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The fixed sparsity pattern of the system over every node that can leave the box, with
/// each stencil's scatter positions and cached symbolic factorizations. A stencil is a set
/// of nodes coupled by one term of the energy (an element, a volumetric patch).
#[derive(Debug)]
pub struct SystemPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Position of each unknown's diagonal entry.
    diag: Vec<usize>,
    /// Per node, the positions of its 3×3 diagonal block (row-major; the spare slot below
    /// the diagonal), for terms that act on one node alone (contact friction).
    node_slots: Vec<[u32; 9]>,
    /// Per stencil: its node count and the offset of its slot table in `slots`: 9 slots
    /// per corner pair a <= b, row by row (the pairs the assembly adds, in its order).
    stencils: Vec<(usize, usize)>,
    /// Value positions; an entry outside the system (a node that never leaves the box)
    /// goes to the spare slot past the stored entries, which nothing reads.
    slots: Vec<u32>,
    symbolic: Mutex<HashMap<usize, Arc<LeadingBlock>>>,
}

/// The leading block of one size: its entry count per column and its symbolic
/// factorization.
#[derive(Debug)]
struct LeadingBlock {
    col_nnz: Vec<usize>,
    cholesky: SymbolicCholesky<usize>,
}

impl SystemPattern {
    /// Builds the pattern for the first `free_nodes` nodes coupled by the given stencils.
    pub fn new(free_nodes: usize, stencils: &[Vec<usize>]) -> Self {
        let dim = 3 * free_nodes;
        let mut columns: Vec<Vec<usize>> = (0..dim).map(|j| vec![j]).collect();
        for nodes in stencils {
            for &a in nodes {
                for &b in nodes {
                    for r in 0..3 {
                        for c in 0..3 {
                            let (i, j) = (3 * a + r, 3 * b + c);
                            if i >= j && i < dim {
                                columns[j].push(i);
                            }
                        }
                    }
                }
            }
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        for col in &mut columns {
            col.sort_unstable();
            col.dedup();
            row_idx.extend_from_slice(col);
            col_ptr.push(row_idx.len());
        }
        let spare = row_idx.len() as u32;
        let find = |i: usize, j: usize| -> u32 {
            let (i, j) = (i.max(j), i.min(j));
            if i >= dim {
                return spare;
            }
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            rows.binary_search(&i)
                .map(|p| (col_ptr[j] + p) as u32)
                .unwrap_or(spare)
        };
        let diag = (0..dim).map(|j| find(j, j) as usize).collect();
        let node_slots = (0..free_nodes)
            .map(|i| {
                let mut slots = [spare; 9];
                for r in 0..3 {
                    for c in r..3 {
                        slots[r * 3 + c] = find(3 * i + r, 3 * i + c);
                    }
                }
                slots
            })
            .collect();
        let mut table = Vec::new();
        let mut slots = Vec::new();
        for nodes in stencils {
            table.push((nodes.len(), slots.len()));
            for (k, &a) in nodes.iter().enumerate() {
                for &b in &nodes[k..] {
                    for r in 0..3 {
                        for c in 0..3 {
                            slots.push(find(3 * a + r, 3 * b + c));
                        }
                    }
                }
            }
        }
        Self {
            dim,
            col_ptr,
            row_idx,
            diag,
            node_slots,
            stencils: table,
            slots,
            symbolic: Mutex::new(HashMap::new()),
        }
    }

    /// Number of stored entries, with the spare slot.
    fn slots_len(&self) -> usize {
        self.row_idx.len() + 1
    }

    /// Largest system size.
    pub fn max_dim(&self) -> usize {
        self.dim
    }

    /// The pattern of the leading `dim` block, with each column's entry count `col_nnz`,
    /// checked by faer (sorted rows in range).
    fn block<'a>(&'a self, dim: usize, col_nnz: &'a [usize]) -> SymbolicSparseColMatRef<'a, usize> {
        SymbolicSparseColMatRef::new_checked(
            dim,
            dim,
            &self.col_ptr[..=dim],
            Some(col_nnz),
            &self.row_idx[..self.col_ptr[dim]],
        )
    }

    /// [`SystemPattern::block`] of a [`LeadingBlock`], whose pattern was checked when it was
    /// made: faer's check reads every stored row index, 2 % of a step when it ran on each
    /// factorization.
    fn checked_block<'a>(&'a self, block: &'a LeadingBlock) -> SymbolicSparseColMatRef<'a, usize> {
        let dim = block.col_nnz.len();
        // SAFETY: the same slices passed `new_checked` in `leading` when `block` was made,
        // and the pattern never changes.
        unsafe {
            SymbolicSparseColMatRef::new_unchecked(
                dim,
                dim,
                &self.col_ptr[..=dim],
                Some(&block.col_nnz),
                &self.row_idx[..self.col_ptr[dim]],
            )
        }
    }

    /// The upper-triangular pattern (column pointers, rows) of the leading `dim` block,
    /// whose columns have `col_nnz` entries: the transpose of the stored lower one.
    fn upper_pattern(&self, dim: usize, col_nnz: &[usize]) -> (Vec<usize>, Vec<usize>) {
        let mut columns: Vec<Vec<usize>> = vec![Vec::new(); dim];
        for (j, &count) in col_nnz.iter().enumerate() {
            for &i in &self.row_idx[self.col_ptr[j]..][..count] {
                columns[i].push(j);
            }
        }
        let mut col_ptr = vec![0];
        let mut rows = Vec::new();
        for col in columns {
            rows.extend(col);
            col_ptr.push(rows.len());
        }
        (col_ptr, rows)
    }

    /// The leading `dim` block and its symbolic factorization (computed once, then cached).
    fn leading(&self, dim: usize) -> Result<Arc<LeadingBlock>, Divergence> {
        let mut cache = self.symbolic.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(s) = cache.get(&dim) {
            return Ok(s.clone());
        }
        let col_nnz: Vec<usize> = (0..dim)
            .map(|j| {
                let rows = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
                rows.partition_point(|&i| i < dim)
            })
            .collect();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        // faer checks the block's pattern here, once; each factorization then takes it
        // as checked (`checked_block`).
        self.block(dim, &col_nnz);
        // With the identity ordering faer's symbolic analysis reads the upper triangle
        // whatever side it is told, so it gets the block's transpose.
        let (upper_ptr, upper_rows) = self.upper_pattern(dim, &col_nnz);
        let upper = SymbolicSparseColMatRef::new_checked(dim, dim, &upper_ptr, None, &upper_rows);
        let cholesky =
            factorize_symbolic_cholesky(upper, Side::Upper, SymmetricOrdering::Identity, params)
                .map_err(|e| Divergence::Symbolic(format!("{e:?}")))?;
        let s = Arc::new(LeadingBlock { col_nnz, cholesky });
        cache.insert(dim, s.clone());
        Ok(s)
    }
}

/// Values of the system matrix and its factor, owned by one world.
#[derive(Default)]
pub struct SystemMatrix {
    values: Vec<f64>,
    factor: Vec<f64>,
    mem: Option<MemBuffer>,
    symbolic: Option<Arc<LeadingBlock>>,
    dim: usize,
}

impl std::fmt::Debug for SystemMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemMatrix")
            .field("dim", &self.dim)
            .field("factor_nnz", &self.factor.len())
            .finish()
    }
}

impl SystemMatrix {
    /// Starts an assembly of the leading `dim` block: clears it and adds `mass_coef` M.
    pub fn begin(&mut self, pattern: &SystemPattern, dim: usize, mass: &[f64], mass_coef: f64) {
        // Only the leading block is cleared and factorized. Entries of columns >= dim (nodes
        // inside the box) are written but not cleared, and neither they nor the ones below
        // the block in its columns are read; a column is cleared once it joins the block.
        self.values.resize(pattern.slots_len(), 0.0);
        self.values[..pattern.col_ptr[dim]].fill(0.0);
        for j in 0..dim {
            self.values[pattern.diag[j]] = mass_coef * mass[j / 3];
        }
        self.dim = dim;
    }

    /// Adds `block` as the coupling between corners `a` <= `b` of stencil `k` (and, by
    /// symmetry, its transpose between `b` and `a`). Entries outside the system go to the
    /// spare slot, and those of nodes inside the box to unread slots, so there is no test.
    #[inline(always)]
    pub fn add_block(
        &mut self,
        pattern: &SystemPattern,
        k: usize,
        a: usize,
        b: usize,
        block: &Matrix3<f64>,
    ) {
        debug_assert!(a <= b, "only the upper block triangle is stored");
        let (n, offset) = pattern.stencils[k];
        // Pair (a, b) follows the a rows above it, of n, n − 1, …, n − a + 1 pairs.
        let pair = a * n - a * a.saturating_sub(1) / 2 + (b - a);
        let slots = &pattern.slots[offset + pair * 9..][..9];
        for r in 0..3 {
            // A diagonal block adds its upper triangle only: its lower one is the same entries.
            let first = if a == b { r } else { 0 };
            for c in first..3 {
                self.values[slots[r * 3 + c] as usize] += block[(r, c)];
            }
        }
    }

    /// Adds a symmetric `block` to the diagonal block of `node` (skipped for nodes outside
    /// the system).
    pub fn add_node_block(&mut self, pattern: &SystemPattern, node: usize, block: &Matrix3<f64>) {
        let Some(slots) = pattern.node_slots.get(node) else {
            return;
        };
        for r in 0..3 {
            for c in r..3 {
                self.values[slots[r * 3 + c] as usize] += block[(r, c)];
            }
        }
    }

    /// Factorizes the assembled block.
    pub fn factorize(&mut self, pattern: &SystemPattern) -> Result<(), Divergence> {
        let dim = self.dim;
        let block = pattern.leading(dim)?;
        let symbolic = &block.cholesky;
        let a = SparseColMatRef::new(
            pattern.checked_block(&block),
            &self.values[..pattern.col_ptr[dim]],
        );
        self.factor.resize(symbolic.len_val(), 0.0);
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(5, Par::Seq));
        let mem = self.mem.get_or_insert_with(|| MemBuffer::new(req));
        if mem.len() < req.unaligned_bytes_required() {
            *mem = MemBuffer::new(req);
        }
        symbolic
            .factorize_numeric_llt(
                &mut self.factor,
                a,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(mem),
                Spec::default(),
            )
            .map_err(|e| Divergence::NotPositiveDefinite(format!("{e:?}")))?;
        self.symbolic = Some(block.clone());
        Ok(())
    }

    /// Solves A X = B in place with the last factorization.
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        let (Some(block), Some(mem)) = (&self.symbolic, &mut self.mem) else {
            return;
        };
        let symbolic = &block.cholesky;
        // More right-hand sides than the factorization reserved for: grow the scratch.
        let req = symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), Par::Seq);
        if mem.len() < req.unaligned_bytes_required() {
            *mem = MemBuffer::new(req);
        }
        let llt = LltRef::new(symbolic, &self.factor);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(mem));
    }
}
