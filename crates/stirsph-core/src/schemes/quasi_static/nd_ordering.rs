//! The fill-reducing ordering of the LDL^T preconditioner: METIS's nested dissection
//! (`METIS_NodeND`, through the `metis-sys` crate, vendored) of the particles' graph, the three
//! unknowns of a particle kept together.
//!
//! Why not faer's AMD: on the weld AMD's elimination tree is a chain of separators, each peeling
//! off a small subtree, so 43% of the factor lies above any set of independent subtrees and the
//! sweeps (`ldlt_sweeps.rs`) could run at most 57% of their work two at a time. Nested dissection
//! splits the plate in halves, quarters, ..., and its tree's top holds only the first separators.
//! (Without the sweeps over subtrees it gave no gain: 5% less fill, the same solve time;
//! bench/RESULTS.md.)
//!
//! Deterministic: METIS is serial and its seed is fixed here.
use metis_sys::{idx_t, METIS_NodeND, METIS_SetDefaultOptions, moptions_et_METIS_OPTION_SEED, rstatus_et_METIS_OK, METIS_NOPTIONS};

/// METIS's random seed (fixed: the ordering is a function of the graph).
const SEED: idx_t = 7;

/// (fwd, inv) of the unknowns' permutation: fwd[new] = old, inv[old] = new, for the block
/// pattern `ptr`, `cols` (particle a's row lists its neighbours b, a itself included; 3 unknowns
/// a particle). None if METIS fails or the graph is empty.
pub fn nested_dissection(ptr: &[usize], cols: &[u32]) -> Option<(Vec<usize>, Vec<usize>)> {
    let np = ptr.len().checked_sub(1)?;
    if np == 0 || cols.len() > idx_t::MAX as usize {
        return None;
    }
    let mut xadj: Vec<idx_t> = Vec::with_capacity(np + 1);
    let mut adjncy: Vec<idx_t> = Vec::with_capacity(cols.len());
    xadj.push(0);
    for a in 0..np {
        adjncy.extend(cols[ptr[a]..ptr[a + 1]].iter().filter(|&&b| b as usize != a).map(|&b| b as idx_t));
        xadj.push(adjncy.len() as idx_t);
    }
    let mut options = [0 as idx_t; METIS_NOPTIONS as usize];
    let mut n = np as idx_t;
    let (mut perm, mut iperm) = (vec![0 as idx_t; np], vec![0 as idx_t; np]);
    // SAFETY: the arrays have the lengths METIS reads (nvtxs + 1, xadj[nvtxs], NOPTIONS, nvtxs).
    let status = unsafe {
        METIS_SetDefaultOptions(options.as_mut_ptr());
        options[moptions_et_METIS_OPTION_SEED as usize] = SEED;
        METIS_NodeND(&mut n, xadj.as_mut_ptr(), adjncy.as_mut_ptr(), std::ptr::null_mut(), options.as_mut_ptr(), perm.as_mut_ptr(), iperm.as_mut_ptr())
    };
    if status != rstatus_et_METIS_OK {
        return None;
    }
    let fwd = perm.iter().flat_map(|&p| (0..3).map(move |c| 3 * p as usize + c)).collect();
    let inv = iperm.iter().flat_map(|&p| (0..3).map(move |c| 3 * p as usize + c)).collect();
    Some((fwd, inv))
}
