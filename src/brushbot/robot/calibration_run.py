"""Interactive calibration as a key-driven state machine (the CLI only reads keys and prints):
the run that measures a :class:`~brushbot.robot.calibration.Calibration` (``robot/calibration.py``).

The brush tip is jogged in the robot frame; each mark key stores the current tip position as a
paper corner, pot, water jar, towel or park position. Keeping this free of any terminal makes it
testable: a test feeds keys and checks the saved calibration.

A human takes seconds to minutes between keys, so the firmware's watchdog (which lifts the brush
and holds the arm when the host goes quiet) is switched off while calibrating and restored by
:meth:`Calibrator.finish`, which also parks the arm: calibration never leaves the brush in a pot.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from brushbot.robot import kinematics
from brushbot.robot.backlash import PLAY_JOINTS
from brushbot.robot.calibration import LIMITS, Calibration, Paper
from brushbot.robot.errors import DeviceError
from brushbot.robot.fit import MIN_TOUCHES, Touch, fit_touches
from brushbot.robot.fit_check import check
from brushbot.robot.link import Link
from brushbot.robot.protocol import ERR_HELD
from brushbot.robot.why_unreachable import why_unreachable

JOG = {"w": (1, 0, 0), "s": (-1, 0, 0), "a": (0, 1, 0), "d": (0, -1, 0), "r": (0, 0, 1), "f": (0, 0, -1)}
STEPS_MM = (0.1, 0.5, 1.0, 5.0, 20.0)
HELP = ("w/s ±x  a/d ±y  r/f up/down  [ ] step size  g/G gripper  |  touch the sheet's marks: t top-left  "
        "y top-right  b bottom-left  n bottom-right  c centre  e next edge middle, then F fits  |  "
        "k press depth (below the last touch)  E edit a setting  |  1–9 pot  W water  T towel  P park  |  "
        "x test pattern  X start over  q save+quit  Q quit")
#: Settings key E can change, with their allowed range.
EDITABLE = {"brush_mm": (0.5, 50.0), "tool_mm": (30.0, 300.0), "press_mm": (0.0, 10.0),
            "rim_mm": (0.0, 150.0), "clearance_mm": (2.0, 100.0), "max_tilt_deg": (0.0, 60.0),
            "paint_budget_mm": (10.0, 5000.0), "wrist_rot_deg": (0.0, 180.0),
            "travel_deg_s": (5.0, 120.0), "paint_deg_s": (5.0, 120.0), "vertical_deg_s": (5.0, 120.0)}
#: Sheet marks as fractions of its width and height (u toward top-right, v toward bottom-left).
MARKS = {"t": (0.0, 0.0), "y": (1.0, 0.0), "b": (0.0, 1.0), "n": (1.0, 1.0), "c": (0.5, 0.5)}
EDGE_MIDDLES = ((0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.5))
MARK_NAMES = {(0.0, 0.0): "top-left corner, key t", (1.0, 0.0): "top-right corner, key y",
              (0.0, 1.0): "bottom-left corner, key b", (1.0, 1.0): "bottom-right corner, key n",
              (0.5, 0.5): "centre, key c", (0.5, 0.0): "top edge middle, key e",
              (1.0, 0.5): "right edge middle, key e", (0.5, 1.0): "bottom edge middle, key e",
              (0.0, 0.5): "left edge middle, key e"}
#: Heights (mm) the brush tries to rise by before parking, highest first: near the edge of its
#: reach the arm cannot lift far, and parking must not drag the brush across the sheet.
LIFTS_MM = (None, 40.0, 20.0, 10.0, 5.0)
SPEED = 20.0
#: Every jog ends with the base and the wrist turning the same way by at least this much (degrees),
#: so each touch knows which side of their play they rest on; the side alternates between touches
#: so the fit can measure the play.
OVERSHOOT_DEG = 3.0
#: Brush tilt for a second and third touch of a mark (key v): the same point reached with other
#: shoulder and elbow angles.
TILT_DEG = 15.0
#: The firmware's own watchdog time, restored when calibration ends.
DEFAULT_WATCHDOG_MS = 5000


class Calibrator:
    def __init__(self, cal: Calibration, link: Link, sheet_mm: tuple[float, float] | None = None) -> None:
        self.cal, self.link = cal, link
        self.start_cal = cal
        #: Why the last fit was refused ("" when none was): saving waits until a fit is accepted.
        self.refused = ""
        self.sheet_mm = sheet_mm or (cal.paper.width_mm, cal.paper.height_mm)
        self.touches: dict[tuple[float, ...], Touch] = {}  # by mark fraction (and tilt)
        self.edge_i = 0
        self.last_touch_z: float | None = None
        self.approach = 1.0  # the direction the base and the wrist end every jog in
        self.dirs = [0.0, 0.0]  # the direction they really ended the last jog in
        self.tilt: float | None = None  # brush tilt while jogging (None: as vertical as it can)
        self.tip = np.asarray(cal.park, dtype=np.float64)
        self.step_i = 3
        self.done = False
        self.save = False
        self.pattern = False  # set when the user asked for a test pattern (the CLI runs it)
        self._human_pace()
        self.goto(self.tip)

    def _human_pace(self) -> None:
        """Watchdog off (keys come at human pace) and any hold it already caused cleared."""
        for op, args in (("W", (0,)), ("R", ())):
            r = self.link.command(op, *args)
            if not r.ok:
                raise DeviceError(f"the arm refused {op}: {r.text}")

    @property
    def step(self) -> float:
        return STEPS_MM[self.step_i]

    def goto(self, target: np.ndarray) -> str:
        if self.tilt is None:
            ik = kinematics.inverse(self.cal, target[None, :])
        else:
            ik = kinematics.inverse_at_tilt(self.cal, target[None, :], self.tilt)
        if not ik.ok[0]:
            why = why_unreachable(self.cal, target) if self.tilt is None else f"not at a {self.tilt:g}° tilt"
            return f"unreachable: {np.round(target, 1).tolist()}: {why}"
        angles = ik.servo[0]
        pre = angles.copy()
        for i in PLAY_JOINTS:  # come from the approach side, or from the other where a limit is near
            lo, hi = LIMITS[i]
            side = self.approach if lo <= angles[i] - self.approach * OVERSHOOT_DEG <= hi else -self.approach
            pre[i] = angles[i] - side * OVERSHOOT_DEG
            self.dirs[PLAY_JOINTS.index(i)] = side
        r = self.link.move(tuple(pre), SPEED, 2.0)
        if not r.ok and r.code == ERR_HELD:  # held anyway (a board that reset): clear it once
            self._human_pace()
            r = self.link.move(tuple(pre), SPEED, 2.0)
        if r.ok:
            r = self.link.move(tuple(angles), SPEED, 2.0)
        if not r.ok:
            return f"the arm refused: {r.text}"
        self.tip = np.asarray(target, dtype=np.float64)
        return self.where()

    def edit(self, text: str) -> str:
        """``name value`` for one of EDITABLE (the CLI asks for the line after key E)."""
        parts = text.split()
        if len(parts) != 2 or parts[0] not in EDITABLE:
            return "set one of: " + ", ".join(EDITABLE) + " (e.g. brush_mm 8)"
        name, (lo, hi) = parts[0], EDITABLE[parts[0]]
        try:
            v = float(parts[1])
        except ValueError:
            return f"{name} needs a number"
        if not lo <= v <= hi:
            return f"{name} must be between {lo:g} and {hi:g}"
        if name == "tool_mm":
            self.cal = replace(self.cal, arm=replace(self.cal.arm, tool_mm=v))
        else:
            self.cal = replace(self.cal, **{name: v})
        return f"{name} = {v:g}"

    def touch(self, k: str) -> str:
        """The tip touches a sheet mark now: keep its servo angles for the fit (the three corner
        keys also place the sheet directly, the way a fit-less calibration does)."""
        if k == "e":
            frac = EDGE_MIDDLES[self.edge_i % 4]
            self.edge_i += 1
        else:
            frac = MARKS[k]
        key = frac if self.tilt is None else (*frac, self.tilt)
        angles = tuple(float(a) for a in self.link.status().angles)
        w, h = self.sheet_mm
        self.touches[key] = Touch(angles, (frac[0] * w, frac[1] * h), (self.dirs[0], self.dirs[1]))
        self.approach = -self.approach
        self.last_touch_z = float(self.tip[2])
        v = tuple(float(round(c, 2)) for c in self.tip)
        name = {(0.0, 0.0): "tl", (1.0, 0.0): "tr", (0.0, 1.0): "bl"}.get(frac)
        if name:
            self.cal = replace(self.cal, paper=replace(self.cal.paper, **{name: v}))
        return (f"touched mark ({frac[0]:g}, {frac[1]:g}) of the sheet at {v}: {len(self.touches)} marks"
                + (" — F fits" if len(self.touches) >= MIN_TOUCHES else ""))

    def fit(self) -> str:
        """Fit tool length, offsets, gains, sheet and heights to the touches; show each mark's
        residual; refuse a fit that names a bad mark or cannot be a Braccio."""
        touches = list(self.touches.values())
        try:
            result = fit_touches(self.cal, touches, *self.sheet_mm)
        except ValueError as exc:
            return str(exc)
        keys = list(self.touches)
        verdict = check(self.cal, touches, result, *self.sheet_mm, [self._mark_name(k) for k in keys])
        if not verdict.ok:
            self.refused = verdict.lines[-1]
            if verdict.bad_mark is not None and keys[verdict.bad_mark][:2] in EDGE_MIDDLES:
                self.edge_i = EDGE_MIDDLES.index(keys[verdict.bad_mark][:2])  # e touches it next
            return "\n".join(verdict.lines)
        self.refused = ""
        old, self.cal = self.cal, self._remap(self.cal, result.cal)
        self.tip = kinematics.forward(self.cal, np.asarray(self.link.status().angles))
        return "\n".join([result.summary() + ("" if old.pots == self.cal.pots else
                                               "; stations kept where they were marked"), *verdict.lines])

    @staticmethod
    def _mark_name(key: tuple[float, ...]) -> str:
        name = MARK_NAMES.get((key[0], key[1]), f"({key[0]:g}, {key[1]:g})")
        return name if len(key) == 2 else f"{name}, tilted {key[2]:g}°"

    def start_over(self) -> str:
        """Forget every touch and fit: back to the calibration this calibration run started from."""
        self.touches, self.edge_i, self.refused, self.last_touch_z = {}, 0, "", None
        self.cal = self.start_cal
        return "started over: no marks touched; " + self.goto(self.tip)

    @staticmethod
    def _remap(old: Calibration, new: Calibration) -> Calibration:
        """Stations marked before the fit are where the old model put them: keep the arm's
        angles there, expressed in the fitted model."""
        pts = np.array([*old.pots, old.water, old.towel, old.park], dtype=np.float64)
        ik = kinematics.inverse(old, pts)
        moved = np.where(ik.ok[:, None], kinematics.forward(new, ik.servo), pts)
        vec = [tuple(float(round(c, 2)) for c in v) for v in moved]
        n = len(old.pots)
        return replace(new, pots=vec[:n], water=vec[n], towel=vec[n + 1], park=vec[n + 2])

    def finish(self) -> str:
        """Park (slowly, brush up first, as high as the arm reaches there) and give the firmware
        its watchdog back."""
        for lift in LIFTS_MM:
            dz = max(0.0, self.cal.park[2] - self.tip[2]) if lift is None else lift
            if self.goto(self.tip + [0.0, 0.0, dz]).startswith("tip at"):
                break
        msg = self.goto(np.asarray(self.cal.park, dtype=np.float64))
        self.link.command("W", DEFAULT_WATCHDOG_MS)
        return "parked" if msg.startswith("tip at") else msg

    def where(self) -> str:
        x, y, z = self.tip
        return f"tip at x={x:.1f} y={y:.1f} z={z:.1f} mm (step {self.step:g} mm)"

    def key(self, k: str) -> str:
        """Handle one key press; returns a line to show."""
        if k in JOG:
            return self.goto(self.tip + np.asarray(JOG[k], dtype=np.float64) * self.step)
        if k in "[]":
            self.step_i = max(0, min(len(STEPS_MM) - 1, self.step_i + (1 if k == "]" else -1)))
            return self.where()
        v = tuple(float(round(c, 2)) for c in self.tip)
        if k in MARKS or k == "e":
            return self.touch(k)
        if k == "F":
            return self.fit()
        if k == "v":
            order = [None, TILT_DEG, 2 * TILT_DEG]
            self.tilt = order[(order.index(self.tilt) + 1) % 3]
            msg = self.goto(self.tip)
            return (f"brush tilt {'auto' if self.tilt is None else f'{self.tilt:+g}°'}: " + msg)
        if k == "k":
            if self.last_touch_z is None:
                return "touch a mark first, then jog down to the press you want and press k"
            self.cal = replace(self.cal, press_mm=round(max(0.0, self.last_touch_z - float(self.tip[2])), 2))
            return f"press depth {self.cal.press_mm:g} mm"
        if k in ("g", "G"):
            grip = min(73.0, max(10.0, self.cal.gripper_deg + (1.0 if k == "g" else -1.0)))
            self.cal = replace(self.cal, gripper_deg=grip)
            self.goto(self.tip)
            return f"gripper {grip:g}°"
        if k.isdigit() and k != "0":
            i = int(k) - 1
            pots = list(self.cal.pots)
            while len(pots) <= i:
                pots.append(v)
            pots[i] = v
            self.cal = replace(self.cal, pots=pots)
            return f"marked pot {i + 1} at {v}"
        if k in ("W", "T", "P"):
            field = {"W": "water", "T": "towel", "P": "park"}[k]
            self.cal = replace(self.cal, **{field: v})
            return f"marked {field} at {v}"
        if k == "x":
            self.pattern = True
            return "test pattern: a square and its diagonals, 10 mm inside the sheet"
        if k == "X":
            return self.start_over()
        if k == "q" and self.refused:
            return f"not saved: {self.refused} (Q quits without saving)"
        if k in ("q", "Q"):
            self.done, self.save = True, k == "q"
            return "saving" if self.save else "quit without saving"
        return HELP


def pattern_strokes(paper: Paper) -> np.ndarray:
    """Straight strokes (N, 3, 2) in canvas mm for a canvas the size of the sheet."""
    w, h = paper.width_mm, paper.height_mm
    m = 10.0
    corners = [(m, m), (w - m, m), (w - m, h - m), (m, h - m)]
    lines = [(corners[i], corners[(i + 1) % 4]) for i in range(4)] + [(corners[0], corners[2]),
                                                                      (corners[1], corners[3])]
    out = []
    for a, b in lines:
        a, b = np.asarray(a), np.asarray(b)
        n = int(np.ceil(np.linalg.norm(b - a) / 90.0))  # strokes no longer than the brush limit
        for i in range(n):
            p, q = a + (b - a) * i / n, a + (b - a) * (i + 1) / n
            out.append([p, (p + q) / 2, q])
    return np.asarray(out, dtype=np.float64)
