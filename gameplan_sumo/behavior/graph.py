"""The traffic graph of one step: neighbour pairs (a k-d tree) and closeness centrality.

Closeness needs every vertex's sum of hop distances within its component. Its cost is
bounded by component sizes, never by the number of vehicles times the number of
components: vertices are grouped by component once (one sort), and each component's
distances are found on its own edges only:

- a graph of a few edges (a junction's approaches), in plain Python: the same sums as
  below, without numpy's and scipy's per-call costs, which dominate there;
- components of up to 64 vertices, all at once: each vertex's reach is a 64-bit set
  (bit = the vertex's rank in its component), grown one hop per pass by OR-ing the
  neighbours' sets; work per pass is proportional to the edges, passes to the largest
  eccentricity (beside a component of more than 16, those of up to 8 are a lot of their
  own, so pairs and triples are not carried through a queue's passes);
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
#: Where a small component has more than twice this many vertices, the bit sets of the
#: components up to this size are grown apart from those of the larger ones.
_FEW_HOPS_SIZE = 8
#: A breadth-first search step along one edge costs about as much as this many float32
#: multiply-adds in a matrix product (scipy's BFS against numpy's BLAS, 2-core machine).
#: A large component is searched by matrix products while they cost less than BFS from
#: every vertex would (dense, few hops), else by BFS (queues: few edges, many hops).
_EDGE_PER_MULTIPLY_ADD = 150.0
#: Graphs of at most this many edges whose distance passes cost at most this many vertex
#: and edge visits are done in plain Python (cheaper there than numpy's per-call costs).
_FEW_EDGES = 128
_FEW_WORK = 4000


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
    few = _few_sums(pairs.tolist()) if len(pairs) <= _FEW_EDGES else None
    if few is None:
        verts, k, dist_sum = _component_sums(n, pairs)
    else:
        verts, k, dist_sum = (np.array(column, dtype=np.int64) for column in few)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = ((k - 1) / (n - 1)) * (k - 1) / dist_sum.astype(float)
    out[verts] = np.where(k > 1, c, 0.0)
    return out


def _few_sums(pairs: list[list[int]]) -> tuple[list[int], list[int], list[int]] | None:
    """Component size and hop-distance sum of every vertex with a neighbour, for a graph of
    a few edges, in plain Python (numpy's per-call cost dominates there): components by
    breadth-first search, then each vertex's reach as a Python-int bit set grown one hop per
    pass, as :func:`_small_sums` does. None (nothing more computed) if the passes could cost
    more than ``_FEW_WORK`` vertex and edge visits (a component's passes are at most twice
    the eccentricity of the vertex its search started from, and fewer than its size)."""
    local: dict[int, int] = {}
    nb: list[list[int]] = []
    for a, b in pairs:
        ia = local.get(a)
        if ia is None:
            ia = local[a] = len(nb)
            nb.append([])
        ib = local.get(b)
        if ib is None:
            ib = local[b] = len(nb)
            nb.append([])
        nb[ia].append(ib)
        nb[ib].append(ia)
    k = [0] * len(nb)
    total = [0] * len(nb)
    reach = [1 << u for u in range(len(nb))]
    work = 0
    for start in range(len(nb)):
        if k[start]:
            continue
        comp, frontier, hops, degrees = [start], [start], 0, 0
        k[start] = -1
        while frontier:
            reached = []
            for u in frontier:
                degrees += len(nb[u])
                for w in nb[u]:
                    if not k[w]:
                        k[w] = -1
                        reached.append(w)
            if reached:
                hops += 1
                comp += reached
            frontier = reached
        size = len(comp)
        for u in comp:
            k[u] = size
        if size == 2:
            total[comp[0]] = total[comp[1]] = 1
            continue
        work += (size + degrees) * (min(size - 1, 2 * hops) + 1)
        if work > _FEW_WORK:
            return None
        open_ = comp
        while open_:
            still = []
            for u in open_:
                missing = size - reach[u].bit_count()
                if missing:
                    total[u] += missing
                    still.append(u)
            grown = []
            for u in still:  # every set grows from the sets of the pass before
                r = reach[u]
                for w in nb[u]:
                    r |= reach[w]
                grown.append(r)
            for u, r in zip(still, grown, strict=True):
                reach[u] = r
            open_ = still
    return list(local), k, total


def _component_sums(n: int, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every vertex (renumbered component by component), its component's size and its
    hop-distance sum, by numpy and scipy."""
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
    # small components in two lots where some need many more passes than most, so the
    # smallest are not carried through the largest one's passes: the cost is bounded by
    # each vertex's own component size
    small = size[(size >= 2) & (size <= _WORD)]
    if len(small):
        split = int(small.max()) > 2 * _FEW_HOPS_SIZE
        lots = ((2, _FEW_HOPS_SIZE), (_FEW_HOPS_SIZE + 1, _WORD)) if split else ((2, _WORD),)
        for lo, hi in lots:
            lot = (k >= lo) & (k <= hi)
            if lot.any():
                keep = lot[a]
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
    return members, k, dist_sum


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
