//! Compressed-sparse-row neighbour lists.

/// Compressed-sparse-row neighbour list: row i = the source indices j within the search radius
/// of destination i, in ascending order, stored at `indices[offsets[i]..offsets[i + 1]]`.
/// `offsets` has one entry per row plus one (empty for the default, zero-row list).
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    pub offsets: Vec<u32>,
    pub indices: Vec<u32>,
}

impl NeighborList {
    /// Number of rows (destinations).
    #[inline]
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The neighbours of destination `i`, ascending.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Total number of (destination, source) pairs.
    #[inline]
    pub fn total(&self) -> usize {
        self.indices.len()
    }

    /// Prefix sum of per-row counts into CSR offsets (len counts.len() + 1).
    /// Panics if the total exceeds u32::MAX.
    pub(crate) fn offsets_from_counts(counts: &[u32]) -> Vec<u32> {
        let mut offsets = Vec::with_capacity(counts.len() + 1);
        let mut acc: u64 = 0;
        offsets.push(0);
        for &c in counts {
            acc += c as u64;
            assert!(
                acc <= u32::MAX as u64,
                "neighbour list: more than u32::MAX pairs"
            );
            offsets.push(acc as u32);
        }
        offsets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csr_accessors() {
        let offsets = NeighborList::offsets_from_counts(&[2, 0, 3]);
        assert_eq!(offsets, vec![0, 2, 2, 5]);
        let l = NeighborList {
            offsets,
            indices: vec![1, 4, 0, 2, 9],
        };
        assert_eq!(l.rows(), 3);
        assert_eq!(l.total(), 5);
        assert_eq!(l.row(0), &[1, 4]);
        assert!(l.row(1).is_empty());
        assert_eq!(l.row(2), &[0, 2, 9]);
        let empty = NeighborList::default();
        assert_eq!(empty.rows(), 0);
        assert_eq!(empty.total(), 0);
    }
}
