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
//! Nodes are numbered by decreasing distance from the proximal end, so the nodes outside the
//! box are always a prefix and the system for any insertion is a leading principal block of
//! one fixed upper-triangular CSC pattern: column j holds rows <= j only, so the first m
//! columns are exactly the m×m block. Symbolic analyses are cached per block size and shared
//! by all worlds of a model.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side, Spec};
use nalgebra::{Matrix3, Vector3};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Marks an element entry that falls outside the system (a node that never leaves the box).
const OUTSIDE: u32 = u32::MAX;

/// Upper-triangle entries of one element's 12×12 matrix, as (node a, node b) blocks.
pub type ElementSlots = [u32; 78];

/// The fixed sparsity pattern of the system over every node that can leave the box, with
/// each element's scatter positions and cached symbolic factorizations.
#[derive(Debug)]
pub struct SystemPattern {
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Position of each node's diagonal entries (3 per node).
    diag: Vec<usize>,
    /// Scatter positions of each element's entries (see [`element_entries`]).
    slots: Vec<ElementSlots>,
    symbolic: Mutex<HashMap<usize, Arc<SymbolicCholesky<usize>>>>,
}

/// The 78 upper-triangle (row dof, col dof) pairs of a tet's 12×12 block in a fixed order:
/// for each corner pair (a, b) with a <= b (by position), the 3×3 block entries.
pub fn element_entries(nodes: &[usize; 4]) -> impl Iterator<Item = (usize, usize, usize, usize, usize, usize)> + '_ {
    (0..4).flat_map(move |a| {
        (a..4).flat_map(move |b| {
            (0..3).flat_map(move |r| (0..3).map(move |c| (a, b, r, c))).filter_map(move |(a, b, r, c)| {
                let (i, j) = (3 * nodes[a] + r, 3 * nodes[b] + c);
                // Diagonal blocks keep r <= c only; off-diagonal blocks all nine entries.
                if a == b && r > c { None } else { Some((a, b, r, c, i.min(j), i.max(j))) }
            })
        })
    })
}

impl SystemPattern {
    /// Builds the pattern for the first `free_nodes` nodes of the given elements.
    pub fn new(free_nodes: usize, element_nodes: &[[usize; 4]]) -> Self {
        let dim = 3 * free_nodes;
        let mut columns: Vec<Vec<usize>> = vec![Vec::new(); dim];
        for (j, col) in columns.iter_mut().enumerate() {
            col.push(j);
        }
        for nodes in element_nodes {
            for (.., i, j) in element_entries(nodes) {
                if j < dim {
                    columns[j].push(i);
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
        let find = |i: usize, j: usize| -> u32 {
            if j >= dim {
                return OUTSIDE;
            }
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            rows.binary_search(&i).map(|p| (col_ptr[j] + p) as u32).unwrap_or(OUTSIDE)
        };
        let diag = (0..dim).map(|j| find(j, j) as usize).collect();
        let slots = element_nodes
            .iter()
            .map(|nodes| {
                let mut s = [OUTSIDE; 78];
                for (k, (.., i, j)) in element_entries(nodes).enumerate() {
                    s[k] = find(i, j);
                }
                s
            })
            .collect();
        Self { dim, col_ptr, row_idx, diag, slots, symbolic: Mutex::new(HashMap::new()) }
    }

    /// Number of stored entries of the block of the first `dim` unknowns.
    pub fn nnz(&self, dim: usize) -> usize {
        self.col_ptr[dim]
    }

    /// Largest system size.
    pub fn max_dim(&self) -> usize {
        self.dim
    }

    fn block(&self, dim: usize) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(dim, dim, &self.col_ptr[..=dim], None, &self.row_idx[..self.col_ptr[dim]])
    }

    /// The symbolic factorization of the leading `dim` block (computed once, then cached).
    pub fn symbolic(&self, dim: usize) -> Result<Arc<SymbolicCholesky<usize>>, String> {
        let mut cache = self.symbolic.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(s) = cache.get(&dim) {
            return Ok(s.clone());
        }
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let s = factorize_symbolic_cholesky(self.block(dim), Side::Upper, SymmetricOrdering::Amd, params)
            .map_err(|e| format!("symbolic Cholesky failed: {e:?}"))?;
        let s = Arc::new(s);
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
    symbolic: Option<Arc<SymbolicCholesky<usize>>>,
    dim: usize,
}

impl std::fmt::Debug for SystemMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemMatrix").field("dim", &self.dim).field("factor_nnz", &self.factor.len()).finish()
    }
}

impl SystemMatrix {
    /// Starts an assembly of the leading `dim` block: clears it and adds `mass_coef` M.
    pub fn begin(&mut self, pattern: &SystemPattern, dim: usize, mass: &[f64], mass_coef: f64) {
        let nnz = pattern.nnz(pattern.max_dim());
        self.values.resize(nnz, 0.0);
        self.values[..pattern.nnz(dim)].fill(0.0);
        for j in 0..dim {
            self.values[pattern.diag[j]] = mass_coef * mass[j / 3];
        }
        self.dim = dim;
    }

    /// Adds `coef` R K_e Rᵀ of element `e`, given its rest gradients g_a, volume and Lamé
    /// parameters: block (a, b) = V [μ (g_a·g_b) I + μ ĝ_b ĝ_aᵀ + λ ĝ_a ĝ_bᵀ], ĝ = R g.
    #[allow(clippy::too_many_arguments)]
    pub fn add_element(
        &mut self,
        pattern: &SystemPattern,
        e: usize,
        grads: &[Vector3<f64>; 4],
        rotation: &Matrix3<f64>,
        coef_volume: f64,
        mu: f64,
        lambda: f64,
    ) {
        let g_hat = grads.map(|g| rotation * g);
        let slots = &pattern.slots[e];
        let mut k = 0;
        for a in 0..4 {
            for b in a..4 {
                let d = mu * grads[a].dot(&grads[b]);
                let block = g_hat[b] * g_hat[a].transpose() * mu + g_hat[a] * g_hat[b].transpose() * lambda;
                for r in 0..3 {
                    for c in 0..3 {
                        if a == b && r > c {
                            continue;
                        }
                        let slot = slots[k];
                        k += 1;
                        if slot != OUTSIDE {
                            // A is symmetric: entry (3n_a + r, 3n_b + c) is stored at
                            // (min, max) whichever node index is larger.
                            let v = block[(r, c)] + if r == c { d } else { 0.0 };
                            self.values[slot as usize] += coef_volume * v;
                        }
                    }
                }
            }
        }
    }

    /// Factorizes the assembled block.
    pub fn factorize(&mut self, pattern: &SystemPattern) -> Result<(), String> {
        let dim = self.dim;
        let symbolic = pattern.symbolic(dim)?;
        let a = SparseColMatRef::new(pattern.block(dim), &self.values[..pattern.nnz(dim)]);
        self.factor.resize(symbolic.len_val(), 0.0);
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(5, Par::Seq));
        let mem = self.mem.get_or_insert_with(|| MemBuffer::new(req));
        if mem.len() < req.unaligned_bytes_required() {
            *mem = MemBuffer::new(req);
        }
        symbolic
            .factorize_numeric_llt(&mut self.factor, a, Side::Upper, LltRegularization::default(), Par::Seq, MemStack::new(mem), Spec::default())
            .map_err(|e| format!("the system matrix is not positive definite ({e:?})"))?;
        self.symbolic = Some(symbolic);
        Ok(())
    }

    /// Solves A X = B in place with the last factorization.
    pub fn solve_in_place(&mut self, rhs: MatMut<'_, f64>) {
        let (Some(symbolic), Some(mem)) = (&self.symbolic, &mut self.mem) else { return };
        let llt = LltRef::new(symbolic, &self.factor);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(mem));
    }
}

