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
from brushbot.robot.sim.human import SimulatedHuman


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
        human = SimulatedHuman(link.ser)
        Runner(job.plan, job.painting, job.cal, job.opts, link, scratch, human, job.est.step_s).run()
    finally:
        link.ser.close()
        protocol_sim.forget(name)
    return png
