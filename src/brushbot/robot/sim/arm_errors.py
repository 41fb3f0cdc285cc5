"""How a real Braccio differs from the calibration the host believes: the simulator's error model.

Hobby servos turn a few per cent more or less than commanded (gain) around a misaligned horn
(offset), the brush sits deeper or shallower in the gripper than measured (tool length), and the
gear trains have play (backlash). The simulated arm moves with these errors, so a calibration
that only fits offsets leaves the brush above the paper or pressed into it, as on the real arm.

Backlash: the shoulder and elbow carry the arm's weight, which keeps them on one side of their
play (on the side gravity pulls the arm); the base and the wrist carry no steady load, so they lag
the commanded angle by up to half the play whenever they reverse (a play operator).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from brushbot.robot.calibration import JOINTS, Calibration

#: Model joints (base, shoulder, elbow, wrist): which carry the arm's weight.
GRAVITY = (False, True, True, False)
SAG_REACH_MM = 300.0


@dataclass(frozen=True)
class ArmErrors:
    gain: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)  #: true ÷ calibrated gain
    offset_deg: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  #: true − calibrated
    tool_mm: float = 0.0  #: true − calibrated tool length
    backlash_deg: float = 0.0  #: total play of each joint
    #: true − nominal length of the upper arm, the forearm and the base height (mm): the fit
    #: does not model these, so they stay as unmodelled errors
    link_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: The shoulder droops under the arm's weight by this much at SAG_REACH_MM of horizontal
    #: reach, in proportion to the reach (a flexible horn and gear train; not modelled by the fit)
    sag_deg: float = 0.0

    @classmethod
    def typical(cls) -> ArmErrors:
        """5 % gain error on two joints, the brush 20 mm off, 0.5° of play, horns 1–2° off."""
        return cls(gain=(1.0, 1.05, 0.95, 1.0), offset_deg=(0.0, 1.5, -2.0, 1.0), tool_mm=20.0,
                   backlash_deg=0.5)

    @classmethod
    def from_query(cls, q: dict[str, list[str]]) -> ArmErrors:
        kind = q.get("errors", ["none"])[0]
        base = {"typical": cls.typical, "unmodelled": cls.unmodelled}.get(kind, cls)()

        def four(name: str, default: tuple[float, ...]) -> tuple[float, float, float, float]:
            if name not in q:
                return default  # type: ignore[return-value]
            v = [float(x) for x in q[name][0].split(",")]
            if len(v) != 4:
                raise ValueError(f"{name} needs 4 numbers (base, shoulder, elbow, wrist)")
            return (v[0], v[1], v[2], v[3])

        links = tuple(float(x) for x in q["links"][0].split(",")) if "links" in q else base.link_mm
        if len(links) != 3:
            raise ValueError("links needs 3 numbers (upper arm, forearm, base height errors in mm)")
        return cls(gain=four("gain", base.gain), offset_deg=four("offset", base.offset_deg),
                   tool_mm=float(q.get("tool_err", [base.tool_mm])[0]),
                   backlash_deg=float(q.get("backlash", [base.backlash_deg])[0]),
                   link_mm=(links[0], links[1], links[2]), sag_deg=float(q.get("sag", [base.sag_deg])[0]))

    @classmethod
    def unmodelled(cls) -> ArmErrors:
        """:meth:`typical` plus what the calibration does not model: links off by up to 3 mm, 2° of
        play, 0.5° of shoulder sag at full reach."""
        return replace(cls.typical(), backlash_deg=2.0, link_mm=(3.0, -3.0, 2.0), sag_deg=0.5)

    @property
    def none(self) -> bool:
        return self == ArmErrors()

    def true_cal(self, cal: Calibration) -> Calibration:
        """The arm as built: the believed calibration with these errors applied."""
        joints = dict(cal.joints)
        for i, name in enumerate(JOINTS[:4]):
            j = joints[name]
            joints[name] = replace(j, gain=j.gain * self.gain[i], offset_deg=j.offset_deg + self.offset_deg[i])
        a = cal.arm
        arm = replace(a, tool_mm=a.tool_mm + self.tool_mm, upper_arm_mm=a.upper_arm_mm + self.link_mm[0],
                      forearm_mm=a.forearm_mm + self.link_mm[1], base_height_mm=a.base_height_mm + self.link_mm[2])
        return replace(cal, joints=joints, arm=arm)

    def droop(self, cal: Calibration, q: np.ndarray) -> np.ndarray:
        """Model angles ``(N, 4)`` with the shoulder bent further forward by the sag."""
        if self.sag_deg == 0.0:
            return q
        from brushbot.robot.kinematics import forward_model

        reach = np.hypot(*forward_model(cal, q)[..., :2].T).T
        out = q.copy()
        out[..., 1] += self.sag_deg * reach / SAG_REACH_MM
        return out


class Play:
    """Backlash state: where each joint really is, given the commanded model angles so far."""

    def __init__(self, backlash_deg: float | tuple[float, float, float, float]) -> None:
        """``backlash_deg``: total play of every joint, or of each model joint."""
        self.half_j = np.broadcast_to(np.asarray(backlash_deg, dtype=np.float64) / 2.0, (4,)).copy()
        self.half = float(self.half_j.max())
        self.actual: np.ndarray | None = None

    @classmethod
    def of(cls, cal: Calibration) -> Play:
        """The play a calibration measured (half play in servo degrees on base and wrist)."""
        j = cal.joints
        return cls((2 * j["base"].backlash_deg * j["base"].gain, 0.0, 0.0,
                    2 * j["wrist"].backlash_deg * j["wrist"].gain))

    def apply(self, q: np.ndarray, lean: np.ndarray) -> np.ndarray:
        """Real model angles ``(N, 4)`` along a path of commanded ones; ``lean`` ``(N, 4)`` is the
        sign of the gravity moment on each joint (+: pulls toward larger model angles)."""
        if self.half <= 0 or not len(q):
            return q
        out = q.copy()
        for i, loaded in enumerate(GRAVITY):
            half = float(self.half_j[i])
            if loaded:
                out[:, i] = q[:, i] + half * lean[:, i]
                continue
            a = q[0, i] if self.actual is None else self.actual[i]
            col = out[:, i]
            for k in range(len(q)):  # the play operator: move only when pushed past half the play
                a = min(max(a, q[k, i] - half), q[k, i] + half)
                col[k] = a
        self.actual = out[-1].copy()
        return out
