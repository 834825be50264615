"""An independent global intersection analysis built on MeshLib's exact edge/triangle test.

MeshLib (PyPI `meshlib`) finds every mesh edge that passes through a triangle
(`findSelfCollidingEdgeTrisPrecise`, exact integer predicates with simulation of simplicity) and
orders them into contours (`orderSelfIntersectionContours`). From the edge/triangle crossings
alone this module rebuilds what `untangle analyze` reports, by the rules of the paper
(Wicke, Lanker and Gross, "Untangling Cloth With Boundaries": its kinds of paths):

- a triangle pair's segment ends at its crossings (edge of one through the other); a pair with
  a single crossing shares a vertex, which is its other end (a loop vertex);
- crossings chain the segments into world chains; along a chain the triangle holding the face
  side stays on its copy, the edge side moves across the edge to its other face;
- a chain is closed, or ends at a loop vertex, or at a boundary edge (the copy holding the edge is
  on the boundary there); the two ends decide the kinds;
- inside regions: a CLOSED, LL or BB path cuts the edges it crosses an odd number of times;
  walking the mesh's edges (not through its loop vertices), each cut edge changes the side; the
  smaller side is inside. II paths take their partner BB's region; BI have none. BLI: the
  paper's disc around the loop vertex, just large enough to hold the nearer end point.

Nothing here shares code with the Rust engine; it is a second implementation to compare against.
"""

from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass, field

import numpy as np


def load_obj(path):
    """Positions (float64), triangles (int), per-vertex uv (first corner's)."""
    vs, vts, fs, fts = [], [], [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                vs.append([float(x) for x in t[1:4]])
            elif t[0] == "vt":
                vts.append([float(x) for x in t[1:3]])
            elif t[0] == "f":
                c = [x.split("/") for x in t[1:]]
                if len(c) != 3:
                    raise ValueError(f"{path}: only triangles are supported")
                fs.append([int(x[0]) - 1 for x in c])
                fts.append([int(x[1]) - 1 if len(x) > 1 and x[1] else -1 for x in c])
    V = np.array(vs, dtype=np.float64)
    F = np.array(fs, dtype=np.int64)
    UV = np.full((len(V), 2), np.nan)
    if vts:
        VT = np.array(vts)
        for tri, tuv in zip(fs, fts):
            for v, u in zip(tri, tuv):
                if u >= 0 and np.isnan(UV[v, 0]):
                    UV[v] = VT[u]
    return V, F, UV


def meshlib_crossings(V, F):
    """(edge (a, b) with a < b, triangle) for every edge through a triangle, and the number of
    contours MeshLib orders them into."""
    import meshlib.mrmeshnumpy as mn
    import meshlib.mrmeshpy as mm

    mesh = mn.meshFromFacesVerts(F.astype(np.int32), V.astype(np.float64))
    if mesh.topology.numValidFaces() != len(F) or mesh.topology.numValidVerts() != len(V):
        raise RuntimeError("MeshLib changed the mesh's vertices or faces on loading")
    top = mesh.topology
    mp = mm.MeshPart(mesh)
    conv = mm.getVectorConverters(mp)
    ets = mm.findSelfCollidingEdgeTrisPrecise(mp, conv.toInt)
    out = []
    for x in ets:
        a, b = top.org(x.edge).get(), top.dest(x.edge).get()
        out.append(((min(a, b), max(a, b)), x.tri.get()))
    contours = mm.orderSelfIntersectionContours(top, ets)
    return out, len(contours)


@dataclass
class Path:
    kind: str
    split_from: str | None = None
    partner: int = -1
    loop_vertices: list = field(default_factory=list)
    boundary_ends: int = 0
    inside: frozenset | None = None
    # (chain index, copy) parts making up this parameter-domain path
    parts: list = field(default_factory=list)


class Oracle:
    def __init__(self, V, F, UV, crossings):
        self.V, self.F, self.UV = V, F, UV
        self.edge_faces = defaultdict(list)
        for t, tri in enumerate(F.tolist()):
            for k in range(3):
                a, b = tri[k], tri[(k + 1) % 3]
                self.edge_faces[(min(a, b), max(a, b))].append(t)
        self.crossings = crossings
        self.problems = []
        # Set when some inside region is not decided by the rules alone (a tie, or a path
        # that ties): then inside regions are not compared.
        self.uncertain = False
        self._segments()
        self._chains()
        self._paths()

    # -- segments -------------------------------------------------------------------------
    def _segments(self):
        seg = defaultdict(list)
        for e, t in self.crossings:
            for f in self.edge_faces[e]:
                if f == t:
                    continue
                seg[(min(f, t), max(f, t))].append(("E", e, t))
        self.seg = {}
        for pair, feats in seg.items():
            if len(feats) == 1:
                shared = set(self.F[pair[0]].tolist()) & set(self.F[pair[1]].tolist())
                if len(shared) != 1:
                    self.problems.append(f"pair {pair}: one crossing and {len(shared)} shared vertices")
                    continue
                feats = feats + [("V", shared.pop())]
            if len(feats) != 2:
                self.problems.append(f"pair {pair}: {len(feats)} end points")
                continue
            self.seg[pair] = feats
        self.by_feature = defaultdict(list)
        for pair, feats in self.seg.items():
            for ft in feats:
                if ft[0] == "E":
                    self.by_feature[(ft[1], ft[2])].append(pair)
        self.pairs = sorted(self.seg)

    # -- chains ---------------------------------------------------------------------------
    def _walk(self, start, via):
        """Segments from `start` leaving through feature `via`, with copy labels; returns
        (list of (pair, labels, feature_out)), end feature or None if it came back."""
        out = []
        pair, labels, ft = start, None, via
        while True:
            if ft[0] == "V":
                return out, ("V", ft[1])
            key = (ft[1], ft[2])
            others = [p for p in self.by_feature[key] if p != pair]
            if not others:
                return out, ("B", ft, pair)
            nxt = others[0]
            if nxt == start:
                return out, None
            out.append((nxt, ft))
            f_in = self.seg[nxt]
            ft = f_in[1] if f_in[0] == ft else f_in[0]
            pair = nxt

    def _chains(self):
        seen = set()
        self.chains = []
        for p in self.pairs:
            if p in seen:
                continue
            f0, f1 = self.seg[p]
            fwd, end1 = self._walk(p, f1)
            if end1 is None:
                order = [(p, None)] + fwd
                ends = []
                closed = True
            else:
                bwd, end0 = self._walk(p, f0)
                # order: reversed backward part, start, forward part; record connecting features
                order = [(q, None) for q, _ in reversed(bwd)] + [(p, None)] + fwd
                ends = [end0, end1]
                closed = False
            segs = [q for q, _ in order]
            for q in segs:
                seen.add(q)
            labels = self._labels(segs)
            self.chains.append({"segs": segs, "closed": closed, "ends": ends, "labels": labels})

    def _link(self, a, b):
        """The feature shared by consecutive segments a and b."""
        fa = [f for f in self.seg[a] if f[0] == "E"]
        fb = [f for f in self.seg[b] if f[0] == "E"]
        common = [f for f in fa if f in fb]
        return common[0]

    def _labels(self, segs):
        labels = [{segs[0][0]: 0, segs[0][1]: 1}]
        for a, b in zip(segs, segs[1:]):
            ft = self._link(a, b)
            e, t = ft[1], ft[2]
            la = labels[-1]
            f_old = a[0] if a[1] == t else a[1]
            f_new = b[0] if b[1] == t else b[1]
            labels.append({t: la[t], f_new: la[f_old]})
        return labels

    def _exchanges(self, chain):
        """Whether a closed chain's copies exchange after one turn."""
        segs = chain["segs"]
        if len(segs) < 2:
            return False
        a, b = segs[-1], segs[0]
        ft = self._link(a, b)
        t = ft[2]
        la = chain["labels"][-1]
        f_old = a[0] if a[1] == t else a[1]
        f_new = b[0] if b[1] == t else b[1]
        return chain["labels"][0][f_new] != la[f_old]

    def _end_copy(self, chain, end, at_start):
        """For a boundary end: the copy on the boundary (the one holding the edge)."""
        _, ft, pair = end
        i = 0 if at_start else len(chain["segs"]) - 1
        lab = chain["labels"][i]
        t = ft[2]
        f = pair[0] if pair[1] == t else pair[1]
        return lab[f]

    # -- paths ----------------------------------------------------------------------------
    def _paths(self):
        self.paths = []
        bli_at = defaultdict(list)
        for ci, ch in enumerate(self.chains):
            if ch["closed"]:
                if self._exchanges(ch):
                    # Following one copy once around the world loop lands on the other copy:
                    # one closed parameter-domain path, its own partner.
                    self.paths.append(Path("CLOSED", parts=[(ci, 0), (ci, 1)]))
                    self.paths[-1].partner = len(self.paths) - 1
                else:
                    self._pair(ci, "CLOSED", "CLOSED", None, 0, 0)
                continue
            (e0, e1) = ch["ends"]
            k0, k1 = e0[0], e1[0]
            if k0 == "V" and k1 == "V":
                if e0[1] == e1[1]:
                    self._pair(ci, "CLOSED", "CLOSED", "EIGHT", 0, 0, loops=[e0[1]])
                else:
                    self.paths.append(
                        Path("LL", loop_vertices=sorted([e0[1], e1[1]]), parts=[(ci, 0), (ci, 1)])
                    )
                    self.paths[-1].partner = len(self.paths) - 1
            elif k0 == "B" and k1 == "B":
                c0 = self._end_copy(ch, e0, True)
                c1 = self._end_copy(ch, e1, False)
                if c0 == c1:
                    self._pair(ci, "BB", "II", None, 2, 0, bcopy=c0)
                else:
                    a = Path("BI", boundary_ends=1, parts=[(ci, c0)])
                    b = Path("BI", boundary_ends=1, parts=[(ci, c1)])
                    self._add_pair(a, b)
            else:
                v = e0[1] if k0 == "V" else e1[1]
                bend = e1 if k0 == "V" else e0
                bc = self._end_copy(ch, bend, k1 == "V")
                bli_at[v].append((ci, bc))
        # CROSS (the engine's documented rule): exactly two BLI chains at one loop vertex are the
        # two halves of one CROSS path, whatever other chains end there.
        for v, items in bli_at.items():
            if len(items) == 2:
                (c0, b0), (c1, b1) = items
                bb = Path("BB", "CROSS", loop_vertices=[v], boundary_ends=2, parts=[(c0, b0), (c1, b1)])
                ii = Path("II", "CROSS", loop_vertices=[v], parts=[(c0, 1 - b0), (c1, 1 - b1)])
                self._add_pair(bb, ii)
            else:
                for ci, bc in items:
                    p = Path("BLI", loop_vertices=[v], boundary_ends=1, parts=[(ci, bc), (ci, 1 - bc)])
                    self.paths.append(p)
                    p.partner = len(self.paths) - 1
        for p in self.paths:
            p.inside = self._inside(p)
        for p in self.paths:
            if p.kind == "II":
                p.inside = self.paths[p.partner].inside

    def _pair(self, ci, ka, kb, split, ba, bb_, loops=None, bcopy=0):
        a = Path(ka, split, boundary_ends=ba, parts=[(ci, bcopy)], loop_vertices=list(loops or []))
        b = Path(kb, split, boundary_ends=bb_, parts=[(ci, 1 - bcopy)], loop_vertices=list(loops or []))
        self._add_pair(a, b)

    def _add_pair(self, a, b):
        ia = len(self.paths)
        a.partner, b.partner = ia + 1, ia
        self.paths += [a, b]

    def _cut(self, path):
        """The edges this path crosses an odd number of times (an edge crossed twice, in and out,
        separates nothing)."""
        cut, crossings = set(), set()
        for ci, copy in path.parts:
            ch = self.chains[ci]
            for pair, lab in zip(ch["segs"], ch["labels"]):
                for ft in self.seg[pair]:
                    if ft[0] != "E":
                        continue
                    e, t = ft[1], ft[2]
                    f = pair[0] if pair[1] == t else pair[1]
                    if lab[f] == copy:
                        crossings.add((e, t))
        # Each crossing (edge e through triangle t) is shared by the two segments it joins:
        # count it once.
        for e, _ in crossings:
            cut ^= {e}
        return cut

    def _end_uvs(self, path):
        """uv positions of a BLI path's two end points (boundary end and inside end)."""
        out = []
        for ci, copy in path.parts[:1]:
            ch = self.chains[ci]
            for end in ch["ends"]:
                if end[0] != "B":
                    continue
                _, ft, pair = end
                (a, b), t = ft[1], ft[2]
                P = self.V[self.F[t]]
                n = np.cross(P[1] - P[0], P[2] - P[0])
                da, db = np.dot(self.V[a] - P[0], n), np.dot(self.V[b] - P[0], n)
                s = da / (da - db)
                x = self.V[a] + s * (self.V[b] - self.V[a])
                out.append(self.UV[a] + s * (self.UV[b] - self.UV[a]))
                # the same point inside face t, by barycentric coordinates
                m = np.array([P[1] - P[0], P[2] - P[0]]).T
                l1, l2 = np.linalg.lstsq(m, x - P[0], rcond=None)[0]
                U = self.UV[self.F[t]]
                out.append(U[0] + l1 * (U[1] - U[0]) + l2 * (U[2] - U[0]))
        return out

    def _inside(self, path):
        if path.kind not in ("CLOSED", "LL", "BB", "BLI"):
            return None
        cut = self._cut(path)
        removed = set(path.loop_vertices)
        keep = None
        if path.kind == "BLI":
            v = path.loop_vertices[0]
            r = min(np.linalg.norm(u - self.UV[v]) for u in self._end_uvs(path))
            d = np.linalg.norm(self.UV - self.UV[v], axis=1)
            keep = set(np.nonzero(d < r)[0].tolist())
            self.bli_radius = r
        # Sides by parity: walking along mesh edges (not through the path's loop vertices),
        # every cut edge crossed changes the side. Starting from the ends of the cut edges, this
        # labels the whole piece of cloth the path lies on; a contradiction means the path does
        # not partition it.
        adj = defaultdict(list)
        for e in self.edge_faces:
            if e[0] in removed or e[1] in removed:
                continue
            if keep is not None and (e[0] not in keep or e[1] not in keep):
                continue
            flip = 1 if e in cut else 0
            adj[e[0]].append((e[1], flip))
            adj[e[1]].append((e[0], flip))
        side = {}
        consistent = True
        for e in sorted(cut):
            s0 = e[0]
            if s0 in removed or s0 in side or (keep is not None and s0 not in keep):
                continue
            side[s0] = 0
            dq = deque([s0])
            while dq:
                x = dq.popleft()
                for y, flip in adj[x]:
                    want = side[x] ^ flip
                    if y not in side:
                        side[y] = want
                        dq.append(y)
                    elif side[y] != want:
                        consistent = False
        if not side or not consistent:
            # Nothing cut, or the sides meet: the path does not partition; no region.
            return frozenset()
        a = [v for v, k in side.items() if k == 0]
        b = [v for v, k in side.items() if k == 1]
        if len(a) == len(b):
            # The engine breaks ties by vertex numbers; not an independent fact to compare.
            self.problems.append(f"{path.kind} path: both sides have {len(a)} vertices (tie)")
            self.uncertain |= path.kind != "BLI"
            return None
        return frozenset(a if len(a) < len(b) else b)

    # -- summaries ------------------------------------------------------------------------
    def world_chain_count(self):
        return len(self.chains)

    def signature(self):
        """Sorted (kind, split_from, inside vertices) of every path; inside left empty for BLI
        (the disc rule is the engine's choice) and BI (none)."""
        out = []
        for p in self.paths:
            keep = p.kind in ("CLOSED", "LL", "BB", "II") and p.inside is not None
            out.append((p.kind, p.split_from or "", tuple(sorted(p.inside)) if keep else ()))
        return sorted(out)


def untangle_signature(report):
    """The same signature from `untangle analyze --json` output (BLI and BI regions dropped,
    as the oracle does not reproduce the BLI disc and BI has none)."""
    out = []
    for p in report["paths"]:
        inside = tuple(sorted(p["inside_vertices"])) if p["kind"] in ("CLOSED", "LL", "BB", "II") else ()
        out.append((p["kind"], p["split_from"] or "", inside))
    return sorted(out)


def untangle_world_chains(report):
    """World chains implied by a report: a partner pair is one chain (two for a CROSS, which
    is two chains through one loop vertex), a self-partnered path one."""
    n = 0
    for p in report["paths"]:
        if p["partner"] == p["id"]:
            n += 1
        elif p["id"] < p["partner"]:
            n += 2 if p["split_from"] == "CROSS" else 1
    return n
