"""Whether a calibration fit can be trusted, and which touched mark spoils it when it cannot.

One mistouched mark (the brush beside the cross, or pressed into a soft pad) pulls the fit toward
it, so its own residual looks small while every mark's grows a little. With more equations than
the fit has parameters the marks check each other: refitting without each mark in turn finds the
one whose removal leaves the rest consistent, and how far off it is. A fit whose parameters leave
the range a Braccio can have (a 2 m brush, a servo at a tenth of its gain) is refused whatever its
residual, so it can never be saved and lock the user out of the next run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brushbot.core.errors import FormatError
from brushbot.robot import kinematics
from brushbot.robot.calibration import Arm, Calibration, from_dict
from brushbot.robot.fit import GAIN_JOINTS, LINKS, OFFSET_JOINTS, PLAY_JOINTS, FitResult, Touch, fit_touches

#: A fit whose worst mark is farther than this from its fitted tip (mm) is checked mark by mark
#: (a careful touch lands within ~0.2 mm; unmodelled arm errors leave ~0.1 mm more).
CONSISTENT_MM = 0.5
#: Marks needed before they can check each other: 3 equations each, more than the fit's 19
#: parameters less the 3 link lengths held with fewer marks, with one mark left out.
CHECKED_MARKS = 7
#: What a Braccio can be: absolute gain range, largest horn offset (°), link error (mm),
#: largest half play (°), largest change of the tool length from what the user set (mm).
GAIN_RANGE = (0.8, 1.25)
OFFSET_MAX_DEG = 20.0
LINK_MAX_MM = 10.0
PLAY_MAX_DEG = 3.0
TOOL_CHANGE_MM = 80.0
#: The residual no user touch leaves: a fit with a worse one is not a calibration (mm).
RESIDUAL_MAX_MM = 2.0


@dataclass(frozen=True)
class Verdict:
    """What the calibrator shows after a fit, and whether the fit may replace the calibration."""

    ok: bool
    lines: tuple[str, ...]  #: each mark's residual, then the problem (if any) and what to do
    bad_mark: int | None = None  #: index (touch order) of the mark to touch again


def implausible(before: Calibration, fitted: Calibration) -> str:
    """Why ``fitted`` cannot be this arm ("" when it can)."""
    j, a, nominal = fitted.joints, fitted.arm, Arm()
    for n in GAIN_JOINTS:
        if not GAIN_RANGE[0] <= j[n].gain <= GAIN_RANGE[1]:
            return f"the {n} servo's gain came out {j[n].gain:.2f} (a servo is within {GAIN_RANGE[0]}–{GAIN_RANGE[1]})"
    for n in OFFSET_JOINTS:
        if abs(j[n].offset_deg) > OFFSET_MAX_DEG:
            return f"the {n} horn came out {j[n].offset_deg:.1f}° off (more than {OFFSET_MAX_DEG:g}°)"
    for n in PLAY_JOINTS:
        if j[n].backlash_deg > PLAY_MAX_DEG:
            return f"the {n} play came out {2 * j[n].backlash_deg:.1f}° (more than {2 * PLAY_MAX_DEG:g}°)"
    for n in LINKS:
        if abs(getattr(a, n) - getattr(nominal, n)) > LINK_MAX_MM:
            return f"{n} came out {getattr(a, n):.1f} mm (a Braccio's is {getattr(nominal, n):g} mm)"
    if abs(a.tool_mm - before.arm.tool_mm) > TOOL_CHANGE_MM or not 30.0 <= a.tool_mm <= 300.0:
        return (f"the brush came out {a.tool_mm:.0f} mm long (set {before.arm.tool_mm:.0f} mm; "
                "measure it and set tool_mm with E if that is wrong)")
    try:
        from_dict(fitted.to_dict())
    except FormatError as exc:
        return str(exc)
    return ""


def _predicted_miss(fit: FitResult, touch: Touch, width_mm: float, height_mm: float) -> float:
    """How far the fitted tip lands from ``touch``'s mark, for a fit that did not see it (mm)."""
    cal, p = fit.cal, fit.cal.paper
    tl, tr, bl = (np.asarray(v, dtype=np.float64) for v in (p.tl, p.tr, p.bl))
    mark = tl + (tr - tl) * touch.uv[0] / width_mm + (bl - tl) * touch.uv[1] / height_mm
    s = np.asarray(touch.servo, dtype=np.float64)
    s[0] -= cal.joints["base"].backlash_deg * touch.dirs[0]
    s[3] -= cal.joints["wrist"].backlash_deg * touch.dirs[1]
    return float(np.linalg.norm(kinematics.forward(cal, s) - mark))


def find_outlier(cal: Calibration, touches: list[Touch], width_mm: float,
                 height_mm: float) -> tuple[int, float] | None:
    """The mark whose removal leaves the others consistent, and how far off it is (mm); None when
    no single mark explains the disagreement. Of several candidates, the farthest off wins (with
    few marks a fit can hide a bad one among the rest)."""
    found: list[tuple[float, int]] = []
    for i in range(len(touches)):
        rest = touches[:i] + touches[i + 1:]
        fit = fit_touches(cal, rest, width_mm, height_mm)
        if fit.residual_mm.max() <= CONSISTENT_MM:
            found.append((_predicted_miss(fit, touches[i], width_mm, height_mm), i))
    if not found:
        return None
    miss, i = max(found)
    return i, miss


def check(before: Calibration, touches: list[Touch], fit: FitResult, width_mm: float, height_mm: float,
          names: list[str]) -> Verdict:
    """Judge ``fit`` of ``touches`` (named ``names`` for the user) against the calibration before it."""
    lines = ["mark residuals: " + ", ".join(f"{i + 1} {n} {r:.2f} mm"
                                            for i, (n, r) in enumerate(zip(names, fit.residual_mm, strict=True)))]
    why = implausible(before, fit.cal)
    worst = float(fit.residual_mm.max())
    if not why and worst <= CONSISTENT_MM:
        if len(touches) < CHECKED_MARKS:
            lines.append(f"unchecked: {len(touches)} marks cannot reveal a bad touch; touch {CHECKED_MARKS} or "
                         "more (e adds the edge middles) and fit again")
        return Verdict(True, tuple(lines))
    bad = find_outlier(before, touches, width_mm, height_mm) if len(touches) >= CHECKED_MARKS else None
    if bad is not None:
        i, miss = bad
        lines.append(f"mark {i + 1} ({names[i]}) is {miss:.0f} mm off: touch it again, then F; "
                     "the fit was not used")
        return Verdict(False, tuple(lines), i)
    problem = why or f"the marks disagree by up to {worst:.1f} mm"
    todo = (f"touch {CHECKED_MARKS} or more marks so a bad one can be found" if len(touches) < CHECKED_MARKS
            else "touch the marks again (or start over with X)")
    lines.append(f"{problem}: {todo}, then F; the fit was not used")
    return Verdict(False, tuple(lines))
