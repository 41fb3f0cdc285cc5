"""``robot run --dry-run --preview PNG``: paint the job on a simulated arm built from the user's
calibration (optionally with the arm error model), so the PNG shows what the real arm would
paint with this setup, before any paint is mixed."""

from __future__ import annotations

import os
import urllib.parse
from pathlib import Path

from brushbot.robot.job import Job, connect
from brushbot.robot.journal import Journal
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim


class _AutoUI:
    """The simulated human: fills each pot as asked, never pauses."""

    def __init__(self, ser: object) -> None:
        self.ser = ser

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def change_brush(self, brush_mm: float) -> None:
        self.ser.change_brush(brush_mm)  # type: ignore[attr-defined]

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        for pot, _, hex_color in pots:
            self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def progress(self, *args: object) -> None:
        pass

    def pause_requested(self) -> bool:
        return False

    def pause_menu(self) -> str:
        return "continue"

    def note(self, text: str) -> None:
        pass


def preview(job: Job, png: str | Path, errors: str | None = None) -> Path:
    """Paint ``job`` on a fresh simulated sheet saved as ``png``; ``errors``: ``typical`` or the
    ``gain=…&tool_err=…`` options of the simulator."""
    png = Path(png)
    for old in (png, png.with_name(png.name + ".pots.json")):
        old.unlink(missing_ok=True)
    name = f"preview-{os.getpid()}"
    q = {"png": str(png), "reset_on_open": "0"}
    if job.journal.calibration_path:
        q["cal"] = job.journal.calibration_path
    query = urllib.parse.urlencode(q)
    if errors:
        query += "&" + (errors if "=" in errors else f"errors={errors}")
    link = connect(f"sim://{name}?{query}")
    scratch = Journal(**{**job.journal.__dict__, "path": os.devnull})  # the real journal stays untouched
    try:
        Runner(job.plan, job.painting, job.cal, job.opts, link, scratch, _AutoUI(link.ser), job.est.step_s).run()
    finally:
        link.ser.close()
        protocol_sim.forget(name)
    return png
