"""Open up slits that leave no room for a tab.

Where a template wraps around a vertex, the two sides of one seam can end up
as the two flanks of a narrow V on the same piece of paper: a tab on either
flank would lie on the other. Such seams are opened by cutting links of the
template's growth tree (greedily: each cut separates as many blocked pairs as
it can); each cut-off branch becomes a template of its own, numbered right
after the piece it hangs from, and the layout places it apart. Everything stays
a valid net: a branch of the growth tree is connected, and so is what remains.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..geometry import convex_apart, convex_hull, find_fit_angle
from ..unfold.net import Template


def split_templates(templates: list[Template], face_template: np.ndarray, blocked: list[tuple[int, int]]
                    ) -> list[Template] | None:
    """Split templates so the given same-template seams open up.

    Parameters
    ----------
    templates : templates in build order (each template's own frame)
    blocked : (face_a, face_b) pairs: the two faces of each tab-less seam whose sides lie on one template

    Returns the new template list, or None when nothing could be split.
    """
    by_template: dict[int, list[tuple[int, int]]] = {}
    for fa, fb in blocked:
        t = int(face_template[fa])
        if t == int(face_template[fb]):
            by_template.setdefault(t, []).append((fa, fb))
    if not by_template:
        return None
    out: list[Template] = []
    changed = False
    for t, tpl in enumerate(templates):
        pieces = _split_one(tpl, by_template.get(t, []))
        changed |= len(pieces) > 1
        out.extend(pieces)
    if not changed:
        return None
    return [Template(p.faces, p.points, p.parent, i, p.rotation) for i, p in enumerate(out)]


def _split_one(tpl: Template, pairs: list[tuple[int, int]]) -> list[Template]:
    """Cut the growth tree of one template until no pair shares a piece.

    Greedy multicut: each cut is the tree link that separates the most pairs still
    together, so one cut often opens several slits; on a tie the link that cuts off the
    smallest branch, the least change, which :func:`merge_small` can then glue onto a
    neighbour elsewhere.
    The pieces keep build order: the piece with the seed first, then each cut-off
    branch after the piece it hangs from."""
    if not pairs:
        return [tpl]
    tpl = growth_order(tpl)
    pos = {int(f): i for i, f in enumerate(tpl.faces.tolist())}
    pairs = [(pos[a], pos[b]) for a, b in pairs if a in pos and b in pos]
    parent = tpl.parent.tolist()
    k = len(parent)
    alive = [True] * k           # link from i to its parent still present
    for i in range(k):
        if parent[i] < 0:
            alive[i] = False
    # the tree path of every pair, once: a pair stays together until a link on its path is cut
    paths = [p for p in (_path_links(parent, alive, a, b) for a, b in pairs) if p]
    users: dict[int, list[int]] = {}
    for n, path in enumerate(paths):
        for c in path:
            users.setdefault(c, []).append(n)
    cuts = _greedy_cuts(paths, users, _subtree_sizes(parent, alive))
    if not cuts:
        return [tpl]
    for c in cuts:
        alive[c] = False
    root = _roots(parent, alive)
    # a piece comes after the piece it hangs from: roots higher in the tree first
    depth = [0] * k
    for i, p in enumerate(parent):
        if p >= 0:
            depth[i] = depth[p] + 1
    order = [r for r in range(k) if parent[r] < 0] + sorted(cuts, key=lambda c: depth[c])
    pieces = []
    root_of = np.array(root)
    for r in order:
        keep = root_of == r
        if keep.any():
            pieces.append(take_faces(tpl, keep))
    return pieces


def _greedy_cuts(paths: list[list[int]], users: dict[int, list[int]], size: list[int]) -> list[int]:
    """The links to cut, in order: each time the link on most paths still joined, on a tie the
    one with the smallest branch, then the one first in `users` (as ``max`` over the links in
    that order would pick).

    A heap of (count, size, position) kept lazily: counts only fall, so an entry's count is at
    least its link's; the top is re-filed with its true count until it holds it, and is then
    the one ``max`` would pick. No entry per decrement (paths on a big mesh are long).
    paths : the links on each pair's tree path; users : link -> the paths it is on"""
    count = {c: len(u) for c, u in users.items()}
    heap = [(-n, size[c], pos, c) for pos, (c, n) in enumerate(count.items())]
    heapq.heapify(heap)
    together = [True] * len(paths)
    cuts: list[int] = []
    while heap:
        n, s, pos, best = heap[0]
        now = count[best]
        if now <= 0:
            heapq.heappop(heap)
            continue
        if -n != now:
            heapq.heapreplace(heap, (-now, s, pos, best))
            continue
        heapq.heappop(heap)
        cuts.append(best)
        for p in users[best]:
            if together[p]:
                together[p] = False
                for c in paths[p]:
                    count[c] -= 1
    return cuts


def _breadth_first(n: int, starts, neighbours) -> list[int]:
    """Nodes 0..n-1 breadth-first: from each start not yet reached, in order, following
    `neighbours(v)` in the order it gives."""
    order: list[int] = []
    seen = [False] * n
    for r in starts:
        if seen[r]:
            continue
        seen[r] = True
        head = len(order)
        order.append(r)
        while head < len(order):
            v = order[head]
            head += 1
            for w in neighbours(v):
                if not seen[w]:
                    seen[w] = True
                    order.append(w)
    return order


def growth_order(tpl: Template) -> Template:
    """`tpl` with its faces reordered breadth-first from the root(s), so that every face's
    parent comes before it (nets from other sources need not keep that order)."""
    parent = tpl.parent.tolist()
    k = len(parent)
    if all(p < i for i, p in enumerate(parent)):
        return tpl
    children: list[list[int]] = [[] for _ in range(k)]
    roots = []
    for i, p in enumerate(parent):
        if 0 <= p < k:
            children[p].append(i)
        else:
            roots.append(i)
    # every face, even if the links do not reach it
    order = _breadth_first(k, roots + list(range(k)), children.__getitem__)
    new_pos = np.empty(k, np.int64)
    new_pos[np.asarray(order)] = np.arange(k)
    old_parent = tpl.parent[np.asarray(order)]
    par = np.where((old_parent >= 0) & (old_parent < k), new_pos[np.clip(old_parent, 0, k - 1)], -1)
    # a face reached only as a fresh start keeps no parent (cannot point forwards)
    par = np.where(par < np.arange(k), par, -1)
    return Template(tpl.faces[order], tpl.points[order], par, tpl.sheet, tpl.rotation)


def _roots(parent: list[int], alive: list[bool]) -> list[int]:
    """The root (a face whose link is cut, or the seed) above every face.

    Faces come in growth order, so every parent precedes its children."""
    root = list(range(len(parent)))
    for i, p in enumerate(parent):
        if alive[i]:
            root[i] = root[p]
    return root


def _path_links(parent: list[int], alive: list[bool], a: int, b: int) -> list[int]:
    """Links (named by their child face) on the tree path between a and b, if joined."""
    up_a = [a]
    while alive[up_a[-1]]:
        up_a.append(parent[up_a[-1]])
    seen = {v: i for i, v in enumerate(up_a)}
    links_b = []
    v = b
    while v not in seen:
        if not alive[v]:
            return []                     # a and b are already apart
        links_b.append(v)
        v = parent[v]
    return up_a[:seen[v]] + links_b


def _subtree_sizes(parent: list[int], alive: list[bool]) -> list[int]:
    size = [1] * len(parent)
    for i in range(len(parent) - 1, -1, -1):
        if alive[i]:
            size[parent[i]] += size[i]
    return size


def take_faces(tpl: Template, keep: np.ndarray) -> Template:
    """The faces of `tpl` where `keep`, with parent links renumbered (cut links become -1)."""
    new_pos = np.full(len(keep), -1, np.int64)
    new_pos[keep] = np.arange(int(keep.sum()))
    par = tpl.parent[keep]
    par = np.where(par >= 0, new_pos[np.maximum(par, 0)], -1)
    return Template(tpl.faces[keep], tpl.points[keep], par, tpl.sheet, tpl.rotation)


def _rigid(pa: np.ndarray, pb: np.ndarray, qa: np.ndarray, qb: np.ndarray):
    """Rotation R and translation t with R @ pa + t = qa and R @ pb along qb (no mirror)."""
    u = pb - pa
    v = qb - qa
    ang = np.arctan2(v[1], v[0]) - np.arctan2(u[1], u[0])
    c, s = np.cos(ang), np.sin(ang)
    rot = np.array([[c, -s], [s, c]])
    return rot, qa - rot @ pa


@dataclass(frozen=True)
class Join:
    """A small template glued onto a neighbour: its template's first face `seed` (its name while
    templates are renumbered) and the seam it joins across, as its face `face`'s side `side`."""

    seed: int
    face: int
    side: int


def merge_small(mesh, templates: list[Template], sheet, max_faces: int, eps: float,
                exclude: frozenset = frozenset(), refused: frozenset = frozenset(),
                also: frozenset = frozenset()) -> tuple[list[Template], list[Join]]:
    """Glue templates of at most `max_faces` faces back onto a neighbouring template.

    A small template joins a neighbour across one of its seams when, turned onto
    that seam, it overlaps none of the neighbour's faces and the two together
    still fit the sheet; it is then part of the neighbour (its faces appended in
    build order, joined to the neighbour's face across the seam). Its seams are
    tried longest first.

    Parameters
    ----------
    templates : in build order, each in its own frame
    exclude : faces (seeds of small templates) that must not be merged
    refused : :class:`Join` s not to try again (a caller found they close a slit or lose a tab)
    also : seeds of templates tried whatever their size (branches just split off)

    Returns the new template list and the joins made.
    """
    n = mesh.n_faces
    owner_arr = np.full(n, -1, np.int64)
    for i, t in enumerate(templates):
        owner_arr[t.faces] = i
    owner = owner_arr.tolist()           # plain ints: read face by face below
    pieces: list[Template | None] = list(templates)
    shapes = _Shapes(pieces)
    joins: list[Join] = []
    nb, nbs, side_length = mesh.neighbor, mesh.neighbor_side, mesh.side_length
    for i in range(len(pieces)):
        small = pieces[i]
        if small is None or int(small.faces[0]) in exclude:
            continue
        seed = int(small.faces[0])
        if len(small.faces) > max_faces and seed not in also:
            continue
        # candidate joins: (seams shared with that neighbour, edge length, own face position, side,
        # other face, other side); every seam shared beyond the one joined becomes a slit on the
        # merged template, so neighbours sharing fewest come first
        options = []
        shared: dict[int, int] = {}
        faces = small.faces
        nb_rows, nbs_rows, len_rows = nb[faces].tolist(), nbs[faces].tolist(), side_length[faces].tolist()
        for p, f in enumerate(faces.tolist()):
            for k in range(3):
                g = nb_rows[p][k]
                if g < 0:
                    continue
                og = owner[g]
                if og == i or og < 0 or pieces[og] is None:
                    continue
                shared[og] = shared.get(og, 0) + 1
                if not refused or Join(seed, f, k) not in refused:
                    options.append((-len_rows[p][k], p, k, g, nbs_rows[p][k]))
        ranked = sorted((shared[owner[g]], length, p, k, g, j) for length, p, k, g, j in options)
        for _, _, p, k, g, j in ranked:
            ti = owner[g]
            host = pieces[ti]
            if host is None:
                continue
            lo, hi, at = shapes.of(ti)
            gpos = at[g]
            # f's vertex k is g's vertex j+1, f's vertex k+1 is g's vertex j
            rot, off = _rigid(small.points[p, k], small.points[p, (k + 1) % 3],
                              host.points[gpos, (j + 1) % 3], host.points[gpos, j])
            moved = small.points @ rot.T + off                                 # (m, 3, 2)
            if not _apart(moved, host.points, eps, lo, hi):
                continue
            # whether points fit a rectangle turned any way depends on their hull alone
            if find_fit_angle(np.concatenate([shapes.hull(ti), moved.reshape(-1, 2)]), sheet.width,
                              sheet.height) is None:
                continue
            # the small template's tree, re-rooted at face p, hangs from the host's face g
            order, parent = _reroot(small.parent, p)
            base = len(host.faces)
            new_parent = np.array([gpos if q < 0 else base + q for q in parent], np.int64)
            pieces[ti] = Template(np.concatenate([host.faces, small.faces[order]]),
                                  np.concatenate([host.points, moved[order]]),
                                  np.concatenate([host.parent, new_parent]), host.sheet, host.rotation)
            for f in small.faces.tolist():
                owner[f] = ti
            pieces[i] = None
            shapes.forget(ti)
            joins.append(Join(seed, int(small.faces[p]), k))
            break
    out = [t for t in pieces if t is not None]
    return [Template(t.faces, t.points, t.parent, k, t.rotation) for k, t in enumerate(out)], joins


class _Shapes:
    """Per template (by index into a list that changes): its faces' boxes (n, 2) twice and each
    face's position, and apart from them its hull (h, 2) (asked only by joins that overlap
    nothing, most do not get that far), each computed when first asked until the template
    changes."""

    def __init__(self, pieces: list):
        self.pieces = pieces
        self.cache: dict[int, tuple] = {}
        self.hulls: dict[int, np.ndarray] = {}

    def of(self, ti: int) -> tuple[np.ndarray, np.ndarray, dict[int, int]]:
        got = self.cache.get(ti)
        if got is None:
            t = self.pieces[ti]
            got = (t.points.min(axis=1), t.points.max(axis=1), {f: q for q, f in enumerate(t.faces.tolist())})
            self.cache[ti] = got
        return got

    def hull(self, ti: int) -> np.ndarray:
        got = self.hulls.get(ti)
        if got is None:
            got = self.hulls[ti] = convex_hull(self.pieces[ti].points.reshape(-1, 2))
        return got

    def forget(self, ti: int) -> None:
        self.cache.pop(ti, None)
        self.hulls.pop(ti, None)


def _apart(a: np.ndarray, b: np.ndarray, eps: float, blo: np.ndarray | None = None,
           bhi: np.ndarray | None = None) -> bool:
    """Whether no triangle of a (m, 3, 2) overlaps one of b (n, 3, 2): the separating-axis test on
    the pairs whose bounding boxes meet (b's boxes (n, 2) given if known).

    b's faces are first kept only where their boxes meet the box around all of a (a necessary
    condition for meeting any one of a's): on a large template most are far away."""
    alo, ahi = a.min(axis=1), a.max(axis=1)
    if blo is None or bhi is None:
        blo, bhi = b.min(axis=1), b.max(axis=1)
    near = np.nonzero(((alo.min(axis=0) < bhi - eps) & (ahi.max(axis=0) > blo + eps)).all(axis=1))[0]
    if not len(near):
        return True
    blo, bhi = blo[near], bhi[near]
    meet = ((alo[:, None, :] < bhi[None, :, :] - eps) & (ahi[:, None, :] > blo[None, :, :] + eps)).all(axis=2)
    i, j = np.nonzero(meet)
    return bool(convex_apart(a[i], b[near[j]], eps).all()) if len(i) else True


def _reroot(parent: np.ndarray, root: int) -> tuple[list[int], list[int]]:
    """The tree of `parent` re-rooted at `root`: (face positions in a growth order, their parents
    as indices into that order, -1 for the root)."""
    k = len(parent)
    adj: list[list[int]] = [[] for _ in range(k)]
    for i, p in enumerate(parent.tolist()):
        if p >= 0:
            adj[i].append(p)
            adj[p].append(i)
    order = [root]
    where = {root: 0}
    par = [-1]
    head = 0
    while head < len(order):
        v = order[head]
        head += 1
        for w in adj[v]:
            if w not in where:
                where[w] = len(order)
                order.append(w)
                par.append(where[v])
    return order, par


def build_order(mesh, templates: list[Template]) -> list[Template]:
    """`templates` reordered so each one after the first shares a seam with an earlier one.

    Breadth-first over the templates' adjacency from the largest template (ties: the earlier),
    neighbours largest first: a person builds outwards from the biggest piece, every new
    piece glued onto the model so far. Templates of a part not reached start anew, largest first.
    """
    n_t = len(templates)
    owner = np.full(mesh.n_faces, -1, np.int64)
    for i, t in enumerate(templates):
        owner[t.faces] = i
    f, k = np.nonzero(mesh.neighbor >= 0)
    a, b = owner[f], owner[mesh.neighbor[f, k]]
    keep = (a != b) & (a >= 0) & (b >= 0)
    adj: list[set[int]] = [set() for _ in range(n_t)]
    for x, y in zip(a[keep].tolist(), b[keep].tolist()):
        adj[x].add(y)
    size = [len(t.faces) for t in templates]
    def largest_first(i: int) -> tuple[int, int]:
        return -size[i], i

    order = _breadth_first(n_t, sorted(range(n_t), key=largest_first),
                           lambda v: sorted(adj[v], key=largest_first))
    return [Template(templates[i].faces, templates[i].points, templates[i].parent, k, templates[i].rotation)
            for k, i in enumerate(order)]


@dataclass(frozen=True)
class Move:
    """One face moved to hang from another across a seam: `face` (a leaf of its template's
    growth tree) leaves its template and joins the template of `onto` across its side `side`,
    so that seam becomes a fold. `donor` is a face that stays in the template it left."""

    face: int
    side: int
    onto: int
    donor: int

    @property
    def key(self) -> tuple[int, int]:
        """(face, onto): the move whatever the templates are numbered."""
        return self.face, self.onto


#: the most faces moved across a seam at once (the face on the seam and what hangs from it)
MAX_BRANCH = 3


def leaf_moves(mesh, templates: list[Template], seams: list[tuple[int, int, int, int]], sheet, eps: float,
               min_seam: float = 0.0, refused: frozenset = frozenset()) -> tuple[list[Template], list[Move]]:
    """Turn seams into folds by moving a face across them, the smallest change there is.

    For each seam (face a, side ka, face b, side kb) — a seam that got no tab — face a moves to
    hang from b (or b from a), with the faces that hang from it in its template's growth tree
    when those are few (at most `MAX_BRANCH` in all), so what it leaves stays connected; when its
    template keeps other faces, and, turned onto the seam, the branch overlaps no face of its new
    template and that template still fits the sheet. A template takes part in one move per call,
    so the moves do not interfere. When a and b share a template the branch is re-hung there
    (the seam becomes a fold, the branch's old link a seam).

    min_seam : the shortest seam that carries a tab: a branch whose sides towards the template it
      leaves are shorter stays
    refused : :attr:`Move.key` s not to try again

    Returns the new templates (same count and order) and the moves made; the caller places the
    tabs and keeps what helped.
    """
    pieces = [growth_order(t) for t in templates]
    owner = np.full(mesh.n_faces, -1, np.int64)
    pos = np.full(mesh.n_faces, -1, np.int64)
    for i, t in enumerate(pieces):
        owner[t.faces] = i
        pos[t.faces] = np.arange(len(t.faces))
    busy: set[int] = set()
    moves: list[Move] = []
    for a, ka, b, kb in seams:
        for face, side, onto, other_side in ((a, ka, b, kb), (b, kb, a, ka)):
            src, dst = int(owner[face]), int(owner[onto])
            if src < 0 or dst < 0 or src in busy or dst in busy or (face, onto) in refused:
                continue
            tpl = pieces[src]
            branch = _branch(tpl.parent, int(pos[face]))
            if len(branch) > MAX_BRANCH or len(branch) >= len(tpl.faces):
                continue                           # too much to move, or its template would vanish
            moving = set(tpl.faces[branch].tolist())
            if onto in moving or _leaves_short_seam(mesh, owner, moving, src, face, side, min_seam):
                continue
            got = _hang(tpl, branch, side, pieces[dst] if src != dst else None, onto, other_side, sheet, eps)
            if got is None:
                continue
            rest, grown = got
            _apply_hang(pieces, owner, src, dst, rest, grown, pos)
            busy |= {src, dst}
            moves.append(Move(face, side, onto, int(rest.faces[0])))
            break
    return [Template(t.faces, t.points, t.parent, k, t.rotation) for k, t in enumerate(pieces)], moves


def _branch(parent: np.ndarray, p: int) -> list[int]:
    """Position p and every position below it in the growth tree `parent` (parents first)."""
    out, inside = [p], {p}
    for i in range(p + 1, len(parent)):
        if int(parent[i]) in inside:
            out.append(i)
            inside.add(i)
    return out


def _leaves_short_seam(mesh, owner: np.ndarray, faces: set[int], src: int, face: int, side: int,
                       min_seam: float) -> bool:
    """Whether moving `faces` out of template `src` (face's side `side` joining elsewhere) makes a
    seam shorter than `min_seam` of a side towards a face staying in src."""
    for x in faces:
        for k in range(3):
            y = int(mesh.neighbor[x, k])
            if y >= 0 and y not in faces and owner[y] == src and not (x == face and k == side) \
                    and mesh.side_length[x, k] < min_seam:
                return True
    return False


def _hang(tpl: Template, branch: list[int], side: int, host: Template | None, onto: int, other_side: int,
          sheet, eps: float) -> tuple[Template, Template] | None:
    """`tpl` less the faces at `branch` (its first the face on the seam, joined across its side
    `side`), and `host` (None: what is left of `tpl`) with them hung from its face `onto` across
    that face's side `other_side`; None where they overlap the host or it no longer fits the sheet."""
    keep = np.ones(len(tpl.faces), bool)
    keep[branch] = False
    rest = take_faces(tpl, keep)
    host = rest if host is None else host
    q = int(np.nonzero(host.faces == onto)[0][0])
    p = branch[0]
    # the face's vertex `side` is onto's vertex other_side+1, and the other way round
    rot, off = _rigid(tpl.points[p, side], tpl.points[p, (side + 1) % 3],
                      host.points[q, (other_side + 1) % 3], host.points[q, other_side])
    moved = tpl.points[branch] @ rot.T + off                                      # (m, 3, 2)
    if not _apart(moved, host.points, eps):
        return None
    if find_fit_angle(np.concatenate([host.points.reshape(-1, 2), moved.reshape(-1, 2)]),
                      sheet.width, sheet.height) is None:
        return None
    at = {b: len(host.faces) + n for n, b in enumerate(branch)}
    parent = [q] + [at[int(tpl.parent[b])] for b in branch[1:]]
    grown = Template(np.concatenate([host.faces, tpl.faces[branch]]), np.concatenate([host.points, moved]),
                     np.concatenate([host.parent, np.asarray(parent, np.int64)]), host.sheet, host.rotation)
    return rest, grown


def slit_moves(mesh, templates: list[Template], slits: list[tuple[int, int]], sheet, eps: float,
               min_seam: float = 0.0, refused: frozenset = frozenset()) -> tuple[list[Template], list[Move]]:
    """Open blocked slits by moving a face or two to a neighbouring template, instead of a split.

    For each slit (face a, face b: the two faces of a tab-less seam on one template), face a (or
    b) with the faces that hang from it (at most `MAX_BRANCH` in all, not the other face of the
    slit) leaves its template and hangs from a face of another template across one of its other
    sides, where it overlaps nothing there and that template still fits the sheet: the slit
    becomes a seam between two templates, whose sides can take a tab where the V could not, and
    the piece count stays. Where no other template borders the face, the branch is re-hung in its
    own template from another neighbour (across the slit itself, which then folds, or another
    side: the V moves elsewhere, where it may be wider). The template the branch left keeps its
    other faces (connected: a branch of its growth tree went). One move per template per call
    (they do not interfere).

    min_seam, refused : as :func:`leaf_moves`. Returns the new templates (same count and order)
    and the moves made; the caller places the tabs and keeps what helped.
    """
    pieces = list(templates)
    owner = np.full(mesh.n_faces, -1, np.int64)
    for i, t in enumerate(pieces):
        owner[t.faces] = i
    ordered: set[int] = set()                 # templates put in growth order (only those needed)
    busy: set[int] = set()
    moves: list[Move] = []
    for a, b in slits:
        done = False
        for face, other in ((a, b), (b, a)):
            src = int(owner[face])
            if src < 0 or src in busy or done:
                continue
            if src not in ordered:
                pieces[src] = growth_order(pieces[src])
                ordered.add(src)
            tpl = pieces[src]
            branch = _branch(tpl.parent, int(np.nonzero(tpl.faces == face)[0][0]))
            moving = set(tpl.faces[branch].tolist())
            if len(branch) > MAX_BRANCH or len(branch) >= len(tpl.faces) or other in moving:
                continue
            p = int(tpl.parent[branch[0]])
            hangs_from = int(tpl.faces[p]) if p >= 0 else -1
            for side in _hang_sides(mesh, owner, face, src, hangs_from):
                onto = int(mesh.neighbor[face, side])
                dst = int(owner[onto])
                if dst in busy or (face, onto) in refused or onto in moving:
                    continue
                if _leaves_short_seam(mesh, owner, moving, src, face, side, min_seam):
                    continue
                got = _hang(tpl, branch, side, pieces[dst] if dst != src else None, onto,
                            int(mesh.neighbor_side[face, side]), sheet, eps)
                if got is None:
                    continue
                rest, grown = got
                _apply_hang(pieces, owner, src, dst, rest, grown)
                busy |= {src, dst}
                moves.append(Move(face, side, onto, int(rest.faces[0])))
                done = True
                break
    return [Template(t.faces, t.points, t.parent, k, t.rotation) for k, t in enumerate(pieces)], moves


def _apply_hang(pieces: list, owner: np.ndarray, src: int, dst: int, rest: Template, grown: Template,
                pos: np.ndarray | None = None) -> None:
    """Put a hang's result (:func:`_hang`) in place: template `dst` becomes `grown`, `src` (when
    another template) what is left of it, `owner` (and `pos`, each face's index in its template)
    follow."""
    pieces[dst] = grown
    if src != dst:
        pieces[src] = rest
        owner[rest.faces] = src
        if pos is not None:
            pos[rest.faces] = np.arange(len(rest.faces))
    owner[grown.faces] = dst
    if pos is not None:
        pos[grown.faces] = np.arange(len(grown.faces))


def _hang_sides(mesh, owner: np.ndarray, face: int, src: int, hangs_from: int) -> list[int]:
    """The sides of `face` (in template `src`, hanging from face `hangs_from`) it can be hung from
    anew: across to another template first, then to another face of its own template."""
    other: list[int] = []
    same: list[int] = []
    for side in range(3):
        onto = int(mesh.neighbor[face, side])
        if onto < 0 or onto == hangs_from or owner[onto] < 0:
            continue
        (same if int(owner[onto]) == src else other).append(side)
    return other + same
