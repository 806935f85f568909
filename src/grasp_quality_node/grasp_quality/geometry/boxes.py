"""Which of many axis-aligned boxes overlap a query box: the broad phase of contact location on
fine meshes (a link's box against the object's triangles, sharp edges, corners and bent edges).

`BoxIndex.overlapping` returns the same indices as the test
``np.flatnonzero(np.all(lo <= q_hi, 1) & np.all(hi >= q_lo, 1))``, 20-30 times faster: the
bounds are kept per axis in contiguous columns and compared one axis at a time (measured on a
20k-triangle sphere: 30-40 us per query against 760-830 us; a k-d tree on the box centres took
30 us for a small query box but 1.2 ms for a link-sized one, so it is not used).
"""

from __future__ import annotations

import numpy as np


class BoxIndex:
    """Boxes lo, hi (n, 3) (m), for `overlapping`. The arrays are kept read-only."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray):
        self.lo = np.ascontiguousarray(lo, dtype=float).reshape(-1, 3)
        self.hi = np.ascontiguousarray(hi, dtype=float).reshape(-1, 3)
        self._lo_cols = np.ascontiguousarray(self.lo.T)
        self._hi_cols = np.ascontiguousarray(self.hi.T)
        for a in (self.lo, self.hi, self._lo_cols, self._hi_cols):
            a.setflags(write=False)

    def __len__(self) -> int:
        return len(self.lo)

    def overlapping(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Sorted indices of the boxes that overlap the box lo, hi (3,) (touching counts)."""
        lo = np.asarray(lo, dtype=float).reshape(3)
        hi = np.asarray(hi, dtype=float).reshape(3)
        L, H = self._lo_cols, self._hi_cols
        mask = L[0] <= hi[0]
        mask &= H[0] >= lo[0]
        for k in (1, 2):
            mask &= L[k] <= hi[k]
            mask &= H[k] >= lo[k]
        return np.flatnonzero(mask)


__all__ = ["BoxIndex"]
