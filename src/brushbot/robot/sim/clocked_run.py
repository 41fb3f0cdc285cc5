"""A job run on a fresh simulated board with every prompt answered, timed by the board's own clock
and the wire's: what the ETA is checked against (``benchmarks/bench_robot_stream.py`` and its test)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from brushbot.robot.job import Job, connect
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.world import World

if TYPE_CHECKING:
    from brushbot.robot.sim.link_clock import LinkClock


def clocked_run(job: Job, name: str = "clocked", **runner: Any) -> tuple[LinkClock, float]:
    """Paint ``job`` on ``sim://name`` (a board that keeps running when the port opens); return
    the wire's clock (moves queued or idle) and the board's seconds. ``runner``: :class:`Runner`
    options (``queue=1``: one move on the board at a time)."""
    protocol_sim.register(name, World(), reset_on_open=False)
    link = connect(f"sim://{name}")
    entry = protocol_sim.entry(name)
    t0, clock = entry["fw"].skew, entry["link"]
    clock.queued = clock.idle = 0
    try:
        Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, SimulatedHuman(link.ser),
               job.est.step_s, **runner).run()
    finally:
        link.ser.close()
        protocol_sim.forget(name)
    return clock, entry["fw"].skew - t0
