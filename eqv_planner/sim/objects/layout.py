"""The front of an object as a tree of splits, resolved into cells (rectangles in the y-z plane).

A family describes its front as nested `Split`s ending in `Leaf`s (a drawer, a door, a closed
fixed panel or an open niche). `resolve_cells` turns that into rectangles and the divider bands
between them. `choose_hinge` then picks, for each door, a hinge side whose swept volume stays
clear of every other moving part: because every part only moves in front of its own cell (or,
for a door, also across its hinge edge), disjoint y-z footprints mean no collision in 3-D.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIDES = ("left", "right", "bottom", "top")  # left = -y_O (the viewer's left when facing the front)


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle in the y-z plane of O."""

    y0: float
    y1: float
    z0: float
    z1: float

    @property
    def w(self) -> float:
        return self.y1 - self.y0

    @property
    def h(self) -> float:
        return self.z1 - self.z0

    @property
    def center(self) -> tuple[float, float]:
        return (self.y0 + self.y1) / 2, (self.z0 + self.z1) / 2

    def edge(self, side: str) -> float:
        return {"left": self.y0, "right": self.y1, "bottom": self.z0, "top": self.z1}[side]

    def moved(self, side: str, inward: float) -> Rect:
        """This rectangle with one edge moved `inward` (negative grows it)."""
        y0, y1, z0, z1 = self.y0, self.y1, self.z0, self.z1
        if side == "left":
            y0 += inward
        elif side == "right":
            y1 -= inward
        elif side == "bottom":
            z0 += inward
        else:
            z1 -= inward
        return Rect(y0, y1, z0, z1)

    def shrunk(self, d: float) -> Rect:
        return Rect(self.y0 + d, self.y1 - d, self.z0 + d, self.z1 - d)

    def overlaps(self, other: Rect, tol: float = 1e-9) -> bool:
        return (self.y0 < other.y1 - tol and other.y0 < self.y1 - tol
                and self.z0 < other.z1 - tol and other.z0 < self.z1 - tol)


def opposite(side: str) -> str:
    return {"left": "right", "right": "left", "bottom": "top", "top": "bottom"}[side]


@dataclass
class Leaf:
    """One cell of the front.

    kind: "drawer" | "door" | "panel" (closed, fixed) | "open" (fixed niche, nothing in front).
    hinges: for doors, hinge sides to try in order; None: `door_candidates` (outer side edges,
        `prefer` first; top/bottom flaps when `flaps`; then the inner edges).
    fallback: what a door becomes when no hinge side is clear ("drawer", "open" or "panel").
    knobs: decorative fixed knobs on a panel (they protrude, so doors must not sweep over them).
    shelves: fixed shelves in the cavity behind a door or an open niche (at most one per 25 cm).
    """

    kind: str
    hinges: tuple[str, ...] | None = None
    fallback: str = "drawer"
    knobs: int = 0
    shelves: int = 0
    prefer: str = "left"
    flaps: bool = False


@dataclass
class Split:
    """Children side by side along `axis` ("y": from -y to +y; "z": from bottom to top), sized in
    proportion to their weights."""

    axis: str
    children: list[tuple[float, Split | Leaf]]


@dataclass
class Cell:
    leaf: Leaf
    rect: Rect  # the cell, between separators (inset: the opening; overlay: the front's outline)
    on_boundary: dict[str, bool]  # which edges lie on the boundary of the front area
    order: int  # reading order: top to bottom, then left to right


@dataclass(frozen=True)
class Divider:
    axis: str  # the split axis: a "y" divider is a vertical panel at y = pos
    pos: float  # centre of the separator band
    span: Rect  # the node's rectangle it runs across


@dataclass
class Resolved:
    cells: list[Cell]
    dividers: list[Divider]
    panels: list[Rect]  # closed fixed fronts (one per all-panel subtree)


def all_panel(node: Split | Leaf) -> bool:
    if isinstance(node, Leaf):
        return node.kind == "panel"
    return all(all_panel(c) for _, c in node.children)


def resolve_cells(*, tree: Split | Leaf, area: Rect, sep: float) -> Resolved:
    """Cells of `tree` over `area`, separators `sep` wide between siblings."""
    out = Resolved([], [], [])
    _resolve(tree, area, area, sep, out)
    # Reading order (top row first, then left to right) for part ids.
    ranked = sorted(out.cells, key=lambda c: (-round(c.rect.z1, 6), round(c.rect.y0, 6)))
    for i, c in enumerate(ranked):
        c.order = i
    out.cells.sort(key=lambda c: c.order)
    return out


def _resolve(node, rect: Rect, area: Rect, sep: float, out: Resolved) -> None:
    if all_panel(node):
        out.panels.append(rect)
        if isinstance(node, Leaf):
            out.cells.append(Cell(node, rect, _boundary(rect, area), 0))
        return
    if isinstance(node, Leaf):
        out.cells.append(Cell(node, rect, _boundary(rect, area), 0))
        return
    lo, hi = (rect.y0, rect.y1) if node.axis == "y" else (rect.z0, rect.z1)
    weights = np.array([w for w, _ in node.children], float)
    n = len(weights)
    sizes = weights / weights.sum() * (hi - lo - (n - 1) * sep)
    start = lo
    for i, ((_, child), size) in enumerate(zip(node.children, sizes)):
        end = hi if i == n - 1 else start + size  # the last child absorbs rounding
        sub = Rect(start, end, rect.z0, rect.z1) if node.axis == "y" else Rect(
            rect.y0, rect.y1, start, end)
        _resolve(child, sub, area, sep, out)
        if i < n - 1:
            nxt = node.children[i + 1][1]
            if not (all_panel(child) and all_panel(nxt)):
                out.dividers.append(Divider(node.axis, end + sep / 2, rect))
        start = end + sep


def _boundary(rect: Rect, area: Rect) -> dict[str, bool]:
    return {s: abs(rect.edge(s) - area.edge(s)) < 1e-9 for s in SIDES}


def door_candidates(cell: Cell) -> tuple[str, ...]:
    """Hinge sides to try for a door cell, most natural first."""
    leaf = cell.leaf
    if leaf.hinges is not None:
        return leaf.hinges
    sides = [s for s in (leaf.prefer, opposite(leaf.prefer)) if cell.on_boundary[s]]
    r = cell.rect
    flap_like = r.h <= 0.6 and r.h <= 1.2 * r.w
    flaps = [s for s in ("top", "bottom") if leaf.flaps and flap_like and cell.on_boundary[s]]
    first = flaps + sides if flaps else sides
    return tuple(first + [s for s in ("left", "right") if s not in first])


# --- doors -----------------------------------------------------------------------------------

def hinge_axis(side: str) -> np.ndarray:
    """Joint axis (in O) for which +q swings the free edge out along +x_O."""
    return {"left": np.array([0.0, 0.0, -1.0]), "right": np.array([0.0, 0.0, 1.0]),
            "bottom": np.array([0.0, 1.0, 0.0]), "top": np.array([0.0, -1.0, 0.0])}[side]


def u_direction(side: str) -> np.ndarray:
    """Unit vector in O from the hinge edge toward the free edge."""
    return {"left": np.array([0.0, 1.0, 0.0]), "right": np.array([0.0, -1.0, 0.0]),
            "bottom": np.array([0.0, 0.0, 1.0]), "top": np.array([0.0, 0.0, -1.0])}[side]


def sweep_extremes(*, points_hinge: np.ndarray, side: str, upper: float, n: int = 181):
    """For door points (relative to the hinge point, in O), over q in [0, upper]:
    (thetas, crossing[theta], overshoot[theta]), where crossing is how far any point gets behind
    the hinge line (toward the neighbour across the hinge) and overshoot how far past the
    closed free edge's line it gets, both measured along u in the y-z plane.

    Opening by q turns (x, u) into (x cos q + u sin q, u cos q - x sin q).
    """
    ud = u_direction(side)
    x = points_hinge[:, 0]
    u = points_hinge @ ud
    th = np.linspace(0.0, upper, n)
    up = np.outer(np.cos(th), u) - np.outer(np.sin(th), x)  # (n, k)
    crossing = np.maximum.accumulate(np.max(-up, axis=1))
    overshoot = np.maximum.accumulate(np.max(up - u.max(), axis=1))
    return th, crossing, overshoot


def zone(*, front: Rect, side: str, depth: float) -> Rect:
    """The band beyond the hinge edge of `front` that a door sweeps over, `depth` deep."""
    e = front.edge(side)
    if side == "left":
        return Rect(e - depth, e, front.z0, front.z1)
    if side == "right":
        return Rect(e, e + depth, front.z0, front.z1)
    if side == "bottom":
        return Rect(front.y0, front.y1, e - depth, e)
    return Rect(front.y0, front.y1, e, e + depth)


def clear_distance(*, front: Rect, side: str, blockers: list[Rect]) -> float:
    """Distance from the hinge edge of `front` to the nearest blocker across it (inf if none;
    0 if one straddles the hinge line)."""
    beyond = zone(front=front, side=side, depth=np.inf)
    e = front.edge(side)
    sign = 1.0 if side in ("left", "bottom") else -1.0
    gaps = [max(0.0, sign * (e - b.edge(opposite(side)))) for b in blockers if beyond.overlaps(b)]
    return min(gaps, default=np.inf)
