"""Dynamic Time Warping of quaternion series in a Sakoe-Chiba band, compiled with numba.

Local distance (the paper's eq. 16-18 made sign-correct): for unit quaternions
``d(p, q)^2 = min(|p - q|^2, |p + q|^2) = 2 - 2 |p . q|``; ``q`` and ``-q`` are the same
rotation. Step pattern symmetric2: ``(i-1, j)`` and ``(i, j-1)`` add ``d^2`` of the new cell,
``(i-1, j-1)`` adds it twice, so every path's weights sum to ``n + m`` and
``sqrt(D / (n + m))`` is the RMS quaternion distance along the warp: the paper's fitness
(eq. 18). Window: Sakoe-Chiba, cells with ``|i - j| <= band``.

``batch_cost`` / ``batch_fitness`` evaluate many candidate rotation pairs ``(A, B)`` against
the fixed reference at once (the device rotated as ``A q_dev B``, a 4 x 4 matrix per
candidate, inside the kernel, 16 candidates per innermost loop, blocks in parallel, distance
only); ``band_path`` returns the warp path of one pair.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _qmul(a0, a1, a2, a3, b0, b1, b2, b3):
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


BLOCK = 16  # candidates evaluated together: the innermost loop runs over them (SIMD)


#: Rows between two early-abandoning checks.
CHECK_EVERY = 16


@njit(cache=True, parallel=True, fastmath=True)
def batch_cost(ref, dev, A, B, band, diag_weight, abandon_above=np.inf):
    """Banded DTW cost ``D(n-1, m-1)`` of ``A[k] dev B[k]`` against ``ref`` for every candidate k.

    ``diag_weight`` 2 is the symmetric2 step pattern (a path's weights sum to n + m, so
    ``D / (n + m)`` is the mean ``d^2`` along it); 1 is symmetric1, as dtaidistance computes it.
    Candidates run ``BLOCK`` at a time with the rotation fused in, blocks in parallel.

    Early abandoning: every path crosses every row, and no step lowers the cost, so the least
    cost in row i bounds the final cost from below. A block whose candidates all exceed
    ``abandon_above`` there (with a margin for the rounding of ``2 - 2 |dot|``, which can dip a
    few 1e-16 below 0) stops, and its candidates get ``inf``: every cost returned is exact,
    and every ``inf`` is a cost above ``abandon_above``.
    """
    n_cand = A.shape[0]
    n, m = ref.shape[0], dev.shape[0]
    width = 2 * band + 1
    n_blocks = (n_cand + BLOCK - 1) // BLOCK
    out = np.empty(n_cand)
    start_w = 1.0 if diag_weight == 1.0 else 2.0
    for blk in prange(n_blocks):
        c0 = blk * BLOCK
        nc = min(BLOCK, n_cand - c0)
        # q -> A q B is linear in q: its 4 x 4 matrix per candidate (the images of the unit quaternions), then
        # one matrix-vector product per device sample, 16 candidates at a time
        M = np.zeros((4, 4, BLOCK))
        for c in range(nc):
            a0, a1, a2, a3 = A[c0 + c, 0], A[c0 + c, 1], A[c0 + c, 2], A[c0 + c, 3]
            b0, b1, b2, b3 = B[c0 + c, 0], B[c0 + c, 1], B[c0 + c, 2], B[c0 + c, 3]
            for col in range(4):
                e0, e1, e2, e3 = (1.0 if col == 0 else 0.0), (1.0 if col == 1 else 0.0), (1.0 if col == 2 else 0.0), (1.0 if col == 3 else 0.0)
                t0, t1, t2, t3 = _qmul(a0, a1, a2, a3, e0, e1, e2, e3)
                r = _qmul(t0, t1, t2, t3, b0, b1, b2, b3)
                M[0, col, c], M[1, col, c], M[2, col, c], M[3, col, c] = r
        rotated = np.empty((m, 4, BLOCK))
        for j in range(m):
            d0, d1, d2, d3 = dev[j, 0], dev[j, 1], dev[j, 2], dev[j, 3]
            for row in range(4):
                for c in range(BLOCK):
                    rotated[j, row, c] = M[row, 0, c] * d0 + M[row, 1, c] * d1 + M[row, 2, c] * d2 + M[row, 3, c] * d3
        prev = np.full((width + 2, BLOCK), np.inf)  # columns 0 and width + 1 are sentinels
        cur = np.full((width + 2, BLOCK), np.inf)
        for c in range(BLOCK):
            prev[band + 1, c] = 0.0  # a virtual predecessor of (0, 0): its diagonal step starts the path
        limit = abandon_above * (1.0 + 1e-9) + 1e-9 * (n + m)
        abandoned = False
        for i in range(n):
            r0, r1, r2, r3 = ref[i, 0], ref[i, 1], ref[i, 2], ref[i, 3]
            lo = max(0, i - band)
            hi = min(m - 1, i + band)
            if lo != i - band or hi != i + band:  # a row the matrix's edge clips leaves cells unwritten: they must be inf
                for k in range(width + 2):
                    for c in range(BLOCK):
                        cur[k, c] = np.inf
            # (0, 0)'s diagonal step from the virtual predecessor has its own weight; the rest of row 0 has no
            # finite diagonal predecessor, so the whole row can take it (and the test leaves the inner loop)
            w_row = start_w if i == 0 else diag_weight
            for j in range(lo, hi + 1):
                k = j - i + band + 1
                for c in range(BLOCK):
                    dot = r0 * rotated[j, 0, c] + r1 * rotated[j, 1, c] + r2 * rotated[j, 2, c] + r3 * rotated[j, 3, c]
                    cost = 2.0 - 2.0 * abs(dot)
                    up = prev[k + 1, c] + cost
                    left = cur[k - 1, c] + cost
                    diag = prev[k, c] + w_row * cost
                    best = up if up < left else left
                    cur[k, c] = diag if diag < best else best
            if limit < np.inf and i % CHECK_EVERY == CHECK_EVERY - 1:
                over = True
                for c in range(nc):
                    for k in range(lo - i + band + 1, hi - i + band + 2):
                        if cur[k, c] <= limit:
                            over = False
                            break
                    if not over:
                        break
                if over:
                    abandoned = True
                    break
            prev, cur = cur, prev
        k_end = (m - 1) - (n - 1) + band + 1
        for c in range(nc):
            out[c0 + c] = prev[k_end, c] if (1 <= k_end <= width and not abandoned) else np.inf
    return out


def batch_fitness(ref, dev, A, B, band, abandon_above=np.inf):
    """The paper's fitness (eq. 18, sign-correct) of each candidate: ``sqrt(D / (n + m))`` (symmetric2); ``inf``
    for a candidate whose fitness exceeds ``abandon_above`` (:func:`batch_cost`'s early abandoning)."""
    n_total = len(ref) + len(dev)
    return np.sqrt(batch_cost(ref, dev, A, B, band, 2.0, float(abandon_above) ** 2 * n_total) / n_total)


@njit(cache=True)
def band_path(ref, dev, band):
    """The banded DTW warp path (symmetric2): index pairs (L, 2) from (0, 0) to (n-1, m-1), and ``D``."""
    n, m = ref.shape[0], dev.shape[0]
    width = 2 * band + 1
    acc = np.full((n, width), np.inf)
    for i in range(n):
        for j in range(max(0, i - band), min(m - 1, i + band) + 1):
            k = j - i + band
            c = 2.0 - 2.0 * abs(ref[i, 0] * dev[j, 0] + ref[i, 1] * dev[j, 1] + ref[i, 2] * dev[j, 2] + ref[i, 3] * dev[j, 3])
            if i == 0 and j == 0:
                acc[i, k] = 2.0 * c
                continue
            best = np.inf
            if i > 0 and k + 1 < width:
                best = min(best, acc[i - 1, k + 1] + c)
            if k > 0:
                best = min(best, acc[i, k - 1] + c)
            if i > 0:
                best = min(best, acc[i - 1, k] + 2.0 * c)
            acc[i, k] = best
    path = np.empty((n + m, 2), np.int64)
    i, j = n - 1, m - 1
    length = 0
    while True:
        path[length, 0], path[length, 1] = i, j
        length += 1
        if i == 0 and j == 0:
            break
        k = j - i + band
        c = 2.0 - 2.0 * abs(ref[i, 0] * dev[j, 0] + ref[i, 1] * dev[j, 1] + ref[i, 2] * dev[j, 2] + ref[i, 3] * dev[j, 3])
        best, step = np.inf, 0
        if i > 0 and j > 0 and acc[i - 1, k] + 2.0 * c < best:
            best, step = acc[i - 1, k] + 2.0 * c, 3
        if i > 0 and k + 1 < width and acc[i - 1, k + 1] + c < best:
            best, step = acc[i - 1, k + 1] + c, 1
        if j > 0 and k > 0 and acc[i, k - 1] + c < best:
            best, step = acc[i, k - 1] + c, 2
        if step == 0:
            break
        if step != 2:
            i -= 1
        if step != 1:
            j -= 1
    return path[:length][::-1].copy(), acc[n - 1, (m - 1) - (n - 1) + band]
