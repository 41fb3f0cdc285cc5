"""strokes → steps: travel with the brush up, down, follow the Bézier, up; dips, cleans, prompts.

Every stroke is sampled so the polyline the arm follows stays within ``chord_mm`` of the planned
quadratic Bézier (the bound |B''|·h²/8 of a quadratic's chord error is exact enough to size the
steps). Long brush-up moves are cut into short legs so joint-space interpolation between
waypoints cannot sag into the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.core.painting import Painting, rgb_to_hex
from brushbot.robot import kinematics, pots
from brushbot.robot.brushes import brush_set, match, with_brush
from brushbot.robot.calibration import BrushTool, Calibration
from brushbot.robot.errors import UnreachableError
from brushbot.robot.passes import brush_of_strokes, describe_prompts, execution_order, pass_of
from brushbot.robot.placement import Placement, place
from brushbot.robot.plan import Plan, Start, Step, Unit

Vec3 = tuple[float, float, float]
#: Horizontal run of the diagonal climb from the paper to the safe height (and of the descent).
DIAGONAL_MM = 40.0
#: Brush-up waypoints keep this far inside the reachable radii.
REACH_MARGIN_MM = 4.0


@dataclass(frozen=True)
class CompileOptions:
    window: int = 1  #: colour-grouping window in strokes (1 = the planned order)
    chord_mm: float = 0.5  #: largest distance between the followed polyline and the curve
    max_segment_mm: float = 10.0  #: longest painted step
    travel_segment_mm: float = 25.0  #: longest brush-up step
    paint_budget_mm: float | None = None  #: overrides every brush's paint budget
    #: Order inside a brush pass: ``colour`` paints a colour as long as occlusion allows (exact:
    #: the picture is the plan's), ``plan`` keeps the planned order. ``window`` > 1 overrides both.
    order: str = "colour"
    #: How much the colour order prefers a paint already in a pot
    #: (:class:`~brushbot.robot.paint_order.OrderConfig`): more cleans, fewer pots put back and
    #: fewer stops (9 arm plans of 60 min, weight 0 / 2 / 6: 0.174 / 0.213 / 0.241 cleans a
    #: stroke, 33.6 / 27.4 / 25.0 stops, job 58:48 / 60:22 / 61:29).
    pots_weight: float = 2.0
    #: Pot actions the person is asked for at most at one stop (None: all that can be done there,
    #: see :mod:`pots`; 1: one pot at a time, as it is needed).
    pots_per_stop: int | None = None
    #: Paint each brush's strokes in passes of this many, in the plan's order, with a clean
    #: between passes (0: one pass per brush): a camera replans the rest after each.
    pass_strokes: int = 0


def sample_stroke(ctrl_mm: np.ndarray, chord_mm: float, max_segment_mm: float) -> np.ndarray:
    """Waypoints ``(K, 2)`` along one quadratic Bézier, end points included."""
    p0, p1, p2 = np.asarray(ctrl_mm, dtype=np.float64)
    acc = float(np.linalg.norm(2.0 * (p0 - 2.0 * p1 + p2)))  # |B''|, constant for a quadratic
    n_chord = int(np.ceil(np.sqrt(acc / (8.0 * chord_mm)))) if acc > 0 else 1
    speed = 2.0 * max(float(np.linalg.norm(p1 - p0)), float(np.linalg.norm(p2 - p1)))  # max |B'|
    n_len = int(np.ceil(speed / max_segment_mm))
    n = max(1, n_chord, n_len)
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    u = 1.0 - t
    return u * u * p0 + 2.0 * u * t * p1 + t * t * p2


def _legs(a: np.ndarray, b: np.ndarray, max_len: float) -> list[np.ndarray]:
    d = float(np.linalg.norm(b - a))
    n = max(1, int(np.ceil(d / max_len)))
    return [a + (b - a) * (k / n) for k in range(1, n + 1)]


def palette_of(painting: Painting) -> tuple[np.ndarray, list[str], list[float]]:
    """Colour index per stroke, hex per colour and share per colour (strokes without a palette
    index get one colour per distinct RGB)."""
    colors = [p.hex for p in painting.palette]
    shares = [p.share for p in painting.palette]
    idx = painting.color.copy()
    for i in np.nonzero(idx < 0)[0]:
        h = rgb_to_hex(painting.rgb[i])
        if h not in colors:
            colors.append(h)
            shares.append(0.0)
        idx[i] = colors.index(h)
    if len(idx):
        counts = np.bincount(idx, weights=painting.lengths(), minlength=len(colors))
        for c in range(len(colors)):
            if shares[c] == 0.0 and counts.sum() > 0:
                shares[c] = float(counts[c] / counts.sum())
    return idx, colors, shares


class _Builder:
    """Accumulates steps and units while tracking where the brush is."""

    def __init__(self, cal: Calibration, opts: CompileOptions, placement: Placement) -> None:
        self.cal, self.opts, self.pl = cal, opts, placement
        corners = [cal.paper.tl, cal.paper.tr, cal.paper.bl]
        stations = [*cal.pots, cal.water, cal.towel]
        top = max(max(s[2] + cal.rim_mm for s in stations), max(c[2] for c in corners))
        self.safe_z = top + cal.clearance_mm
        self.steps: list[Step] = []
        self.units: list[Unit] = []
        self.pos = np.asarray(cal.park, dtype=np.float64)
        self.high = True  # the brush is at station height (not just over the paper)
        self._reach = _reach_table(cal)
        self.brush = 0  # index of the brush in the gripper (Unit.brush)

    def mount(self, brush: int, cal: Calibration) -> None:
        """From now on the gripper holds this brush: its tool length, press depth and reach."""
        self.brush, self.cal, self._reach = brush, cal, _reach_table(cal)

    def _emit(self, kind: str, p: np.ndarray, speed: float) -> None:
        self.steps.append(Step(kind, (float(p[0]), float(p[1]), float(p[2])), speed, len(self.units)))
        self.pos = np.asarray(p, dtype=np.float64)

    def _close(self, kind: str, start: int, **kw) -> None:
        self.units.append(Unit(kind, start, len(self.steps), brush=self.brush, **kw))

    def travel(self, target: np.ndarray, high: bool, kind: str = "travel") -> None:
        """Brush-up move. ``high``: the target is a station, reached from straight above.

        Leaving or approaching a station goes via the safe height; over the paper the rise and
        descent are diagonal (near the base the arm cannot lift straight up to the safe height).
        """
        c = self.cal
        target = np.asarray(target, dtype=np.float64)
        pts: list[np.ndarray] = []
        if high or self.high:
            z = self.safe_z
            flat = target[:2] - self.pos[:2]
            dist = float(np.linalg.norm(flat))
            h = flat / dist if dist > 1e-9 else np.zeros(2)
            off = min(DIAGONAL_MM, dist / 3)
            up = np.array([*(self.pos[:2] + (0.0 if self.high else off) * h), z])
            over = np.array([*(target[:2] - (0.0 if high else off) * h), z])
            for a, b in ((self.pos, up), (up, over), (over, target)):
                if np.linalg.norm(b - a) > 1e-6:
                    pts += _legs(a, b, self.opts.travel_segment_mm)
        else:
            pts = _legs(self.pos, target, self.opts.travel_segment_mm)
        pts = [self._inside(p) for p in pts[:-1]] + pts[-1:]
        for p in pts:
            vertical = abs(p[2] - self.pos[2]) > np.hypot(*(p[:2] - self.pos[:2]))
            self._emit(kind, p, c.vertical_deg_s if vertical else c.travel_deg_s)
        self.high = high

    def _inside(self, p: np.ndarray) -> np.ndarray:
        """Push a brush-up waypoint radially into the arm's reach (near the base the reachable
        radius grows with height, so a straight leg there can leave the workspace)."""
        zs, lo, hi = self._reach
        r = float(np.hypot(p[0], p[1]))
        rmin = float(np.interp(p[2], zs, lo)) + REACH_MARGIN_MM
        rmax = float(np.interp(p[2], zs, hi)) - REACH_MARGIN_MM
        if r < 1e-6 or rmin > rmax:
            return p
        want = min(max(r, rmin), rmax)
        return np.array([p[0] * want / r, p[1] * want / r, p[2]]) if want != r else p

    def park(self) -> None:
        s = len(self.steps)
        self.travel(np.asarray(self.cal.park), high=True, kind="park")
        if len(self.steps) == s:  # already parked: still a unit, so resume lands somewhere sane
            self._emit("park", self.pos, self.cal.travel_deg_s)
        self._close("park", s)

    def prompt(self, color: int, pot: int) -> None:
        """Park and wait for the human (a pot to fill, or with ``pot`` -1 a brush to change)."""
        self.park()
        s = len(self.steps)
        self._emit("prompt", self.pos, 0.0)
        self._close("prompt", s, color=color, pot=pot)

    def dip(self, color: int, pot: int) -> None:
        c, s = self.cal, len(self.steps)
        p = np.asarray(c.pots[pot], dtype=np.float64)
        self.travel(p + [0, 0, c.rim_mm + c.clearance_mm], high=True)
        self._emit("dip", p, c.vertical_deg_s)
        for dx in (4.0, -4.0, 0.0):  # stir a little to load the brush evenly
            self._emit("dip", p + [dx, 0, 0], c.vertical_deg_s)
        self._emit("dip", p + [0, 0, c.rim_mm + c.clearance_mm], c.vertical_deg_s)
        self._close("dip", s, color=color, pot=pot)

    def clean(self, color: int) -> None:
        c, s = self.cal, len(self.steps)
        w = np.asarray(c.water, dtype=np.float64)
        self.travel(w + [0, 0, c.rim_mm + c.clearance_mm], high=True)
        self._emit("clean", w, c.vertical_deg_s)
        for k in range(c.wiggles):
            self._emit("clean", w + [0, 8.0 if k % 2 == 0 else -8.0, 0], c.travel_deg_s)
        self._emit("clean", w, c.travel_deg_s)
        self._emit("clean", w + [0, 0, c.rim_mm + c.clearance_mm], c.vertical_deg_s)
        t = np.asarray(c.towel, dtype=np.float64)
        self.travel(t + [0, 0, c.clearance_mm], high=True)
        self._emit("clean", t, c.vertical_deg_s)
        self._emit("clean", t + [c.wipe_mm, 0, 0], c.paint_deg_s)
        self._emit("clean", t + [c.wipe_mm, 0, c.clearance_mm], c.vertical_deg_s)
        self._close("clean", s, color=color)

    def stroke(self, index: int, color: int, samples_mm: np.ndarray, length: float) -> None:
        c, s = self.cal, len(self.steps)
        touch = self.pl.to_robot(samples_mm)
        press = touch - [0, 0, c.press_mm]
        self.travel(touch[0] + [0, 0, c.clearance_mm], high=False)
        self._emit("down", press[0], c.vertical_deg_s)
        for p in press[1:]:
            self._emit("paint", p, c.paint_deg_s)
        self._emit("up", touch[-1] + [0, 0, c.clearance_mm], c.vertical_deg_s)
        self._close("stroke", s, stroke=index, color=color, length_mm=length)


_REACH_CACHE: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _reach_table(cal: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smallest and largest reachable radius per height (the base's yaw does not change reach);
    heights the arm cannot reach at all get an empty range (lo > hi)."""
    key = cal.sha256()
    if key not in _REACH_CACHE:
        zs = np.arange(-20.0, 200.0, 5.0)
        rs = np.arange(0.0, 480.0, 3.0)
        r, z = (a.ravel() for a in np.meshgrid(rs, zs))
        ok = kinematics.inverse(cal, np.stack([r, 0 * r, z], 1)).ok.reshape(len(zs), -1)
        lo = np.array([rs[o].min() if o.any() else 1e9 for o in ok])
        hi = np.array([rs[o].max() if o.any() else -1e9 for o in ok])
        _REACH_CACHE[key] = (zs, lo, hi)
    return _REACH_CACHE[key]


def compile_plan(painting: Painting, cal: Calibration, opts: CompileOptions | None = None,
                 start: Start | None = None) -> Plan:
    """The whole job (with ``start``: the strokes after the painted ones, from the pots, brush
    and tip position given); raises :class:`UnreachableError` listing what the arm cannot reach."""
    opts = opts or CompileOptions()
    if opts.order not in ("colour", "plan"):
        raise ValueError(f"unknown stroke order {opts.order!r} (colour or plan)")
    try:
        placement = place(cal, painting.canvas)
    except UnreachableError as exc:
        from brushbot.robot.brush_check import remake_hint

        raise UnreachableError(f"{exc}; {remake_hint(painting)}") from None
    brushes = brush_set(cal)
    which = brush_of_strokes(painting, brushes)
    tools = [with_brush(cal, b) for b in brushes]
    color_idx, colors, shares = palette_of(painting)
    mm = painting.canvas.width_mm
    ctrl_mm = painting.ctrl * mm
    first = start.painted if start is not None else 0
    rest = painting.tail(first)
    order = [first + i for i in execution_order(rest, color_idx[first:], which[first:], opts, len(cal.pots))]
    part = np.r_[np.zeros(first, np.int64), pass_of(which[first:], opts.pass_strokes)]
    lengths = painting.lengths() * mm if len(painting) else np.zeros(0)

    # A colour run ends at a colour change, a brush change or a pass's end (the brush is cleaned).
    def starts_run(k: int) -> bool:
        i, h = order[k], order[k - 1]
        return k == 0 or color_idx[i] != color_idx[h] or which[i] != which[h] or part[i] != part[h]

    starts = [k for k in range(len(order)) if starts_run(k)]
    runs = [int(color_idx[order[k]]) for k in starts]
    changes = frozenset(r for r, k in enumerate(starts) if k > 0 and which[order[k]] != which[order[k - 1]])
    held_pots, mixed = (start.pots, start.mixed) if start is not None else ((), ())
    events = pots.assign(runs, len(cal.pots), opts.pots_per_stop, changes, held_pots, mixed)
    run_pot = pots.pot_of_runs(runs, events, held_pots)
    # the calibrated brush is in the gripper to begin with (or the one a continued job left there)
    held = match(start.brush_mm if start is not None else cal.brush_mm, brushes)
    b = _Builder(tools[max(held, 0)], opts, placement)
    b.brush = max(held, 0)
    if start is not None:
        b.pos = np.asarray(start.tip, dtype=np.float64)
    stats: dict[str, dict[int, int]] = {"dips": {}, "cleans": {}, "strokes": {}}
    # Every pot's first paint is asked for up front, so the human mixes them in one go.
    upfront = [e for e in events if e.previous < 0]
    for e in upfront:
        b.prompt(e.color, e.pot)
    later = iter(e for e in events if e.previous >= 0)
    asked = next(later, None)
    loaded, pot, used, run, mounted = -1, -1, 0.0, -1, held
    for k, i in enumerate(order):
        col, brush = int(color_idx[i]), int(which[i])
        new_run = starts_run(k)
        if new_run and loaded >= 0:
            b.clean(loaded)
            stats["cleans"][loaded] = stats["cleans"].get(loaded, 0) + 1
        if brush != mounted:
            b.mount(brush, tools[brush])
            b.prompt(-1, -1)  # no pot: a brush change
            mounted = brush
        if new_run:
            run += 1
            while asked is not None and asked.run == run:  # one stop: the person readies the pots
                b.prompt(asked.color, asked.pot)
                asked = next(later, None)
            pot = run_pot[run]
            loaded, used = col, float("inf")
        budget = opts.paint_budget_mm if opts.paint_budget_mm is not None else b.cal.paint_budget_mm
        if used + lengths[i] > budget or used == float("inf"):
            b.dip(col, pot)
            stats["dips"][col] = stats["dips"].get(col, 0) + 1
            used = 0.0
        b.stroke(i, col, sample_stroke(ctrl_mm[i], opts.chord_mm, opts.max_segment_mm), float(lengths[i]))
        stats["strokes"][col] = stats["strokes"].get(col, 0) + 1
        used += lengths[i]
    if loaded >= 0:
        b.clean(loaded)
        stats["cleans"][loaded] = stats["cleans"].get(loaded, 0) + 1
    b.park()

    servo = np.zeros((len(b.steps), 6))
    ok = np.ones(len(b.steps), dtype=bool)
    unit_brush = np.array([b.units[s.unit].brush for s in b.steps], dtype=np.int64)
    tips = np.array([s.tip for s in b.steps], dtype=np.float64).reshape(-1, 3)
    for k in np.unique(unit_brush):
        sel = unit_brush == k
        ik = kinematics.inverse(tools[int(k)], tips[sel])
        servo[sel], ok[sel] = ik.servo, ik.ok
    _check_reachable(ok, b, painting, cal, brushes)
    plan = Plan(steps=b.steps, units=b.units, servo=servo, order=order, colors=colors,
                shares=shares, stats=stats, brushes=brushes, start=start)
    describe_prompts(plan, events, upfront)
    return plan


def _check_reachable(ok: np.ndarray, b: _Builder, painting: Painting, cal: Calibration,
                     brushes: list[BrushTool]) -> None:
    if ok.all():
        return
    bad_strokes: list[int] = []
    bad_places: list[str] = []
    tools: set[int] = set()
    for k in np.nonzero(~ok)[0]:
        u = b.units[b.steps[int(k)].unit]
        if u.kind == "stroke":
            sid = int(painting.ids[u.stroke])
            tools.add(u.brush)
            if sid not in bad_strokes:
                bad_strokes.append(sid)
        else:
            where = {"dip": f"pot {u.pot + 1}", "clean": "water/towel", "park": "park position",
                     "prompt": "park position"}.get(u.kind, u.kind)
            if where not in bad_places:
                bad_places.append(where)
    parts = []
    if bad_strokes:
        shown = ", ".join(str(s) for s in bad_strokes[:10])
        more = f" and {len(bad_strokes) - 10} more" if len(bad_strokes) > 10 else ""
        with_tools = " / ".join(f"{brushes[t].width_mm:g} mm brush (tool {brushes[t].tool_mm:.0f} mm)"
                                for t in sorted(tools))
        parts.append(f"{len(bad_strokes)} strokes (ids {shown}{more}) with the {with_tools}")
    if bad_places:
        parts.append(", ".join(bad_places))
    hint = ""
    if bad_strokes:
        from brushbot.robot.brush_check import remake_hint
        from brushbot.robot.reach import suggest_placement

        where = suggest_placement(cal, painting.canvas)
        hint = (f" ({where}, or {remake_hint(painting)})" if where is not None
                else f" ({remake_hint(painting)})")
    raise UnreachableError(
        "the arm cannot reach " + "; ".join(parts)
        + f" with this calibration (max brush tilt {cal.max_tilt_deg:.0f}°){hint}; nothing was moved"
    )
