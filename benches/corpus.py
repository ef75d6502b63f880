"""A corpus of realistic tool paths for the paper's 4-DOF arm (``ct.Robot.paper_arm()``), for
benches and tests: ``corpus(quick=False) -> [(category, name, points (N, 3) mm)]``.

Categories (all deterministic; z = 0, pen down, like the reference path):

- reference: ``ct.reference_path()``.
- text: words set in Hershey stroke fonts (package ``hershey-fonts``), 24-55 mm letter height;
  strokes that meet end to start (a script font's joined letters) are one path, the longest
  few of each word are kept, nothing of the pen-up travel.
- drawing: the longest strokes of the pen-plotter G-code files in ``shared/paths/drawings``
  (beside the checkout, or ``$COBOTRAJ_SHARED``); each drawing scaled into a 180 mm box.
- sketch: jagged hand-sketch-like random walks, segments of 0.3-5 mm.
- cam: CAM-style contours: lines as their end points only, arcs linearised at a chordal error
  of 0.01 mm (rounded rectangles, a slot, a zig-zag pocket, a line-arc-line profile).
- star: five- and seven-point stars.
- spiral: Archimedean spirals.
- reach: paths near the edge of the workspace: right-angle corners at 95 % of the outer reach,
  an arc at 97 %, a radial line to 98 %, corners near the inner (joint-range) boundary.
- short: strokes of 2-5 points.
- line: a 233 mm straight line (two points, and sampled every 1.6 mm).
- rounding: a star, a rounded rectangle and a slot with the short steps exports leave
  (1e-4 and 3e-3 mm), which the planner absorbs within the tolerance.

Each path is checked with ``robot.ik``; one that fails is shrunk about the workspace centre
(x, y) = (330, 0) mm, or dropped, with a note on stderr. Consecutive points closer than
``MIN_STEP_MM`` are merged, except in "rounding". Optional packages and cobotraj are imported inside the functions,
so importing this module costs numpy only.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import numpy as np

CENTRE = np.array([330.0, 0.0])  # mm: the middle of the reference path's working area
MIN_STEP_MM = 0.01
SPACING_MM = 1.6  # point spacing of sampled (non-CAM) paths, as in the reference path
CHORD_ERROR_MM = 0.01
DRAWING_BOX_MM = 180.0
SHARED = Path(os.environ.get("COBOTRAJ_SHARED", Path(__file__).resolve().parents[2] / "shared"))
DRAWINGS = SHARED / "paths" / "drawings"
QUICK_PER_CATEGORY = {"short": 2, "cam": 2}  # others: 1


# ---------------------------------------------------------------------------- geometry
def _lift(xy) -> np.ndarray:
    """2-D points (mm) to 3-D at z = 0."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    return np.c_[xy, np.zeros(len(xy))]


def dedupe(points: np.ndarray, min_step: float = MIN_STEP_MM) -> np.ndarray:
    """Drop every point closer than `min_step` to the last one kept."""
    keep = [0]
    for i in range(1, len(points)):
        if np.linalg.norm(points[i] - points[keep[-1]]) >= min_step:
            keep.append(i)
    return points[keep]


def sampled(vertices, spacing: float = SPACING_MM, closed: bool = False) -> np.ndarray:
    """The polyline through `vertices` with points about `spacing` apart on every edge."""
    v = np.asarray(vertices, float)
    if closed:
        v = np.vstack([v, v[:1]])
    parts = []
    for a, b in zip(v[:-1], v[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        parts.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(parts + [v[-1:]])


def _arc(c, r: float, th0: float, th1: float, spacing: float | None = None) -> np.ndarray:
    """Arc points from th0 (excluded) to th1 (included), `spacing` mm apart or (None) as chords
    within CHORD_ERROR_MM."""
    step = 2.0 * np.arccos(max(-1.0, 1.0 - CHORD_ERROR_MM / r)) if spacing is None else spacing / r
    n = max(1, int(np.ceil(abs(th1 - th0) / step)))
    th = th0 + (th1 - th0) * np.arange(1, n + 1) / n
    return np.c_[c[0] + r * np.cos(th), c[1] + r * np.sin(th)]


class _Contour:
    """A CAM contour as a post-processor writes it: G1 lines as their end points, G2/G3 arcs
    as chords within CHORD_ERROR_MM."""

    def __init__(self, start):
        self.pts = [np.asarray(start, float)]

    def line(self, end) -> _Contour:
        self.pts.append(np.asarray(end, float))
        return self

    def arc(self, centre, sweep: float) -> _Contour:
        """Arc about `centre` from the current point, `sweep` rad (> 0 anticlockwise)."""
        c = np.asarray(centre, float)
        d = self.pts[-1] - c
        th0 = np.arctan2(d[1], d[0])
        self.pts.extend(_arc(c, float(np.hypot(*d)), th0, th0 + sweep))
        return self

    def xy(self) -> np.ndarray:
        return np.array(self.pts)


def _rotate(xy: np.ndarray, angle: float, about=CENTRE) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return (np.asarray(xy) - about) @ np.array([[c, s], [-s, c]]) + about


def _fit_box(strokes: list[np.ndarray], size: float | None = None, centre=CENTRE) -> list[np.ndarray]:
    """Move 2-D strokes together so that their bounding box's middle is at `centre`, scaled so
    that its longer side is `size` (None: unscaled)."""
    allp = np.vstack(strokes)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    k = 1.0 if size is None else size / max(hi - lo)
    return [(s - (lo + hi) / 2) * k + centre for s in strokes]


def _length(xy: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())


# ---------------------------------------------------------------------------- categories
def _reference():
    import cobotraj as ct

    return [("reference", np.asarray(ct.reference_path(), float))]


# (font, word, letter height mm, line's y offset mm, strokes kept): a script font (joined
# letters), a single-stroke sans, a serif with many short strokes, a smaller script line.
TEXT = (("scripts", "hello", 40.0, 100.0, 3), ("futural", "ROBOT", 30.0, 35.0, 3),
        ("timesr", "Plan", 55.0, -35.0, 3), ("scripts", "cobotraj", 24.0, -100.0, 3))


def _text():
    try:
        from HersheyFonts import HersheyFonts
    except ImportError:
        print("corpus: text skipped: the Hershey font package is missing (pip install hershey-fonts)",
              file=sys.stderr)
        return []
    out = []
    for font_name, word, height, dy, keep in TEXT:
        font = HersheyFonts()
        font.load_default_font(font_name)
        opts = font.render_options
        unit = height / (opts["base_line"] - opts["cap_line"])  # mm per font unit
        strokes: list[np.ndarray] = []
        for s in font.strokes_for_text(word):
            s = np.array(s, float) * [unit, -unit]  # font y points down
            if strokes and np.linalg.norm(s[0] - strokes[-1][-1]) < 1e-9:
                strokes[-1] = np.vstack([strokes[-1], s[1:]])  # the pen stays down
            else:
                strokes.append(s)
        strokes = _fit_box(strokes, centre=CENTRE + (0.0, dy))
        best = sorted(range(len(strokes)), key=lambda i: -_length(strokes[i]))[:keep]
        out += [(f"{font_name}:{word}#{i}", _lift(strokes[i])) for i in sorted(best)]
    return out


def read_gcode(path: Path) -> list[np.ndarray]:
    """The pen-down strokes of a plotter G-code file (Inkscape's "unicorn" export: ``M300 S30``
    pen down, ``M300 S50`` up, ``G0``/``G1 X.. Y..`` moves in mm). A stroke starts at the last
    point before the pen went down; a pen-down run of one point is no stroke."""
    strokes, here, current = [], np.zeros(2), None
    for raw in path.read_text().splitlines():
        line = re.sub(r"\(.*?\)|;.*", "", raw).strip().upper()
        if not line:
            continue
        word = line.split()[0]
        if word == "M300":
            s = re.search(r"S([-+.\d]+)", line)
            down = s is not None and float(s.group(1)) < 40.0  # 30: down; 50 (up), 255 (servo off)
            if down and current is None:
                current = [here.copy()]
            elif not down and current is not None:
                if len(current) > 1:
                    strokes.append(np.array(current))
                current = None
        elif word in ("G0", "G00", "G1", "G01"):
            for axis, value in re.findall(r"([XY])([-+.\d]+)", line):
                here["XY".index(axis)] = float(value)
            if current is not None:
                current.append(here.copy())
    if current is not None and len(current) > 1:
        strokes.append(np.array(current))
    return strokes


DRAWING_STROKES = 4  # longest distinct strokes kept per drawing
SAME_STROKE = 0.5  # drawing units (mm): a stroke this close to a longer one is a re-draw of it


def _near(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Is every vertex of each stroke within `tol` of a vertex of the other?"""
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return bool(d.min(axis=1).max() <= tol and d.min(axis=0).max() <= tol)


def _drawing():
    files = sorted(DRAWINGS.glob("*.gcode")) if DRAWINGS.is_dir() else []
    if not files:
        print(f"corpus: drawing skipped: no G-code in {DRAWINGS}", file=sys.stderr)
    out = []
    for f in files:
        strokes = read_gcode(f)
        if not strokes:
            continue
        # The files draw some strokes twice (the signature whole, nested squares 0.17 mm apart).
        best: list[int] = []
        for i in sorted(range(len(strokes)), key=lambda i: -_length(strokes[i])):
            if len(best) < DRAWING_STROKES and not any(_near(strokes[i], strokes[j], SAME_STROKE) for j in best):
                best.append(i)
        strokes = _fit_box(strokes, DRAWING_BOX_MM)
        out += [(f"{f.stem}#{i}", _lift(strokes[i])) for i in sorted(best)]
    return out


def _sketch():
    """Random walks: heading drifts (and sometimes jumps, a hand changing its mind), segment
    lengths uneven in 0.3-5 mm, hand tremor on every point; kept within 110 mm of the centre by
    turning back towards it."""
    out = []
    for seed, n in ((1, 150), (2, 300), (3, 500), (4, 800)):
        rng = np.random.default_rng(seed)
        p, heading, pts = CENTRE + rng.uniform(-40, 40, 2), rng.uniform(0, 2 * np.pi), []
        for _ in range(n):
            pts.append(p + rng.normal(0.0, 0.08, 2))
            heading += rng.normal(0.0, 0.25)
            if rng.random() < 0.06:
                heading += rng.uniform(-2.6, 2.6)
            d = p - CENTRE
            if np.hypot(*d) > 110.0:
                heading = np.arctan2(-d[1], -d[0]) + rng.normal(0.0, 0.4)
            p = p + rng.uniform(0.3, 5.0) * np.array([np.cos(heading), np.sin(heading)])
        out.append((f"walk{seed}", _lift(np.array(pts))))
    return out


def _cam():
    cx, cy = CENTRE
    pi = np.pi

    def rounded_rect(w, h, r):
        x0, x1, y0, y1 = cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2
        c = _Contour((x0 + r, y0)).line((x1 - r, y0)).arc((x1 - r, y0 + r), pi / 2)
        c.line((x1, y1 - r)).arc((x1 - r, y1 - r), pi / 2).line((x0 + r, y1))
        return c.arc((x0 + r, y1 - r), pi / 2).line((x0, y0 + r)).arc((x0 + r, y0 + r), pi / 2).xy()

    def slot(length, width, angle):
        r, half = width / 2, length / 2 - width / 2
        c = _Contour((cx - half, cy - r)).line((cx + half, cy - r)).arc((cx + half, cy), pi)
        return _rotate(c.line((cx - half, cy + r)).arc((cx - half, cy), pi).xy(), angle)

    def pocket(w, h, stepover):
        """Zig-zag (raster) clearing of a w x h rectangle: sharp 90 degree turns."""
        ys = np.arange(cy - h / 2, cy + h / 2 + 1e-9, stepover)
        pts = []
        for k, y in enumerate(ys):
            xs = (cx - w / 2, cx + w / 2) if k % 2 == 0 else (cx + w / 2, cx - w / 2)
            pts += [(xs[0], y), (xs[1], y)]
        return np.array(pts)

    def profile():
        """Line, tangent arc, line, reversing arc (S-bend), line."""
        c = _Contour((cx - 90, cy - 70)).line((cx + 10, cy - 70)).arc((cx + 10, cy - 30), pi / 2)
        c.line((cx + 50, cy + 10)).arc((cx + 70, cy + 10), -pi / 2)
        return c.line((cx + 70, cy + 80)).xy()

    def line_arc_line():
        return _Contour((cx - 80, cy - 40)).line((cx, cy - 40)).arc((cx, cy), pi).line((cx - 80, cy + 40)).xy()

    return [("line_arc_line", _lift(line_arc_line())),
            ("rounded_rect_r12", _lift(rounded_rect(160.0, 100.0, 12.0))),
            ("rounded_rect_r40", _lift(rounded_rect(200.0, 150.0, 40.0))),
            ("slot_30deg", _lift(slot(140.0, 30.0, pi / 6))),
            ("pocket_zigzag", _lift(pocket(120.0, 80.0, 5.0))),
            ("profile_s_bend", _lift(profile()))]


def _star_xy(r_out: float, r_in: float, spikes: int) -> np.ndarray:
    th = np.pi / 2 + np.pi * np.arange(2 * spikes) / spikes
    rad = np.where(np.arange(2 * spikes) % 2 == 0, r_out, r_in)
    return CENTRE + np.c_[rad * np.cos(th), rad * np.sin(th)]


def _star():
    return [("star5", _lift(sampled(_star_xy(120.0, 48.0, 5), closed=True))),
            ("star7", _lift(sampled(_star_xy(110.0, 60.0, 7), closed=True))),
            ("star5_vertices", _lift(sampled(_star_xy(100.0, 40.0, 5), np.inf, closed=True)))]


def _spiral_xy(r0: float, r1: float, turns: float, spacing: float) -> np.ndarray:
    """r = r0 + (r1 - r0) theta / (2 pi turns), resampled at equal arc length."""
    th = np.linspace(0.0, 2 * np.pi * turns, 40001)
    rr = r0 + (r1 - r0) * th / th[-1]
    xy = CENTRE + np.c_[rr * np.cos(th), rr * np.sin(th)]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
    si = np.linspace(0.0, s[-1], int(np.ceil(s[-1] / spacing)) + 1)
    return np.c_[np.interp(si, s, xy[:, 0]), np.interp(si, s, xy[:, 1])]


def _spiral():
    return [("archimedean_20_130", _lift(_spiral_xy(20.0, 130.0, 4.0, SPACING_MM))),
            ("archimedean_tight_5_60", _lift(_spiral_xy(5.0, 60.0, 6.0, 0.8)))]


def reach_radii(robot) -> tuple[float, float]:
    """(inner, outer) radius (mm) of the workspace along +x at z = 0, where the IK starts to
    fail (joint range inside, singularity guard outside), by bisection."""
    import cobotraj as ct

    def ok(x):
        try:
            robot.ik(np.array([[x, 0.0, 0.0]]))
            return True
        except ct.PlanningError:
            return False

    def edge(good, bad):
        for _ in range(40):
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if ok(mid) else (good, mid)
        return good

    return edge(CENTRE[0], 0.0), edge(CENTRE[0], 2000.0)


def _reach(robot):
    r_in, r_out = reach_radii(robot)
    phi = np.deg2rad(20.0)
    cx, cy = 0.95 * r_out * np.cos(phi), 0.95 * r_out * np.sin(phi)
    outer = [(300.0, cy), (cx, cy), (cx, -cy), (300.0, -cy)]  # right-angle corners at 95 %
    ix = 1.04 * r_in * np.cos(np.deg2rad(15.0))
    iy = 1.04 * r_in * np.sin(np.deg2rad(15.0))
    inner = [(320.0, iy), (ix, iy), (ix, -iy), (320.0, -iy)]
    arc = _arc((0.0, 0.0), 0.97 * r_out, np.deg2rad(-25.0), np.deg2rad(25.0), SPACING_MM)
    radial = [(250.0 * np.cos(np.deg2rad(-10)), 250.0 * np.sin(np.deg2rad(-10))),
              (0.98 * r_out * np.cos(np.deg2rad(-10)), 0.98 * r_out * np.sin(np.deg2rad(-10)))]
    return [("outer_corners_95pct", _lift(sampled(outer))),
            ("outer_arc_97pct", _lift(arc)),
            ("radial_to_98pct", _lift(sampled(radial))),
            ("inner_corners_104pct", _lift(sampled(inner)))]


def _short():
    """Dabs and ticks: 2-5 points, segments of 0.2-30 mm in random directions."""
    rng = np.random.default_rng(7)
    out = []
    for k in range(10):
        n = int(rng.integers(2, 6))
        angle = rng.uniform(0.0, 2 * np.pi, n - 1)
        steps = rng.uniform(0.2, 30.0, n - 1)[:, None] * np.c_[np.cos(angle), np.sin(angle)]
        start = CENTRE + rng.uniform(-100.0, 100.0, 2)
        out.append((f"stroke{k}_{n}pt", _lift(np.vstack([start, start + np.cumsum(steps, axis=0)]))))
    return out


def _line():
    a, b = CENTRE + (0.0, -116.5), CENTRE + (0.0, 116.5)  # 233 mm across the arm
    return [("233mm_2pt", _lift([a, b])), ("233mm_sampled", _lift(sampled([a, b])))]


def _steps(p: np.ndarray, every: int, length: float) -> np.ndarray:
    """`p` with a point `length` mm along the next segment inserted after every `every`-th
    interior point."""
    out = [p[0]]
    for i in range(1, len(p)):
        out.append(p[i])
        if i % every == 0 and i < len(p) - 1:
            d = p[i + 1] - p[i]
            out.append(p[i] + length * d / np.linalg.norm(d))
    return np.array(out)


def _rounding():
    """Paths as exports leave them, not deduplicated: a repeated point 1e-4 mm along the next
    segment at every vertex of a five-point star and at every 7th point of a rounded rectangle
    (CAD exports repeat tangent points), and 3e-3 mm steps at every 10th point of a slot
    (coordinates rounded to 0.01 mm of a 0.3x scaled drawing)."""
    cam, star = dict(_cam()), dict(_star())
    return [("star5_vertices_1e-4", _steps(star["star5_vertices"], 1, 1e-4)),
            ("rounded_rect_r12_1e-4", _steps(cam["rounded_rect_r12"], 7, 1e-4)),
            ("slot_30deg_3e-3", _steps(cam["slot_30deg"], 10, 3e-3))]


# ---------------------------------------------------------------------------- the corpus
def _reachable(robot, name: str, p: np.ndarray) -> np.ndarray | None:
    """`p`, or `p` shrunk about the centre (x 0.9 at a time, at most 5 times) until the IK
    reaches every point; None (dropped) if it never does."""
    import cobotraj as ct

    centre = np.r_[CENTRE, 0.0]
    for k in range(6):
        q = centre + (p - centre) * 0.9**k
        try:
            robot.ik(q)
        except ct.PlanningError as e:
            why = e
            continue
        if k:
            print(f"corpus: {name} shrunk x{0.9**k:.3f} to be reachable", file=sys.stderr)
        return q
    print(f"corpus: {name} dropped, unreachable: {why}", file=sys.stderr)
    return None


def corpus(quick: bool = False) -> list[tuple[str, str, np.ndarray]]:
    """Every path as (category, name, points (N, 3) float64 mm), in category order. `quick`:
    the first one or two of each category (for tests)."""
    import cobotraj as ct

    robot = ct.Robot.paper_arm()
    makers = (("reference", _reference), ("text", _text), ("drawing", _drawing), ("sketch", _sketch),
              ("cam", _cam), ("star", _star), ("spiral", _spiral), ("reach", lambda: _reach(robot)),
              ("short", _short), ("line", _line), ("rounding", _rounding))
    out = []
    for category, make in makers:
        items = make()
        if quick:
            items = items[:QUICK_PER_CATEGORY.get(category, 1)]
        for name, p in items:
            p = np.ascontiguousarray(p, dtype=np.float64)
            p = _reachable(robot, f"{category}/{name}", p if category == "rounding" else dedupe(p))
            if p is not None and len(p) >= 2:
                out.append((category, name, p))
    return out


if __name__ == "__main__":
    for cat, name, pts in corpus("--quick" in sys.argv):
        print(f"{cat:10s} {name:28s} {len(pts):5d} points, {_length(pts[:, :2]):8.1f} mm")
