"""Where everything is in the robot frame, and how servo angles map onto the kinematic model.

Robot frame: millimetres, origin on the table under the base axis, +x straight ahead (base servo
at its calibrated zero), +y to the arm's left, +z up. Calibration is plain JSON in the user's
config directory; its SHA-256 guards a resumed job against a silently changed setup. This is
the calibration itself and its file; the interactive run that measures it is ``robot/calibration_run.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from brushbot.core.atomic import write_text
from brushbot.core.errors import FormatError, InputError

FORMAT = "brushbot.braccio-calibration"
#: 2 added joint gains, the sheet's height map and the brush width; version 1 files still load.
VERSION = 2
READS = (1, 2)
#: Order of the arm joints in every angle vector (the Braccio library's order).
JOINTS = ("base", "shoulder", "elbow", "wrist", "wrist_rot", "gripper")
#: Servo limits of the Braccio (degrees), from the official library.
LIMITS = ((0.0, 180.0), (15.0, 165.0), (0.0, 180.0), (0.0, 180.0), (0.0, 180.0), (10.0, 73.0))

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class JointCal:
    """Servo angle ``s`` ↔ model angle ``q`` (degrees): ``q = sign · gain · (s − 90 − offset)``.

    ``gain`` is the servo's real degrees per commanded degree (hobby servos are off by a few %);
    ``backlash_deg`` half the play of a joint without a steady load (base, wrist), which the host
    adds in the direction of motion (servo degrees).
    """

    offset_deg: float = 0.0
    sign: int = 1
    gain: float = 1.0
    backlash_deg: float = 0.0


@dataclass(frozen=True)
class Arm:
    """Link lengths (mm); ``tool_mm`` runs from the wrist pivot to the brush tip — measure it."""

    base_height_mm: float = 72.0
    upper_arm_mm: float = 125.0
    forearm_mm: float = 125.0
    tool_mm: float = 150.0


@dataclass(frozen=True)
class Paper:
    """Three corners of the sheet as touched by the brush tip: top-left, top-right, bottom-left.

    The canvas is centred on the sheet; the sheet may sit at a slant and need not be level.
    """

    tl: Vec3 = (320.0, 100.0, 0.0)
    tr: Vec3 = (320.0, -100.0, 0.0)
    bl: Vec3 = (120.0, 100.0, 0.0)
    #: Measured height of the sheet above the plane through the corners: ``[u, v, dz]`` in sheet
    #: mm (u along tl→tr, v along tl→bl), interpolated between the touched points.
    height_map: tuple[tuple[float, float, float], ...] = ()

    @property
    def width_mm(self) -> float:
        return float(np.linalg.norm(np.subtract(self.tr, self.tl)))

    @property
    def height_mm(self) -> float:
        return float(np.linalg.norm(np.subtract(self.bl, self.tl)))


@dataclass(frozen=True)
class BrushTool:
    """One brush of the set: the width it paints, its own tool length (wrist pivot to the tip of
    this brush: handles differ by tens of mm), how deep it presses and how far one dip lasts."""

    width_mm: float
    tool_mm: float
    press_mm: float = 1.0
    paint_budget_mm: float = 150.0


def _default_pots() -> list[Vec3]:
    return [(110.0 + 34.0 * i, 170.0, 5.0) for i in range(6)]


@dataclass(frozen=True)
class Calibration:
    """Everything the compiler and the kinematics need to know about one physical setup."""

    arm: Arm = field(default_factory=Arm)
    joints: dict[str, JointCal] = field(default_factory=lambda: {
        "base": JointCal(0.0, 1), "shoulder": JointCal(0.0, -1),
        "elbow": JointCal(0.0, -1), "wrist": JointCal(0.0, -1),
    })
    wrist_rot_deg: float = 90.0
    gripper_deg: float = 73.0
    #: Largest brush tilt from vertical the wrist policy may use to reach the sheet's edges.
    max_tilt_deg: float = 45.0
    paper: Paper = field(default_factory=Paper)
    #: Dip points (brush tip at the bottom of the dip) of the paint pots, in pot order.
    pots: list[Vec3] = field(default_factory=_default_pots)
    water: Vec3 = (150.0, -175.0, 5.0)
    towel: Vec3 = (235.0, -175.0, 0.0)
    park: Vec3 = (160.0, 0.0, 120.0)
    #: Height of pot and jar rims above their dip points.
    rim_mm: float = 30.0
    #: Brush-up height above the highest thing it must clear.
    clearance_mm: float = 15.0
    #: How far below the touch height the brush is pressed while painting.
    press_mm: float = 1.0
    #: Width of the stroke the fitted brush paints at ``press_mm`` (mm).
    brush_mm: float = 10.0
    #: Painted length after which the brush is dipped again.
    paint_budget_mm: float = 150.0
    wiggles: int = 3
    wipe_mm: float = 40.0
    travel_deg_s: float = 90.0
    paint_deg_s: float = 30.0
    vertical_deg_s: float = 45.0
    #: The brush set, coarse to fine (empty: the calibrated brush plus built-in finer ones,
    #: see :func:`brushbot.robot.brushes.brush_set`).
    brushes: tuple[BrushTool, ...] = ()

    # --- servo ↔ model ---------------------------------------------------------------------
    def servo_to_model(self, servo: np.ndarray) -> np.ndarray:
        """Servo angles ``(..., 6)`` → model angles ``(..., 4)`` (base, shoulder, elbow, wrist)."""
        servo = np.asarray(servo, dtype=np.float64)
        out = np.empty(servo.shape[:-1] + (4,))
        for i, name in enumerate(JOINTS[:4]):
            j = self.joints[name]
            out[..., i] = j.sign * j.gain * (servo[..., i] - 90.0 - j.offset_deg)
        return out

    def model_to_servo(self, q: np.ndarray) -> np.ndarray:
        """Model angles ``(..., 4)`` → servo angles ``(..., 6)`` (wrist rotation, gripper fixed)."""
        q = np.asarray(q, dtype=np.float64)
        out = np.empty(q.shape[:-1] + (6,))
        for i, name in enumerate(JOINTS[:4]):
            j = self.joints[name]
            out[..., i] = 90.0 + j.offset_deg + j.sign * q[..., i] / j.gain
        out[..., 4] = self.wrist_rot_deg
        out[..., 5] = self.gripper_deg
        return out

    # --- persistence --------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        if not self.brushes:  # files (and job hashes) from before brush sets stay as they were
            d.pop("brushes")
        return {"format": FORMAT, "version": VERSION, **d}

    def dumps(self) -> str:
        return json.dumps(self.to_dict(), indent=1, sort_keys=True) + "\n"

    def sha256(self) -> str:
        """Hash of the canonical JSON: any change in the setup changes it."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    def replaced(self, **changes: Any) -> Calibration:
        return replace(self, **changes)


def _vec(v: Any, where: str) -> Vec3:
    if not (isinstance(v, list | tuple) and len(v) == 3 and all(isinstance(c, int | float) for c in v)):
        raise FormatError(f"calibration: {where} must be [x, y, z] in mm")
    return (float(v[0]), float(v[1]), float(v[2]))


def from_dict(doc: Any) -> Calibration:
    """Parse a calibration document, naming the first bad field."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise FormatError(f"not a brushbot calibration file (expected format {FORMAT!r})")
    if doc.get("version") not in READS:
        raise FormatError(f"calibration version {doc.get('version')!r} is not supported (expected {VERSION})")
    base = Calibration()
    try:
        arm = Arm(**doc.get("arm", {}))
        joints = dict(base.joints)
        for name, j in doc.get("joints", {}).items():
            if name not in joints:
                raise FormatError(f"calibration: unknown joint {name!r}")
            sign = int(j.get("sign", 1))
            if sign not in (-1, 1):
                raise FormatError(f"calibration: joints.{name}.sign must be 1 or -1")
            gain = float(j.get("gain", 1.0))
            if not 0.5 <= gain <= 2.0:
                raise FormatError(f"calibration: joints.{name}.gain must be between 0.5 and 2")
            play = float(j.get("backlash_deg", 0.0))
            if not 0.0 <= play <= 3.0:
                raise FormatError(f"calibration: joints.{name}.backlash_deg must be between 0 and 3")
            joints[name] = JointCal(float(j.get("offset_deg", 0.0)), sign, gain, play)
        p = doc.get("paper", {})
        hmap = tuple(_vec(v, f"paper.height_map[{i}]") for i, v in enumerate(p.get("height_map", [])))
        paper = Paper(*(_vec(p.get(k, getattr(base.paper, k)), f"paper.{k}") for k in ("tl", "tr", "bl")),
                      height_map=hmap)
        scalars = {k: float(doc[k]) for k in (
            "wrist_rot_deg", "gripper_deg", "max_tilt_deg", "rim_mm", "clearance_mm", "press_mm", "brush_mm",
            "paint_budget_mm", "wipe_mm", "travel_deg_s", "paint_deg_s", "vertical_deg_s",
        ) if k in doc}
        cal = Calibration(
            arm=arm, joints=joints, paper=paper,
            pots=[_vec(v, f"pots[{i}]") for i, v in enumerate(doc.get("pots", base.pots))],
            water=_vec(doc.get("water", base.water), "water"),
            towel=_vec(doc.get("towel", base.towel), "towel"),
            park=_vec(doc.get("park", base.park), "park"),
            wiggles=int(doc.get("wiggles", base.wiggles)),
            **scalars,
        )
    except (TypeError, ValueError) as exc:
        raise FormatError(f"calibration: {exc}") from None
    if not cal.pots:
        raise FormatError("calibration: at least one paint pot is needed")
    return replace(cal, brushes=_brushes(doc.get("brushes", [])))


def _brushes(items: Any) -> tuple[BrushTool, ...]:
    if not isinstance(items, list):
        raise FormatError("calibration: brushes must be a list of {width_mm, tool_mm, ...}")
    out = []
    for i, b in enumerate(items):
        try:
            tool = BrushTool(**{k: float(v) for k, v in b.items()})
        except (TypeError, ValueError, AttributeError):
            raise FormatError(f"calibration: brushes[{i}] needs width_mm and tool_mm (mm), and may set "
                              "press_mm and paint_budget_mm") from None
        if not (0.2 <= tool.width_mm <= 50 and 30 <= tool.tool_mm <= 300 and 0 <= tool.press_mm <= 10
                and tool.paint_budget_mm >= 10):
            raise FormatError(f"calibration: brushes[{i}] is out of range (width 0.2–50 mm, tool 30–300 mm, "
                              "press 0–10 mm, paint per dip ≥ 10 mm)")
        out.append(tool)
    return tuple(sorted(out, key=lambda t: -t.width_mm))


def config_dir() -> Path:
    """``$BRUSHBOT_CONFIG_DIR``, else ``$XDG_CONFIG_HOME/brushbot``, else ``~/.config/brushbot``."""
    if os.environ.get("BRUSHBOT_CONFIG_DIR"):
        return Path(os.environ["BRUSHBOT_CONFIG_DIR"])
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "brushbot"


def default_path() -> Path:
    return config_dir() / "braccio.json"


def load(path: str | Path | None = None) -> Calibration:
    """Read a calibration file; with no path, the saved one or the built-in defaults."""
    p = Path(path) if path is not None else default_path()
    if not p.exists():
        if path is None:
            return Calibration()
        raise InputError(f"no such calibration file: {p}")
    try:
        doc = json.loads(p.read_text("utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise FormatError(f"{p}: cannot read calibration: {exc}") from None
    return from_dict(doc)


def save(cal: Calibration, path: str | Path | None = None) -> Path:
    p = Path(path) if path is not None else default_path()
    write_text(p, cal.dumps())
    return p
