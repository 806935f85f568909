"""Which of many axis-aligned boxes overlap a query box: the broad phase of contact location on
fine meshes (a link's box against the object's triangles, sharp edges, corners and bent edges).

Exact: `BoxIndex.overlapping` returns the same indices as the brute-force test
``np.flatnonzero(np.all(lo <= q_hi, 1) & np.all(hi >= q_lo, 1))`` (sorted), only faster when
there are many boxes. The boxes of ordinary size are in a k-d tree on their centres (Chebyshev
metric); the few much larger ones (a cylinder's long side triangles among small cap triangles)
are tested one by one.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

#: below this many boxes the brute-force test is as fast as the tree
BRUTE_FORCE_BELOW = 2048
#: boxes larger than this many times the median half-extent are tested one by one
LARGE_FACTOR = 4.0


class BoxIndex:
    """Boxes lo, hi (n, 3) (m), for `overlapping`. The arrays are kept read-only."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray):
        self.lo = np.ascontiguousarray(lo, dtype=float).reshape(-1, 3)
        self.hi = np.ascontiguousarray(hi, dtype=float).reshape(-1, 3)
        for a in (self.lo, self.hi):
            a.setflags(write=False)
        self._tree = None
        if len(self.lo) >= BRUTE_FORCE_BELOW:
            half = 0.5 * (self.hi - self.lo).max(axis=1)
            cut = LARGE_FACTOR * max(float(np.median(half)), 1e-12)
            small = half <= cut
            self._small = np.flatnonzero(small)
            self._large = np.flatnonzero(~small)
            self._reach = float(half[small].max()) if small.any() else 0.0
            self._tree = cKDTree(0.5 * (self.lo[small] + self.hi[small]))

    def __len__(self) -> int:
        return len(self.lo)

    def overlapping(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Sorted indices of the boxes that overlap the box lo, hi (3,) (touching counts)."""
        lo = np.asarray(lo, dtype=float).reshape(3)
        hi = np.asarray(hi, dtype=float).reshape(3)
        if self._tree is None:
            return np.flatnonzero(np.all(self.lo <= hi, 1) & np.all(self.hi >= lo, 1))
        r = 0.5 * float((hi - lo).max()) + self._reach
        near = self._tree.query_ball_point(0.5 * (lo + hi), r * (1 + 1e-12) + 1e-15, p=np.inf)
        cand = np.concatenate([self._small[np.asarray(near, dtype=np.int64)], self._large])
        ok = np.all(self.lo[cand] <= hi, 1) & np.all(self.hi[cand] >= lo, 1)
        return np.sort(cand[ok])


__all__ = ["BRUTE_FORCE_BELOW", "LARGE_FACTOR", "BoxIndex"]
