"""The physical side of the simulator: an arm whose tip paints what it touches on a sheet.

The world outlives connections (a reset or an unplugged cable does not wipe the paper) and logs
what happened so tests can check it: every move made while touching the sheet, dips, water dunks,
towel wipes, dry strokes and smears.

``cal`` is the user's calibration: where the host believes the sheet and the stations are.
Without an error model the arm is the one the calibration describes — its play, its sheet warped
as its height map says — so a preview shows what the user's arm paints. With an error model
(:class:`ArmErrors`: what the calibration did not capture) the arm moves as one built
differently; the sheet and the stations then lie where that arm's tip really was when the user
marked them (or at ``true_paper``, a sheet placed by hand).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import numpy as np

from brushbot.core.atomic import atomic_path, write_text
from brushbot.core.brush import Canvas
from brushbot.robot import kinematics, servo
from brushbot.robot.calibration import Calibration, Paper
from brushbot.robot.placement import place
from brushbot.robot.sim.arm_errors import ArmErrors, Play
from brushbot.robot.sim.paint_model import PaintModel

#: Tip within this height of a surface counts as touching it (bristles bend).
TOUCH_MM = 0.3
#: How close (horizontally) the tip must come to a pot, jar or towel to use it.
STATION_RADIUS_MM = 20.0
#: Simulated tip positions are taken at most this far apart in joint space.
SUBSTEP_DEG = 0.05
DEFAULT_POT_COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
                      "#7f7f7f", "#bcbd22", "#17becf")


def _hex_rgb(h: str) -> tuple[int, int, int]:
    h = h.lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


@dataclass
class PaintMove:
    """A stretch of one move during which the brush touched the sheet (canvas-sheet mm)."""

    start: np.ndarray
    end: np.ndarray
    complete: bool  # the whole move touched and ran to its end
    loaded: bool  # the brush carried paint
    color: str | None = None  # the paint on the brush (hex), None when it was clean
    press_mm: float = 0.0  # median depth of the tip below the sheet's surface while touching


@dataclass
class World:
    cal: Calibration = field(default_factory=Calibration)
    brush_mm: float = 10.0
    px_per_mm: float = 2.0
    pot_colors: list[str] = field(default_factory=lambda: list(DEFAULT_POT_COLORS))
    #: Painted length a full brush lasts (mm); longer and the brush runs dry.
    capacity_mm: float = 400.0
    png: Path | None = None
    errors: ArmErrors = field(default_factory=ArmErrors)
    true_paper: Paper | None = None
    #: How real paint goes on (width from press depth, thinning, skipping); None: an opaque capsule
    #: ``brush_mm`` wide whenever the brush touches.
    paint_model: PaintModel | None = None

    def __post_init__(self) -> None:
        self.true = self.errors.true_cal(self.cal)
        self.play = Play.of(self.cal) if self.errors.none else Play(self.errors.backlash_deg)
        as_built = Paper(*(self._as_built(v) for v in (self.cal.paper.tl, self.cal.paper.tr, self.cal.paper.bl)))
        self.paper = self.true_paper or (self.cal.paper if self.errors.none else as_built)
        self.stations = [*(self._as_built(v) for v in self.cal.pots), self._as_built(self.cal.water),
                         self._as_built(self.cal.towel)]
        p = self.paper
        self.sheet = place(replace(self.cal, paper=p), Canvas(width_mm=p.width_mm, aspect=p.height_mm / p.width_mm))
        self.last_tip = np.full(3, np.nan)
        w = int(round(p.width_mm * self.px_per_mm))
        h = int(round(p.height_mm * self.px_per_mm))
        self.image = np.full((h, w, 3), 255, np.uint8)
        self._grain = self.paint_model.grain((h, w)) if self.paint_model is not None else None
        if self.png is not None and Path(self.png).exists():
            old = cv2.imread(str(self.png), cv2.IMREAD_COLOR)
            if old is not None and old.shape == self.image.shape:
                self.image = cv2.cvtColor(old, cv2.COLOR_BGR2RGB)
            pots = self._pots_path()
            if pots.exists():  # the paint left in the pots, from the run that painted this sheet
                self.pot_colors = list(json.loads(pots.read_text())["pot_colors"])
        self.paint: str | None = None  # colour on the brush
        self.left_mm = 0.0  # paint left on the brush
        self.moves: list[PaintMove] = []
        self.events: dict[str, int] = {"dips": 0, "dunks": 0, "wipes": 0, "dry_mm": 0, "smears": 0,
                                       "resets": 0, "disconnects": 0}
        self.dips_per_pot: dict[int, int] = {}
        self._station: str | None = None
        self._unsaved = False  # painted since the PNG was last written

    # --- physics ---------------------------------------------------------------------------
    def _as_built(self, v: tuple[float, float, float]) -> tuple[float, float, float]:
        """Where the real arm's tip is at the angles the host computes for ``v`` (what the user
        marked as ``v`` is really there)."""
        if self.errors.none:
            return v
        ik = kinematics.inverse(self.cal, np.asarray(v)[None])
        t = kinematics.forward(self.true, ik.servo[0]) if ik.ok[0] else np.asarray(v)
        return (float(t[0]), float(t[1]), float(t[2]))

    def tip(self, cdeg: np.ndarray) -> np.ndarray:
        """Tip positions along a path of commanded centidegrees, through the servos' tick
        quantisation and (with errors) the real arm's gains, offsets, tool and play."""
        deg = servo.ticks_to_deg(servo.cdeg_to_ticks(cdeg))
        if self.errors.none and self.play.half == 0.0:
            return kinematics.forward(self.cal, deg)
        q = self.true.servo_to_model(deg.reshape(-1, 6))
        q = self.errors.droop(self.true, self.play.apply(q, kinematics.lean(self.true, q)))
        return kinematics.forward_model(self.true, q).reshape(np.shape(deg)[:-1] + (3,))

    def sweep(self, path_cdeg: np.ndarray, complete: bool = True) -> None:
        """The arm passed through these poses (frames of a move); paint and use stations."""
        path = np.asarray(path_cdeg, dtype=np.int64)
        if len(path) >= 2:  # densify: the servos move continuously between frames
            step = np.abs(np.diff(path, axis=0)).max(axis=1) / 100.0
            n = np.maximum(1, np.ceil(step / SUBSTEP_DEG)).astype(int)
            pieces = [path[:1]]
            for i in range(len(path) - 1):
                f = (np.arange(1, n[i] + 1) / n[i])[:, None]
                pieces.append(np.round(path[i] + (path[i + 1] - path[i]) * f).astype(np.int64))
            path = np.concatenate(pieces)
        tips = self.tip(path)
        self.last_tip = tips[-1].copy()
        uv = self.sheet.to_canvas(tips)
        height = self.sheet.height_above(tips) - self.sheet.surface(uv)  # above the (warped) sheet
        p, m = self.paper, self.brush_mm / 2  # a brush centred on the edge still touches
        on_sheet = ((uv[:, 0] >= -m) & (uv[:, 0] <= p.width_mm + m)
                    & (uv[:, 1] >= -m) & (uv[:, 1] <= p.height_mm + m))
        touch = on_sheet & (height <= TOUCH_MM)
        self.events["smears"] += int(np.any(height < -5.0))  # driven into the table
        self._stations(tips)
        if touch.any():
            self._paint(uv, touch, complete, TOUCH_MM - height)
        if self._unsaved and not touch[-1] and self.png is not None:
            self.save()  # at every brush lift: a simulator that dies loses at most one stroke

    def _stations(self, tips: np.ndarray) -> None:
        *pots, water, towel = self.stations
        places = [(f"pot{i}", v) for i, v in enumerate(pots)] + [("water", water), ("towel", towel)]
        for name, v in places:
            v = np.asarray(v)
            near = (np.hypot(*(tips[:, :2] - v[:2]).T) <= STATION_RADIUS_MM) & (tips[:, 2] <= v[2] + 2.0)
            if near.any():
                if name != self._station:
                    self._use(name)
                self._station = name
                return
        if tips[-1, 2] > max(v[2] for _, v in places) + 5.0:
            self._station = None

    def _use(self, name: str) -> None:
        if name.startswith("pot"):
            i = int(name[3:])
            self.paint = self.pot_colors[i % len(self.pot_colors)]
            self.left_mm = self.capacity_mm
            self.events["dips"] += 1
            self.dips_per_pot[i] = self.dips_per_pot.get(i, 0) + 1
        elif name == "water":
            self.paint, self.left_mm = None, 0.0
            self.events["dunks"] += 1
        else:
            self.events["wipes"] += 1

    def _paint(self, uv: np.ndarray, touch: np.ndarray, complete: bool, press: np.ndarray) -> None:
        idx = np.nonzero(touch)[0]
        seg = uv[idx]
        length = float(np.linalg.norm(np.diff(seg, axis=0), axis=1).sum()) if len(seg) > 1 else 0.0
        loaded = self.paint is not None and self.left_mm > 0
        self.moves.append(PaintMove(seg[0].copy(), seg[-1].copy(), complete and bool(touch[-1])
                                    and bool(touch.all()), loaded, self.paint,
                                    float(np.median(press[idx])) - TOUCH_MM))
        if not loaded:
            self.events["dry_mm"] += int(round(length))
            return
        self._unsaved = True
        color = _hex_rgb(self.paint)  # type: ignore[arg-type]
        if self.paint_model is not None:
            self._lay(seg, press[idx], color)
            self.left_mm -= length
            return
        self.left_mm -= length
        shift = 4
        scale = self.px_per_mm * (1 << shift)
        r = int(round(self.brush_mm / 2 * scale))
        pts = np.round(seg * scale - 0.5 * (1 << shift)).astype(np.int64)
        keep = np.concatenate([[True], np.any(np.diff(pts, axis=0) != 0, axis=1)])
        for x, y in pts[keep]:
            cv2.circle(self.image, (int(x), int(y)), r, color, -1, cv2.LINE_8, shift)
        for (x0, y0), (x1, y1) in zip(pts[keep][:-1], pts[keep][1:], strict=True):
            cv2.line(self.image, (int(x0), int(y0)), (int(x1), int(y1)), color,
                     max(1, int(round(self.brush_mm * self.px_per_mm))), cv2.LINE_8, shift)

    def _lay(self, seg: np.ndarray, press: np.ndarray, color: tuple[int, int, int]) -> None:
        """Paint one touched stretch through the paint model: each point's mark as wide as its
        press and the load left there, taken where the paper's grain is under the coverage."""
        m: PaintModel = self.paint_model  # type: ignore[assignment]
        run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seg, axis=0), axis=1))])
        load = (self.left_mm - run) / self.capacity_mm
        radius = m.width_mm(press, load) / 2 * self.px_per_mm - 0.5  # a filled circle covers 2r + 1 px
        cover = float(m.coverage(load).mean())
        if cover <= 0.0:
            return
        px = seg * self.px_per_mm - 0.5
        h, w = self.image.shape[:2]
        r_max = int(np.ceil(radius.max())) + 1
        x0, y0 = (max(0, int(np.floor(v)) - r_max) for v in px.min(0))
        x1, y1 = (int(np.ceil(v)) + r_max + 1 for v in px.max(0))
        x1, y1 = min(w, x1), min(h, y1)
        if x1 <= x0 or y1 <= y0:
            return
        mask = np.zeros((y1 - y0, x1 - x0), np.uint8)
        shift = 4
        for (x, y), r in zip(np.round((px - [x0, y0]) * (1 << shift)).astype(np.int64), radius, strict=True):
            cv2.circle(mask, (int(x), int(y)), int(round(max(r, 0.0) * (1 << shift))), 1, -1, cv2.LINE_8, shift)
        take = (mask > 0) & (self._grain[y0:y1, x0:x1] < cover)  # type: ignore[index]
        self.image[y0:y1, x0:x1][take] = color

    # --- output ----------------------------------------------------------------------------
    def canvas_image(self, canvas: Canvas) -> np.ndarray:
        """The part of the sheet a centred canvas of this size covers (RGB)."""
        p = self.paper
        x0 = (p.width_mm - canvas.width_mm) / 2 * self.px_per_mm
        y0 = (p.height_mm - canvas.height_mm) / 2 * self.px_per_mm
        w = int(round(canvas.width_mm * self.px_per_mm))
        h = int(round(canvas.height_mm * self.px_per_mm))
        xi, yi = int(round(x0)), int(round(y0))
        return self.image[yi : yi + h, xi : xi + w].copy()

    def save(self, path: str | Path | None = None) -> Path | None:
        target = Path(path) if path is not None else self.png
        if target is None:
            return None

        if path is None:
            self._unsaved = False
        with atomic_path(target) as tmp:
            cv2.imwrite(str(tmp), cv2.cvtColor(self.image, cv2.COLOR_RGB2BGR))
        write_text(self._pots_path(target), json.dumps({"pot_colors": self.pot_colors}) + "\n")
        return target

    def _pots_path(self, png: str | Path | None = None) -> Path:
        p = Path(png if png is not None else self.png)  # type: ignore[arg-type]
        return p.with_name(p.name + ".pots.json")
