"""What the arm does with a plan: strokes per brush, arm time split, dips, cleans, prompts, and the
estimate against the simulator's clock; and the stroke-order trade-off (cleans against picture).

    python benchmarks/bench_robot_plan.py PLAN/strokes.json [...] [--sim] [--photo P ...]
    python benchmarks/bench_robot_plan.py PLAN/strokes.json --orders [--photo P]

Each plan is compiled for the calibration (default: the saved one, else the built-in arm). With
``--sim`` it is painted on ``sim://`` (every prompt answered as done) and the simulated arm's clock
is compared with the estimate (the simulator's wire runs in virtual time, so it spends the serial
round trips the estimate counts where a move cannot be sent ahead). With ``--photo`` (one per
plan) the painted sheet's MSE against the photo is printed. ``--orders`` compares the orders inside
a brush pass: the planned order, the colour order (the default, exact occlusion) and ``--group``
windows (colour runs inside windows of N planned strokes, occlusion ignored); the picture's change
is the MSE between the plan rendered in the painted order and in its own.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from brushbot.core import strokes_file
from brushbot.core.image_io import load_image
from brushbot.core.painting import Painting
from brushbot.render.export import render_painting
from brushbot.robot import calibration as calib
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import SPLIT, Estimate, estimate
from brushbot.robot.job import connect
from brushbot.robot.journal import Journal
from brushbot.robot.ordering import travel_length
from brushbot.robot.plan import Plan
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.world import World

RENDER_PX = 400


def mm_ss(s: float) -> str:
    s = int(round(s))
    return f"{s // 60}:{s % 60:02d}"


def photo_at(path: str, like: np.ndarray) -> np.ndarray:
    """The photo resized to the pixels of ``like`` (a rendered or painted canvas)."""
    import cv2

    img = load_image(path)  # float RGB in [0, 1]
    size = (like.shape[1], like.shape[0])
    return (cv2.resize(img, size, interpolation=cv2.INTER_AREA) * 255).round().astype(np.uint8)


def mse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean((a.astype(np.float64) / 255 - b.astype(np.float64) / 255) ** 2))


def simulate(painting: Painting, cal: calib.Calibration, plan: Plan, est: Estimate, name: str) -> tuple[float, World]:
    """Paint the plan on a fresh simulated arm; returns its clock (s) and world."""
    world = World(cal=cal, px_per_mm=2.0, brush_mm=cal.brush_mm)
    protocol_sim.register(name, world)
    link = connect(f"sim://{name}")
    journal = Journal(strokes_path="-", strokes_sha256="", calibration_path=None,
                      calibration_sha256=cal.sha256(), port=f"sim://{name}", options={},
                      total_steps=len(plan.steps), path="/dev/null")
    try:
        Runner(plan, painting, cal, CompileOptions(), link, journal, SimulatedHuman(link.ser), est.step_s).run()
        clock = float(protocol_sim.entry(name)["fw"].skew)
    finally:
        link.ser.close()
        protocol_sim.forget(name)
    return clock, world


def plan_row(path: str, cal: calib.Calibration, sim: bool, photo: str | None) -> None:
    painting = strokes_file.load(path)
    t0 = time.perf_counter()
    try:
        plan = compile_plan(painting, cal, CompileOptions())
    except UnreachableError as exc:
        print(f"\n{path}: {len(painting)} strokes, not paintable: {exc}")
        return
    compile_s = time.perf_counter() - t0
    e = estimate(plan)
    per_brush = " ".join(f"{w:g}mm:{n}" for w, n in sorted(e.strokes_per_brush.items(), reverse=True))
    cleans, dips = sum(e.cleans.values()), sum(e.dips.values())
    print(f"\n{path}: {e.strokes} strokes ({per_brush}), compiled in {compile_s:.1f} s")
    print("  arm time " + mm_ss(e.total_s) + " = " + " + ".join(f"{k} {mm_ss(e.split_s[k])}" for k in SPLIT)
          + f"; link round trips {mm_ss(e.link_s)} of it; person at prompts ~{mm_ss(e.human_s)}")
    print(f"  dips {dips} ({dips / max(e.strokes, 1):.2f}/stroke), cleans {cleans} "
          f"({cleans / max(e.strokes, 1):.2f}/stroke)")
    print(f"  prompts: {e.mixes} paints mixed (once each), {e.restores} set-aside pots put back, "
          f"{e.brush_changes} brush changes; {len(e.strokes_per_color)} paints x {len(e.strokes_per_brush)} "
          f"brushes = {len(e.strokes_per_color) * len(e.strokes_per_brush)}")
    if sim:
        clock, world = simulate(painting, cal, plan, e, "bench")
        print(f"  simulator clock {mm_ss(clock)} (its wire in virtual time); estimate {mm_ss(e.total_s)} "
              f"({e.total_s / clock - 1:+.1%}), of it link round trips {mm_ss(e.link_s)}")
        if photo:
            sheet = world.canvas_image(painting.canvas)
            print(f"  sheet MSE against the photo {mse(sheet, photo_at(photo, sheet)):.4f}")


def orders_table(path: str, cal: calib.Calibration, photo: str | None, windows: list[int]) -> None:
    painting = strokes_file.load(path)
    own = render_painting(painting, RENDER_PX)
    target = photo_at(photo, own) if photo else None
    mm = painting.canvas.width_mm
    print(f"\n{path}: {len(painting)} strokes, rendered at {RENDER_PX} px")
    print(f"{'order':<18}{'cleans':>8}{'/stroke':>9}{'restores':>9}{'travel m':>10}{'arm time':>10}{'Δpicture':>11}"
          + (f"{'MSE photo':>11}" if photo else ""))
    cases = [("plan", CompileOptions(order="plan")), ("colour", CompileOptions())]
    cases += [(f"group {w}", CompileOptions(window=w)) for w in windows]
    for name, opts in cases:
        plan = compile_plan(painting, cal, opts)
        e = estimate(plan)
        o = np.asarray(plan.order)
        painted = Painting.from_arrays(painting.canvas, painting.brush, painting.ctrl[o], painting.rgb[o],
                                       color=painting.color[o], palette=painting.palette,
                                       widths=np.asarray(painting.widths)[o])
        img = render_painting(painted, RENDER_PX)
        cleans = sum(e.cleans.values())
        row = (f"{name:<18}{cleans:>8}{cleans / len(painting):>9.2f}{e.restores:>9}"
               f"{travel_length(list(plan.order), painting.ctrl) * mm / 1000:>10.1f}{mm_ss(e.total_s):>10}"
               f"{mse(img, own):>11.5f}")
        print(row + (f"{mse(img, target):>11.5f}" if target is not None else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("plans", nargs="+", help="strokes.json files")
    ap.add_argument("--calibration", default=None, help="calibration JSON (default: saved, else built-in)")
    ap.add_argument("--sim", action="store_true", help="paint each plan on sim:// and compare clocks")
    ap.add_argument("--photo", nargs="*", default=[], help="the photo of each plan, in the same order")
    ap.add_argument("--orders", action="store_true", help="compare orders inside a brush pass")
    ap.add_argument("--groups", default="10,50", help="--group windows to compare with --orders")
    args = ap.parse_args()
    if args.photo and len(args.photo) != len(args.plans):
        ap.error("give one --photo per plan")
    cal = calib.load(args.calibration)
    photos = args.photo or [None] * len(args.plans)
    for path, photo in zip(args.plans, photos, strict=True):
        if args.orders:
            orders_table(path, cal, photo, [int(w) for w in args.groups.split(",")])
        else:
            plan_row(path, cal, args.sim, photo)


if __name__ == "__main__":
    main()
