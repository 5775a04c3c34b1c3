//! One bit per pose (`node_id · orientations + orient_id`), packed in `u64` words: the scan's
//! record of the rows read and of the reachable ones.

/// Whether bit `i` is set.
pub(crate) fn bit(bits: &[u64], i: usize) -> bool {
    bits[i / 64] >> (i % 64) & 1 == 1
}

/// Sets bit `i`.
pub(crate) fn set_bit(bits: &mut [u64], i: usize) {
    bits[i / 64] |= 1 << (i % 64);
}
