"""`brushbot robot run --camera` replanning against the same command painting blind, on the simulated arm.

    python benchmarks/bench_robot_run_replan.py [--faces 8] [--strokes 200] [--every 50]

The arm and the sheet are bench_robot_closed_loop.py's: errors the calibration does not model
(links ±3 mm, 2° play, sag, the sheet tilted 2 mm; calibrated from 9 simulated touches), the paint
model on (width from press depth, thinning, skipping when the brush runs low), the simulated
webcam. Each photo (128 px, its square middle) is planned once with `brushbot paint`'s planner
(greedy, 10 paints, one pass of ``--strokes`` on a 190 mm canvas) and the plan painted twice
through the command: with ``--camera`` and ``--replan-every N`` (the rest replanned from the
photo at the first clean after every N strokes), and with ``--replan-every 0`` (photos only).
Printed per image: MSE against the photo of the final photographed canvas (rectified, at the
planning size), both ways, their ratio and the replans made; then the mean ratio with its spread.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import typer
from bench_robot_closed_loop import FACES, ROOT, fitted_calibration, new_world
from typer.testing import CliRunner

from brushbot.core import strokes_file
from brushbot.core.image_io import load_image, read_photo, resize_to_width, save_png
from brushbot.painter import PaintOptions, paint_image
from brushbot.planners.registry import make_planner
from brushbot.robot import calibration as calib
from brushbot.robot.journal import Journal
from brushbot.robot.sim import protocol_sim


def robot_app() -> typer.Typer:
    from brushbot.cli import robot_cmd

    app = typer.Typer()
    robot_cmd.register(app)
    app.callback()(lambda: None)
    return app


def photographed(journal: Journal, size: tuple[int, int]) -> np.ndarray:
    """The last photo's rectified canvas at the planning size (float RGB)."""
    seen = cv2.cvtColor(cv2.imread(journal.photos[-1]["rectified"]), cv2.COLOR_BGR2RGB)
    return cv2.resize(seen.astype(np.float32) / 255.0, size, interpolation=cv2.INTER_AREA)


def paint(app: typer.Typer, strokes: Path, cal_path: Path, every: int, seed: int, state: Path) -> Journal:
    shutil.rmtree(state, ignore_errors=True)
    name = f"rp{every}"
    protocol_sim.register(name, new_world(seed), reset_on_open=False)
    try:
        r = CliRunner().invoke(app, ["robot", "run", str(strokes), "--port", f"sim://{name}", "--camera",
                                     f"simcam://{name}", "--calibration", str(cal_path), "--yes",
                                     "--replan-every", str(every)])
    finally:
        protocol_sim.forget(name)
    if r.exit_code != 0:
        raise SystemExit(f"robot run failed ({r.exit_code}): {r.output[-2000:]}")
    return Journal.load()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=int, default=8)
    ap.add_argument("--strokes", type=int, default=200)
    ap.add_argument("--every", type=int, default=50, help="--replan-every (50 of 200: 4 passes)")
    args = ap.parse_args()
    import torch

    torch.set_num_threads(1)
    images = [ROOT / "examples" / "astronaut.png", *sorted(FACES.glob("*.jpg"))[: args.faces]]
    app = robot_app()
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        os.environ["BRUSHBOT_STATE_DIR"] = str(tmp / "state")
        os.environ["BRUSHBOT_CONFIG_DIR"] = str(tmp / "config")
        cal_path = calib.save(fitted_calibration(), tmp / "calibration.json")
        print(f"{'image':<16} {'open loop MSE':>14} {f'replanned /{args.every}':>16} {'ratio':>7} "
              f"{'replans':>8} {'s':>6}")
        ratios = []
        for i, path in enumerate(images):
            t0 = time.perf_counter()
            img = resize_to_width(load_image(path), 128)
            side = min(img.shape[:2])
            photo = tmp / f"{path.stem}.png"
            save_png(photo, np.round(img[:side, :side] * 255).astype(np.uint8))  # the square sheet
            source = read_photo(photo)
            opts = PaintOptions(strokes=args.strokes, tiles=1, colors=10, size=side, width_mm=190.0, seed=0)
            plan = paint_image(source.image, make_planner("greedy"), opts,
                               meta={"source": source.name, "source_sha256": source.sha256,
                                     "source_path": str(photo), "reward": "cm-l1"})
            strokes = tmp / f"{path.stem}.json"
            strokes_file.save(plan.painting, strokes)
            target = plan.target
            size = (target.shape[1], target.shape[0])
            open_j = paint(app, strokes, cal_path, 0, i, tmp / "state")
            open_mse = float(((photographed(open_j, size) - target) ** 2).mean())
            closed_j = paint(app, strokes, cal_path, args.every, i, tmp / "state")
            closed_mse = float(((photographed(closed_j, size) - target) ** 2).mean())
            made = sum("strokes_file" in e for e in closed_j.replans)
            ratios.append(closed_mse / open_mse)
            print(f"{path.name:<16} {open_mse:14.4f} {closed_mse:16.4f} {ratios[-1]:7.3f} {made:8d} "
                  f"{time.perf_counter() - t0:6.0f}", flush=True)
    r = np.array(ratios)
    print(f"n = {len(r)}: replanned / open MSE mean {r.mean():.3f} (sd {r.std(ddof=1) if len(r) > 1 else 0:.3f}, "
          f"min {r.min():.3f}, max {r.max():.3f}); replanning better on {(r < 1).sum()} of {len(r)}")


if __name__ == "__main__":
    main()
