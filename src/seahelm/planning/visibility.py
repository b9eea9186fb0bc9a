"""Initial guess for the motion planner: the shortest path in the visibility graph.

The B-spline planner (report IV-A) is a non-convex program: started from a straight line that
cuts through an obstacle, IPOPT may settle on the wrong side of it or not at all. This module
gives it a polyline that already passes every obstacle on the side of the shortest way round.

Each convex obstacle is grown by the clearance: every edge line is moved outward by
``clearance_m * (1 + GROWTH_MARGIN)`` and the grown vertices are the intersections of
consecutive moved lines (the vertices pushed out along the bisector). The grown polygon
contains the Minkowski sum of the obstacle with a disc of radius ``clearance_m``. The nodes of
the visibility graph are the start, the goal and all grown vertices; an edge is kept when the
segment does not cross the interior of any grown polygon (running along an edge or through a
vertex is allowed), and Dijkstra's algorithm finds the shortest path from start to goal.

An endpoint inside a grown polygon: for segments from that endpoint the polygon is shrunk (its
edge lines moved back) until the endpoint lies on its boundary, so the path may leave the
polygon but never goes deeper into it than the endpoint already is. (An endpoint inside the
original obstacle likewise leaves it without going deeper.) When no path exists at all the
straight segment ``[start, goal]`` is returned.

For speed the graph is pruned without losing any shortest path: diagonals of a polygon, grown
vertices hidden inside another grown polygon and (when both endpoints are outside every grown
polygon) segments that are not tangent to the polygon at their vertex ends are dropped, and
segments are tested only against polygons whose bounding boxes they meet.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from seahelm.geometry import convex_hull

__all__ = [
    "GROWTH_MARGIN",
    "grow_polygon",
    "points_at_arc_length",
    "resample_polyline",
    "visibility_path",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

GROWTH_MARGIN = 0.01
"""Relative extra growth beyond the clearance, so paths along grown edges keep it strictly."""

_REL_EPS = 1e-9  # geometric tolerance relative to the coordinate scale (at least 1 m)


def _convex_hull(points: FloatArray, eps: float) -> FloatArray:
    """Counter-clockwise convex hull without vertices closer than ``eps`` to each other."""
    hull: list[list[float]] = convex_hull(points).tolist()
    kept: list[list[float]] = []
    for p in hull:
        if not kept or math.hypot(p[0] - kept[-1][0], p[1] - kept[-1][1]) > eps:
            kept.append(p)
    while len(kept) > 1 and math.hypot(kept[0][0] - kept[-1][0], kept[0][1] - kept[-1][1]) <= eps:
        kept.pop()
    return np.asarray(kept, dtype=np.float64).reshape(-1, 2)


def _prepare(polygon: FloatArray, eps: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Vertices (k, 2) counter-clockwise, outward unit normals (k, 2) of the edges
    vertex i -> i + 1, and offsets (k,) with normal . x <= offset inside.

    A degenerate polygon (a segment or a point) becomes a rectangle of zero width (and length),
    which grows into a proper rectangle.
    """
    hull = _convex_hull(polygon, eps)
    if len(hull) >= 3:
        edges = np.roll(hull, -1, axis=0) - hull
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        vertices = hull
    else:
        a = hull[0]
        b = hull[-1]
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length if length > 0.0 else np.array([1.0, 0.0])
        w = np.array([-u[1], u[0]])
        vertices = np.vstack([a, b, b, a])
        normals = np.vstack([-w, u, w, -u])
    offsets = np.einsum("kx,kx->k", normals, vertices)
    return vertices, normals, offsets


def _grown_vertices(vertices: FloatArray, normals: FloatArray, growth_m: float) -> FloatArray:
    """Intersections of consecutive edge lines each moved outward by growth_m."""
    previous = np.roll(normals, 1, axis=0)
    cos = np.einsum("kx,kx->k", previous, normals)
    push = (previous + normals) / np.maximum(1.0 + cos, 1e-12)[:, None]
    return np.asarray(vertices + growth_m * push, dtype=np.float64)


def _as_polygon(polygon: object) -> FloatArray | None:
    try:
        arr = np.asarray(polygon, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1 or not np.all(np.isfinite(arr)):
        return None
    return arr


def grow_polygon(polygon: np.ndarray, clearance_m: float) -> np.ndarray:
    """The polygon as :func:`visibility_path` grows it: (k, 2) vertices, counter-clockwise.

    The convex hull of the given vertices is grown by ``clearance_m * (1 + GROWTH_MARGIN)``
    along the edge normals (vertices pushed out along the bisector); the result contains the
    Minkowski sum of the polygon with a disc of radius ``clearance_m``. A segment or a point
    grows into a rectangle. Raises ValueError on a polygon that is not finite (k, 2).
    """
    arr = _as_polygon(polygon)
    if arr is None:
        raise ValueError("polygon must be a finite (k, 2) array")
    eps = _REL_EPS * max(1.0, float(np.abs(arr).max()))
    vertices, normals, _ = _prepare(arr, eps)
    growth = max(float(clearance_m), 0.0) * (1.0 + GROWTH_MARGIN)
    return _grown_vertices(vertices, normals, growth)


def _shortest_path(
    n: int, rows: NDArray[np.int64], cols: NDArray[np.int64], lengths: FloatArray
) -> list[int] | None:
    """Dijkstra from node 0 to node 1 over the undirected edges rows[i] - cols[i]."""
    # csgraph drops zero weights: a coincident pair of nodes gets a negligible positive length
    weights = np.maximum(lengths, 1e-300)
    graph = csr_matrix((weights, (rows, cols)), shape=(n, n))
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(float(dist[1])):
        return None
    path = [1]
    while path[-1] != 0 and len(path) <= n:
        path.append(int(pred[path[-1]]))
    if path[-1] != 0:
        return None
    return path[::-1]


@dataclass(frozen=True, slots=True)
class _Nodes:
    """Graph nodes ``xy`` (N, 2): start, goal, then each polygon's grown vertices. Per node:
    ``owner`` its polygon, ``local`` its index there, ``size_of`` that polygon's vertex count,
    ``prev_node``, ``next_node`` its neighbours there (start, goal: -1, -, 1, themselves)."""

    xy: FloatArray
    owner: IntArray
    local: IntArray
    size_of: IntArray
    prev_node: FloatArray
    next_node: FloatArray


def _stacked_polygons(
    prepared: Sequence[tuple[FloatArray, FloatArray, FloatArray]], growth: float
) -> tuple[FloatArray, FloatArray, list[FloatArray]]:
    """Edge normals (P, K, 2) and offsets (P, K) of the prepared polygons padded to K edges,
    and the vertices of each polygon grown by ``growth``."""
    count = len(prepared)
    k_max = max(len(v) for v, _, _ in prepared)
    normals = np.zeros((count, k_max, 2))
    offsets = np.full((count, k_max), np.inf)  # padding: a constraint that always holds
    grown: list[FloatArray] = []
    for i, (v, n, c) in enumerate(prepared):
        normals[i, : len(v)] = n
        offsets[i, : len(v)] = c
        grown.append(_grown_vertices(v, n, growth))
    return normals, offsets, grown


def _graph_nodes(nodes: FloatArray, grown: Sequence[FloatArray]) -> _Nodes:
    """The nodes ``[start, goal, *grown]`` (N, 2) with the polygon and neighbours of each."""
    sizes = np.array([len(g) for g in grown])
    owner = np.concatenate([[-1, -1], np.repeat(np.arange(len(grown)), sizes)])
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]]) + 2  # node index of each vertex 0
    local = np.arange(len(nodes)) - np.concatenate([[2, 2], np.repeat(first, sizes)])
    size_of = np.concatenate([[1, 1], np.repeat(sizes, sizes)])
    base = np.concatenate([[0, 0], np.repeat(first, sizes)])
    prev_node = nodes[base + (local - 1) % size_of]
    next_node = nodes[base + (local + 1) % size_of]
    return _Nodes(nodes, owner, local, size_of, prev_node, next_node)


def _alive_nodes(
    excess: FloatArray, owner: IntArray, growth: float, eps: float
) -> tuple[BoolArray, BoolArray]:
    """Polygons (P,) that hold the start or the goal, and nodes (N,) that may be on a path,
    from each node's excess (N, P) over each original polygon's edge lines."""
    inside_grown = excess < growth - eps
    # polygons that hold the start or the goal: shrunk for segments from there (_visible_edges)
    exempt = inside_grown[0] | inside_grown[1]
    # a grown vertex strictly inside another grown polygon is on no path
    hidden = inside_grown & (owner[:, None] != np.arange(excess.shape[1])[None]) & ~exempt[None]
    alive = ~hidden.any(axis=1)
    alive[:2] = True
    return exempt, alive


def _candidate_edges(
    graph: _Nodes, alive: BoolArray
) -> tuple[IntArray, IntArray, FloatArray, FloatArray]:
    """Segments node_i -> node_j (i < j) between alive nodes that are no diagonal of a polygon:
    i, j, delta = node_j - node_i and the lengths."""
    owner, local, size_of, nodes = graph.owner, graph.local, graph.size_of, graph.xy
    i_idx, j_idx = np.triu_indices(len(nodes), 1)
    keep = alive[i_idx] & alive[j_idx]
    # diagonals of one polygon always cross it; its edges run along its boundary
    same = (owner[i_idx] == owner[j_idx]) & (owner[i_idx] >= 0)
    gap = (local[j_idx] - local[i_idx]) % size_of[i_idx]
    keep &= ~same | (gap == 1) | (gap == size_of[i_idx] - 1)
    i_idx, j_idx = i_idx[keep], j_idx[keep]
    delta = nodes[j_idx] - nodes[i_idx]
    lengths = np.hypot(delta[:, 0], delta[:, 1])
    return i_idx, j_idx, delta, lengths


def _tangent_edges(
    graph: _Nodes,
    i_idx: IntArray,
    j_idx: IntArray,
    delta: FloatArray,
    lengths: FloatArray,
    eps: float,
) -> BoolArray:
    """Which segments are tangent to the polygon at each of their ends that is a grown vertex.

    A shortest path only bends at a vertex where both its segments are tangent to the polygon.
    Not so when an endpoint lies inside a grown polygon: segments from there see it shrunk, all
    others see it whole, and the path may bend anywhere round it; then nothing may be pruned.
    """
    nodes, prev_node, next_node = graph.xy, graph.prev_node, graph.next_node
    tangent = np.ones(len(i_idx), dtype=bool)
    for end, sign in ((i_idx, 1.0), (j_idx, -1.0)):
        d = sign * delta
        to_prev = prev_node[end] - nodes[end]
        to_next = next_node[end] - nodes[end]
        side_prev = d[:, 0] * to_prev[:, 1] - d[:, 1] * to_prev[:, 0]
        side_next = d[:, 0] * to_next[:, 1] - d[:, 1] * to_next[:, 0]
        tol = eps * lengths  # lenient: this only prunes, the crossing test decides
        cuts = (side_prev > tol) & (side_next < -tol) | (side_prev < -tol) & (side_next > tol)
        tangent &= (graph.owner[end] < 0) | ~cuts
    return tangent


def _visible_edges(
    nodes: FloatArray,
    grown: Sequence[FloatArray],
    proj: FloatArray,
    offsets: FloatArray,
    excess: FloatArray,
    i_idx: IntArray,
    j_idx: IntArray,
    growth: float,
    eps: float,
) -> BoolArray:
    """Which segments node_i -> node_j cross the interior of no grown polygon, from the nodes'
    projections ``proj`` (N, P, K) on the edge normals, the edge lines' ``offsets`` (P, K) and
    the nodes' ``excess`` (N, P) over them."""
    # broad phase: bounding boxes of segments and grown polygons
    lo_poly = np.array([g.min(axis=0) for g in grown]) - eps
    hi_poly = np.array([g.max(axis=0) for g in grown]) + eps
    lo_seg = np.minimum(nodes[i_idx], nodes[j_idx])
    hi_seg = np.maximum(nodes[i_idx], nodes[j_idx])
    overlap = (lo_seg[:, None, :] < hi_poly[None]) & (hi_seg[:, None, :] > lo_poly[None])
    e_c, p_c = np.nonzero(overlap.all(axis=2))

    # narrow phase (Liang-Barsky): the part s in [0, 1] of node_i + s delta strictly inside
    # every half-plane normal . x < offset + growth - eps; it crosses the interior when not empty
    growth_c = np.full(len(e_c), growth)
    ie, je = i_idx[e_c], j_idx[e_c]
    # for segments from an endpoint inside a grown polygon, shrink it to pass through the endpoint
    growth_c = np.where(ie == 0, np.minimum(growth_c, excess[0, p_c]), growth_c)
    to_goal = (ie == 1) | (je == 1)
    growth_c = np.where(to_goal, np.minimum(growth_c, excess[1, p_c]), growth_c)
    p0 = proj[ie, p_c]
    a = proj[je, p_c] - p0
    b = offsets[p_c] + (growth_c - eps)[:, None] - p0
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = b / a
        lower = np.where(a < 0.0, ratio, -np.inf).max(axis=1)
        upper = np.where(a > 0.0, ratio, np.inf).min(axis=1)
        never = ((a == 0.0) & ~(b > 0.0)).any(axis=1)
    crosses = (np.maximum(lower, 0.0) < np.minimum(upper, 1.0)) & ~never
    visible = np.ones(len(i_idx), dtype=bool)
    visible[e_c[crosses]] = False
    return visible


def _distinct_points(points: FloatArray, goal: FloatArray, eps_len: float) -> FloatArray:
    """The route's points without those within ``eps_len`` of the previous kept one; the first
    point stays and the last is exactly ``goal`` (a kept point within eps_len of it dropped)."""
    kept = [points[0]]
    for p in points[1:-1]:
        if float(np.hypot(*(p - kept[-1]))) > eps_len:
            kept.append(p)
    if len(kept) > 1 and float(np.hypot(*(goal - kept[-1]))) <= eps_len:
        kept.pop()
    kept.append(goal)
    return np.vstack(kept)


def visibility_path(
    start_world_m: np.ndarray,
    goal_world_m: np.ndarray,
    polygons: Sequence[np.ndarray],
    clearance_m: float,
) -> np.ndarray:
    """Shortest polyline (m, 2) from start to goal around the grown convex polygons.

    ``polygons``: convex polygons, each (k, 2) vertices counter-clockwise (the convex hull of
    the vertices is used, so order and duplicates do not matter; a polygon that is not a finite
    (k, 2) array is skipped). The first and last rows are exactly the start and the goal; no
    two consecutive rows coincide unless start and goal do (then the result is
    ``[start, goal]``). Returns the straight segment when no path exists, when an endpoint is
    not finite, or when ``clearance_m`` is infinite; a NaN or negative clearance counts as 0.
    Raises ValueError only when start or goal does not have exactly two elements.
    """
    start = np.asarray(start_world_m, dtype=np.float64).reshape(-1)
    goal = np.asarray(goal_world_m, dtype=np.float64).reshape(-1)
    if start.size != 2 or goal.size != 2:
        raise ValueError("start and goal must be points with two coordinates")
    straight = np.vstack([start, goal])
    clearance = float(clearance_m)
    if not np.all(np.isfinite(straight)) or clearance == math.inf:
        return straight
    clearance = clearance if clearance > 0.0 else 0.0  # also maps NaN to 0
    growth = clearance * (1.0 + GROWTH_MARGIN)

    arrays = [a for a in (_as_polygon(p) for p in polygons) if a is not None]
    if not arrays:
        return straight
    scale = max(1.0, float(np.abs(straight).max()), max(float(np.abs(a).max()) for a in arrays))
    eps = _REL_EPS * (scale + growth)
    eps_len = _REL_EPS * scale
    normals, offsets, grown = _stacked_polygons([_prepare(a, eps_len) for a in arrays], growth)
    nodes = np.vstack([start, goal, *grown])
    if not np.all(np.isfinite(nodes)):
        return straight
    graph = _graph_nodes(nodes, grown)

    # proj[i, p, k] = normal_pk . node_i; excess over each original polygon's edge lines
    proj = np.einsum("nx,pkx->npk", nodes, normals)
    with np.errstate(invalid="ignore"):
        excess = (proj - offsets[None]).max(axis=2)  # (N, P), negative inside
    exempt, alive = _alive_nodes(excess, graph.owner, growth, eps)
    i_idx, j_idx, delta, lengths = _candidate_edges(graph, alive)
    if not exempt.any():  # no endpoint inside a grown polygon: prune to tangent segments
        tangent = _tangent_edges(graph, i_idx, j_idx, delta, lengths, eps)
        i_idx, j_idx, lengths = i_idx[tangent], j_idx[tangent], lengths[tangent]
    visible = _visible_edges(nodes, grown, proj, offsets, excess, i_idx, j_idx, growth, eps)

    route = _shortest_path(len(nodes), i_idx[visible], j_idx[visible], lengths[visible])
    if route is None:
        return straight
    return _distinct_points(nodes[route], goal, eps_len)


def resample_polyline(polyline: np.ndarray, count: int) -> np.ndarray:
    """``count`` points (count, 2) equally spaced by arc length along the polyline.

    The first and last points of the polyline are kept exactly. A polyline of zero length gives
    ``count`` copies of its first point. Raises ValueError when ``count < 2`` or the polyline is
    not a finite, non-empty (m, 2) array.
    """
    pts = np.asarray(polyline, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0 or not np.all(np.isfinite(pts)):
        raise ValueError("polyline must be a finite, non-empty (m, 2) array")
    if count < 2:
        raise ValueError("count must be at least 2")
    seg = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    total = float(arc[-1])
    if not total > 0.0:
        return np.repeat(pts[:1], count, axis=0)
    out = points_at_arc_length(pts, np.linspace(0.0, total, count))
    out[0] = pts[0]
    out[-1] = pts[-1]
    return out


def points_at_arc_length(polyline: np.ndarray, arc_m: np.ndarray) -> np.ndarray:
    """The points (m, 2) at the arc lengths ``arc_m`` along the polyline (clamped to its ends)."""
    pts = np.asarray(polyline, dtype=np.float64)
    seg = np.hypot(*np.diff(pts, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.concatenate([[True], seg > 0.0])
    return np.column_stack(
        [np.interp(arc_m, arc[keep], pts[keep, 0]), np.interp(arc_m, arc[keep], pts[keep, 1])]
    )
