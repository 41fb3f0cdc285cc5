"""Running a compiled plan on an arm: every move streamed into the board's queue, journaled,
resumable.

Moves are sent ahead — travel, dips and cleans as well as painting — so the board starts each in
the frame after the one before instead of idling a round trip per move. Sending ahead stops at a
prompt (a human mixes paint), before a skipped stroke, at the end of a unit once the user has
asked to pause, so the pause menu always comes with the brush up, and — with a camera — after
each clean, so the sheet is photographed with the arm still over the water or the towel.

After any interruption — a resume, a hold by the firmware's watchdog, a pause-menu detour — the
arm is first brought back by a short *recovery* path (lift, re-dip, travel high) to exactly where
the plan continues, so no acknowledged step is ever repeated and no stroke is painted twice.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from brushbot.core.painting import Painting
from brushbot.robot import kinematics
from brushbot.robot.backlash import Compensator
from brushbot.robot.calibration import Calibration
from brushbot.robot.compiler import CompileOptions, _Builder
from brushbot.robot.errors import DeviceError
from brushbot.robot.estimate import paint_ml
from brushbot.robot.journal import Journal
from brushbot.robot.link import Link
from brushbot.robot.placement import place
from brushbot.robot.plan import Plan
from brushbot.robot.protocol import ERR_HELD, QUEUE, next_seq

#: Save the journal at least this often inside a unit (and always at unit ends and on faults).
SAVE_EVERY_S = 0.5
WATCHDOG_MS = 3000
LIFT_MM = 30.0


class RunnerUI(Protocol):
    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None: ...  # previous: the paint to empty out first
    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None: ...  # (pot, colour, hex)
    def change_brush(self, brush_mm: float) -> None: ...  # put this brush of the set in the gripper
    def progress(self, done: int, total: int, strokes_done: int, strokes_total: int,
                 eta_s: float) -> None: ...
    def pause_requested(self) -> bool: ...
    def pause_menu(self) -> str: ...  # continue | redip | skip | park
    def note(self, text: str) -> None: ...


class Paused(Exception):
    """The user parked the arm from the pause menu; the journal says where to go on."""


@dataclass
class RunResult:
    strokes_done: int
    retransmits: int
    recoveries: int


class Runner:
    def __init__(self, plan: Plan, painting: Painting, cal: Calibration, opts: CompileOptions,
                 link: Link, journal: Journal, ui: RunnerUI, step_s: np.ndarray,
                 after_pass: Callable[[int], object] | None = None, queue: int = QUEUE) -> None:
        self.plan, self.painting, self.cal, self.opts = plan, painting, cal, opts
        self.queue = queue  # moves kept on the board (1: stop-and-go, for comparison)
        self.after_pass = after_pass  # called with the step reached after each clean and at the end
        self.link, self.journal, self.ui, self.step_s = link, journal, ui, step_s
        self.placement = place(cal, painting.canvas)
        self.play = Compensator(cal)  # backlash: overshoot by the play in the direction of motion
        self.recoveries = 0
        self._saved_at = 0.0
        self._arm_s = 0.0  # wall time spent in planned moves (prompts and pauses not counted)
        self._est0 = float(step_s[: journal.done].sum())

    # --- setup ---------------------------------------------------------------------------------
    def lift_vector(self) -> tuple[float, ...]:
        """Joint offsets that raise the brush ~30 mm over the middle of the sheet (watchdog)."""
        c = self.placement.to_robot(np.array([self.painting.canvas.width_mm / 2,
                                              self.painting.canvas.height_mm / 2]))
        ik = kinematics.inverse(self.cal, np.stack([c, c + [0, 0, LIFT_MM]]))
        if not ik.ok.all():
            return (0.0,) * 6
        return tuple(float(v) for v in np.round(ik.servo[1] - ik.servo[0], 2))

    # --- the loop ------------------------------------------------------------------------------
    def run(self, resume: bool = False) -> RunResult:
        j = self.journal
        try:
            self.link.setup(WATCHDOG_MS, self.lift_vector())
            self._settle_inflight()
            k = j.done
            if resume or k > 0:
                self._confirm_pots(k)
                k = self._recover(k)
            k = self._loop(k)
            if self.after_pass is not None:
                self.after_pass(k)
        except DeviceError as exc:
            j.state, j.message = "fault", str(exc)
            j.faults += 1
            j.save()
            raise
        except KeyboardInterrupt:  # Ctrl-C at a prompt or a second one mid-move: resumable
            j.state, j.message = "paused", "stopped by Ctrl-C"
            j.save()
            raise
        j.state = "done"
        j.save()
        return RunResult(self._strokes_done(), self.link.retransmits, self.recoveries)

    def _may_send_ahead(self, nxt: int) -> bool:
        """Whether step ``nxt`` may go to the board before the step before it is acknowledged."""
        plan = self.plan
        if nxt >= len(plan.steps) or plan.steps[nxt].kind == "prompt":
            return False
        u = plan.units[plan.steps[nxt].unit]
        if nxt == u.start > 0 and self.after_pass is not None and plan.units[plan.steps[nxt - 1].unit].kind == "clean":
            return False
        if nxt == u.start and (self.ui.pause_requested() or (
                u.kind == "stroke" and int(self.painting.ids[u.stroke]) in self.journal.skipped)):
            return False
        return True

    def _feed(self, k: int, sent: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """Send step ``k`` (unless already sent) and the steps after it, keeping up to :attr:`queue`
        moves on the board so it never waits for the host between moves."""
        plan, j = self.plan, self.journal
        nxt = sent[-1][0] + 1 if sent else k
        while nxt == k or (len(sent) < self.queue and self._may_send_ahead(nxt)):
            j.log_send(nxt, next_seq(self.link.seq))  # did it finish? after a fault, ask the board
            st = plan.steps[nxt]
            seq = self.link.send_move(self.play.command(plan.servo[nxt]), st.speed, float(self.step_s[nxt]))
            sent.append((nxt, seq))
            nxt += 1
        return sent

    def _loop(self, k: int) -> int:
        plan, j = self.plan, self.journal
        n = len(plan.steps)
        sent: list[tuple[int, int]] = []  # (step, seq) sent ahead and not yet acknowledged
        while k < n:
            st = plan.steps[k]
            u = plan.units[st.unit]
            if k == u.start and u.kind == "stroke" and int(self.painting.ids[u.stroke]) in j.skipped:
                k = self._commit(u.end, force=True)
                continue
            if st.kind == "prompt" and u.brush_change:
                self.ui.change_brush(plan.brushes[u.brush].width_mm)
                k = self._commit(k + 1, force=True)
                k = self._ready(k)
                continue
            if st.kind == "prompt":
                before = [v for v in plan.units[: st.unit] if v.kind == "prompt" and v.pot == u.pot]
                self.ui.ask_mix(u.color, plan.colors[u.color], plan.shares[u.color], u.pot,
                                self.amount(u.color), plan.colors[before[-1].color] if before else None)
                k = self._commit(k + 1, force=True)
                k = self._ready(k)
                continue
            t0 = time.monotonic()
            sent = self._feed(k, sent)
            reply = self.link.await_move(sent.pop(0)[1])
            self._arm_s += time.monotonic() - t0
            if not reply.ok:
                sent = []  # the link dropped what was queued behind the refused move
                j.inflight = None
                if reply.code == ERR_HELD:  # the watchdog lifted the brush: come back properly
                    k = self._ready(k, force=True)
                    continue
                raise DeviceError(f"the arm refused step {k} ({st.kind}): {reply.text}")
            j.log_ack(k)
            self._account(k)
            k = self._commit(k + 1, force=k + 1 == u.end)
            if k == u.end:
                self._progress(k)
                if self.after_pass is not None and u.kind == "clean" and k < n:
                    self.after_pass(k)
                if not sent and self.ui.pause_requested():  # (moves sent ahead finish their unit first)
                    k = self._pause(k)
        return k

    def amount(self, color: int) -> float:
        """Paint to mix for a colour (ml), from its painted length and dips."""
        length = sum(u.length_mm for u in self.plan.units if u.kind == "stroke" and u.color == color)
        return paint_ml(length, self.plan.stats["dips"].get(color, 0), self.cal.brush_mm)

    def pots_at(self, k: int) -> list[tuple[int, int, str]]:
        """What each pot holds when step ``k`` runs, for the pots the rest of the job dips into."""
        start = self.plan.start.pots if self.plan.start is not None else ()
        held: dict[int, int] = {pot: c for pot, c in enumerate(start) if c >= 0}
        for u in self.plan.units:
            if u.kind == "prompt" and u.start < k:
                held[u.pot] = u.color
        needed = {u.pot for u in self.plan.units if u.kind == "dip" and u.end > k}
        return [(pot, c, self.plan.colors[c]) for pot, c in sorted(held.items()) if pot in needed]

    def _confirm_pots(self, k: int) -> None:
        """After a break the paint may have dried or been moved: the human checks every pot."""
        pots = self.pots_at(k)
        if pots:
            self.ui.confirm_pots(pots)

    def _settle_inflight(self) -> None:
        """Moves whose replies were lost count as done as far as the board (not reset since) says:
        they finish in the order sent, and ``last`` is the number of the last one finished."""
        j, st = self.journal, self.link.boot_status
        sent = j.inflight or []
        seqs = [e["seq"] for e in sent]
        if sent and st is not None and sent[0]["step"] == j.done and st.last in seqs:
            for e in sent[: seqs.index(st.last) + 1]:
                self._account(e["step"])
                j.done = e["step"] + 1
        j.inflight = None
        j.save()  # settled: a second interruption must not ask the board about these moves again

    def _commit(self, done: int, force: bool = False) -> int:
        self.journal.done = done
        now = time.monotonic()
        if force or now - self._saved_at > SAVE_EVERY_S:
            self.journal.save()
            self._saved_at = now
        return done

    def _account(self, k: int) -> None:
        """Keep the journal's paint state: colour on the brush, pot, length painted since the dip."""
        st = self.plan.steps[k]
        u = self.plan.units[st.unit]
        p = self.journal.paint
        if u.kind == "dip" and k == u.end - 1:
            p.update(color=u.color, pot=u.pot, used_mm=0.0)
        elif u.kind == "clean" and k == u.end - 1:
            p.update(color=-1, pot=-1, used_mm=0.0)
        elif st.kind == "paint":
            prev = np.asarray(self.plan.steps[k - 1].tip)
            p["used_mm"] = float(p["used_mm"]) + float(np.linalg.norm(np.asarray(st.tip) - prev))

    def _strokes_done(self) -> int:
        d = self.journal.done
        return sum(1 for u in self.plan.units if u.kind == "stroke" and u.end <= d)

    def _progress(self, k: int) -> None:
        """ETA from the estimate, scaled by how the arm's own time compared so far (a human at a
        prompt or the pause menu does not slow the painting down)."""
        est_done = float(self.step_s[:k].sum()) - self._est0
        rest = float(self.step_s[k:].sum())
        real = self.link.time_scale > 0 and est_done > 5.0
        ratio = min(2.0, max(0.5, self._arm_s / est_done)) if real else 1.0
        total = sum(1 for u in self.plan.units if u.kind == "stroke")
        self.ui.progress(k, len(self.plan.steps), self._strokes_done(), total, rest * ratio)

    # --- interruptions -----------------------------------------------------------------------------
    def _ready(self, k: int, force: bool = False) -> int:
        """After a human pause: if the watchdog held the arm, resume it and travel back."""
        st = self.link.status()
        if st.state == "hold" or force:
            if st.state == "hold":
                r = self.link.command("R")
                if not r.ok:
                    raise DeviceError(f"the arm refused to resume: {r.text}")
            return self._recover(k)
        return k

    def _builder(self) -> _Builder:
        st = self.link.status()
        if st.state == "hold":
            self.link.command("R")
        b = _Builder(self.cal, self.opts, self.placement)
        b.pos = kinematics.forward(self.cal, np.asarray(st.angles))
        b.high = True
        if b.pos[2] < b.safe_z:
            b.travel(np.array([b.pos[0], b.pos[1], b.safe_z]), high=True)
        return b

    def _recover(self, k: int) -> int:
        """Bring the arm to where step ``k`` expects it; returns the step to continue with."""
        plan = self.plan
        if k >= len(plan.steps):
            return k
        self.recoveries += 1
        u = plan.unit_of(k)
        b = self._builder()
        if u.kind == "prompt":
            b.park()
            self._execute(b)
            return u.start
        mid = u.kind == "stroke" and k > u.start and plan.steps[k - 1].kind in ("down", "paint")
        paint = self.journal.paint
        if u.kind == "stroke" and int(paint["color"]) >= 0:
            b.dip(int(paint["color"]), int(paint["pot"]))  # the brush may have dried meanwhile
            paint["used_mm"] = 0.0
        if mid:
            j = k - 1
            tip = np.asarray(plan.steps[j].tip)
            b.travel(tip + [0, 0, self.cal.clearance_mm + self.cal.press_mm], high=True)
            b._emit("down", tip, self.cal.vertical_deg_s)
        else:
            j = u.start
            b.travel(np.asarray(plan.steps[j].tip), high=True)
        self._execute(b)
        # Steps before ``j + 1`` are now done (or deliberately redone from the unit start).
        self.journal.done = j + 1
        return j + 1

    def _execute(self, b: _Builder) -> None:
        """Run the extra (unjournaled) steps of a recovery or detour."""
        if not b.steps:
            return
        tips = np.array([s.tip for s in b.steps])
        ik = kinematics.inverse(self.cal, tips)
        prev = None
        for s, ang, ok in zip(b.steps, ik.servo, ik.ok, strict=True):
            if not ok:
                continue  # a lift leg from an odd pose; the next reachable leg takes over
            expected = 2.0 if prev is None else float(np.max(np.abs(ang - prev))) / max(s.speed, 1.0)
            r = self.link.move(self.play.command(ang), s.speed, expected + 0.1)
            if not r.ok:
                raise DeviceError(f"the arm refused a recovery move: {r.text}")
            prev = ang

    def _pause(self, k: int) -> int:
        choice = self.ui.pause_menu()
        if choice == "continue":
            return k
        if choice == "skip":
            nxt = next((u for u in self.plan.units if u.kind == "stroke" and u.start >= k), None)
            if nxt is not None:
                self.journal.skipped.append(int(self.painting.ids[nxt.stroke]))
                self.ui.note(f"skipping stroke {self.journal.skipped[-1]}")
                self.journal.save()
            return k
        if choice == "redip":
            color = int(self.journal.paint["color"])
            if color < 0 or k >= len(self.plan.steps):
                self.ui.note("no paint on the brush to re-dip")
                return k
            b = self._builder()
            b.dip(color, int(self.journal.paint["pot"]))
            self.journal.paint["used_mm"] = 0.0
            b.travel(np.asarray(self.plan.steps[k].tip), high=True)
            self._execute(b)
            self.recoveries += 1
            return self._commit(k + 1, force=True)
        if choice == "park":
            b = self._builder()
            b.park()
            self._execute(b)
            self.journal.state = "paused"
            self.journal.save()
            raise Paused()
        raise ValueError(f"unknown pause choice {choice!r}")
