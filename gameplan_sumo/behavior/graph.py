"""The traffic graph of one step: neighbour pairs (a k-d tree) and closeness centrality.

Closeness needs every vertex's sum of hop distances within its component. Its cost is
bounded by component sizes, never by the number of vehicles times the number of
components: vertices are grouped by component once (one sort), and each component's
distances are found on its own edges only:

- components of up to 64 vertices, all at once: each vertex's reach is a 64-bit set
  (bit = the vertex's rank in its component), grown one hop per pass by OR-ing the
  neighbours' sets; work per pass is proportional to the edges, passes to the largest
  eccentricity;
- larger dense components (many edges, few hops): reach as a 0/1 matrix, grown one hop
  per pass by a float32 matrix product (k x k memory), for as many passes as cost less
  than breadth-first search from every vertex;
- larger sparse ones (queues, long jams), or dense ones that need more passes than that:
  scipy's breadth-first search on the component's edges.

All distance sums are exact integers, so the result is the same as networkx's
``closeness_centrality`` (Wasserman-Faust) to the last bit of the formula.
"""

from __future__ import annotations

import numpy as np

#: Largest component handled by the one-word bit sets.
_WORD = 64
#: A breadth-first search step along one edge costs about as much as this many float32
#: multiply-adds in a matrix product (scipy's BFS against numpy's BLAS, 2-core machine).
#: A large component is searched by matrix products while they cost less than BFS from
#: every vertex would (dense, few hops), else by BFS (queues: few edges, many hops).
_EDGE_PER_MULTIPLY_ADD = 150.0


def _popcount_bytes(words: np.ndarray) -> np.ndarray:
    """Set bits of each uint64 (numpy < 2 has no ``bitwise_count``)."""
    table = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)
    return table[words.view(np.uint8)].reshape(*words.shape, 8).sum(axis=-1, dtype=np.uint8)


_popcount = getattr(np, "bitwise_count", _popcount_bytes)


def neighbour_pairs(x: np.ndarray, y: np.ndarray, radius_m: float) -> np.ndarray:
    """(m, 2) index pairs i < j with distance <= radius_m."""
    if len(x) < 2:
        return np.empty((0, 2), dtype=np.int64)
    from scipy.spatial import cKDTree

    # an unbalanced, non-compact tree builds faster and finds the same pairs
    tree = cKDTree(np.column_stack((x, y)), balanced_tree=False, compact_nodes=False)
    return tree.query_pairs(radius_m, output_type="ndarray")


def closeness(n: int, pairs: np.ndarray) -> np.ndarray:
    """Wasserman-Faust closeness of every vertex of the unweighted graph (n vertices, pairs).

    C(u) = ((k-1)/(n-1)) * (k-1)/sum_v d(u, v) over the k vertices of u's component;
    isolated vertices get 0.
    """
    out = np.zeros(n)
    if n < 2 or len(pairs) == 0:
        return out
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    src = np.concatenate((pairs[:, 0], pairs[:, 1]))
    dst = np.concatenate((pairs[:, 1], pairs[:, 0]))
    graph = csr_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))
    n_comp, labels = connected_components(graph, connection="strong")  # symmetric graph
    size = np.bincount(labels, minlength=n_comp)
    # renumber the vertices component by component: each one's vertices and edges are then
    # one slice, and a vertex's rank in its component is its offset in that slice
    members = np.argsort(labels, kind="stable")  # new number -> vertex
    new = np.empty(n, dtype=np.int64)
    new[members] = np.arange(n)
    first = np.zeros(n_comp + 1, dtype=np.int64)
    np.cumsum(size, out=first[1:])
    comp = labels[members]
    k = size[comp]
    rank = np.arange(n) - first[comp]
    a, b = new[src], new[dst]
    by_a = np.argsort(a, kind="stable")
    a, b = a[by_a], b[by_a]
    edge_first = np.searchsorted(a, first)
    dist_sum = np.zeros(n, dtype=np.int64)
    small = (k >= 2) & (k <= _WORD)
    if small.any():
        keep = small[a]
        _small_sums(a[keep], b[keep], rank, k, dist_sum)
    for c in np.flatnonzero(size > _WORD):
        lo, hi, e_lo, e_hi = first[c], first[c + 1], edge_first[c], edge_first[c + 1]
        local_a, local_b = a[e_lo:e_hi] - lo, b[e_lo:e_hi] - lo
        size_c = int(hi - lo)
        passes = int(_EDGE_PER_MULTIPLY_ADD * (e_hi - e_lo) / size_c**2)
        sums = _dense_sums(size_c, local_a, local_b, passes) if passes >= 2 else None
        if sums is None:
            sums = _sparse_sums(size_c, local_a, local_b)
        dist_sum[lo:hi] = sums
    with np.errstate(invalid="ignore", divide="ignore"):
        c_new = ((k - 1) / (n - 1)) * (k - 1) / dist_sum.astype(float)
    out[members] = np.where(k > 1, c_new, 0.0)
    return out


def _small_sums(
    src: np.ndarray, dst: np.ndarray, rank: np.ndarray, k: np.ndarray, dist_sum: np.ndarray
) -> None:
    """Hop-distance sums of the vertices of components of 2-64 vertices (edges ``src`` ->
    ``dst`` in both directions, sorted by ``src``), written into ``dist_sum``.

    sum_v d(u, v) = sum over h >= 0 of the vertices farther than h hops from u."""
    starts = np.flatnonzero(np.r_[True, src[1:] != src[:-1]])
    verts = src[starts]  # every vertex of these components has a neighbour
    index = np.empty(len(rank), dtype=np.int64)
    index[verts] = np.arange(len(verts))
    nb = index[dst]
    reach = np.left_shift(np.uint64(1), rank[verts].astype(np.uint64))
    left = k[verts]
    total = np.zeros(len(verts), dtype=np.int64)
    while True:
        missing = left - _popcount(reach)
        if not missing.any():
            break
        total += missing
        reach = reach | np.bitwise_or.reduceat(reach[nb], starts)
    dist_sum[verts] = total


def _dense_sums(k: int, a: np.ndarray, b: np.ndarray, passes: int) -> np.ndarray | None:
    """Hop-distance sums in one connected component of ``k`` vertices (local edges ``a``
    -> ``b``, both directions): reach grown one hop per pass by a float32 matrix product
    of the rows not yet complete (0/1 entries: the counts are exact). None if more than
    ``passes`` products would be needed."""
    adj = np.zeros((k, k), dtype=np.float32)
    adj[a, b] = 1.0
    reach = adj > 0
    reach[np.arange(k), np.arange(k)] = True
    total = np.full(k, k - 1, dtype=np.int64)  # h = 0: all but the vertex itself
    rows = np.arange(k)
    while True:
        missing = k - reach.sum(axis=1)
        open_ = missing > 0
        if not open_.any():
            return total
        total[rows] += missing
        if passes == 0:
            return None
        passes -= 1
        rows, reach = rows[open_], reach[open_]
        reach |= (reach.astype(np.float32) @ adj) > 0


def _sparse_sums(k: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hop-distance sums in one connected component of ``k`` vertices (local edges ``a``
    -> ``b``), by scipy's breadth-first search from every vertex."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import shortest_path

    sub = csr_matrix((np.ones(len(a)), (a, b)), shape=(k, k))
    d = shortest_path(sub, unweighted=True, directed=True)
    return d.sum(axis=1).astype(np.int64)
