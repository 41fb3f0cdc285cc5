"""The camera loop's eye: how well does a simulated webcam photo come back to the sheet's colours?

    python benchmarks/bench_robot_camera.py [--n 20] [--picture docs/images/robot-camera.jpg]

Each trial paints three patches of random colour on a blank simulated sheet, photographs it with
a randomly varied camera and lamp (the corners' placement jittered by 3 % of the photo, vignette
0.1-0.4, side falloff 0-0.3, light colour gains 0.75-1.05, another noise seed) and rectifies it
(camera/rectify.py). Printed: markers found, their reprojection error (mm), and each patch's
colour error after correction (the largest channel error, 0-255 levels): mean, sd, max over n.
``--picture`` also paints the 200-stroke astronaut on the simulated arm, photographs it and
writes photo | rectified canvas | difference from the plan side by side (docs/ROBOT.md).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import cv2
import numpy as np

from brushbot.robot.camera.rectify import rectify
from brushbot.robot.sim.camera import CameraModel, photograph
from brushbot.robot.sim.world import World

ROOT = Path(__file__).resolve().parents[1]


def trial(seed: int) -> tuple[int, float, list[float]]:
    rng = np.random.default_rng(seed)
    world = World()
    boxes = [(40, 40, 160, 160), (220, 60, 360, 180), (120, 240, 300, 360)]  # px at 2 px/mm
    colours = rng.integers(0, 256, (3, 3))
    for (x0, y0, x1, y1), c in zip(boxes, colours, strict=True):
        world.image[y0:y1, x0:x1] = c
    base = CameraModel()
    quad = tuple((x + rng.uniform(-0.03, 0.03), y + rng.uniform(-0.03, 0.03)) for x, y in base.quad)
    model = CameraModel(quad=quad, vignette=rng.uniform(0.1, 0.4), side_falloff=rng.uniform(0.0, 0.3),
                        light_gain=tuple(rng.uniform(0.75, 1.05, 3)), seed=seed)
    r = rectify(photograph(world, model=model), world.paper.width_mm, world.paper.height_mm,
                px_per_mm=world.px_per_mm)
    errs = []
    for (x0, y0, x1, y1), c in zip(boxes, colours, strict=True):
        seen = r.sheet[y0 + 10 : y1 - 10, x0 + 10 : x1 - 10].reshape(-1, 3).mean(0) * 255
        errs.append(float(np.abs(seen - c).max()))
    return len(r.found), r.reproj_mm, errs


def picture(out: Path) -> None:
    from brushbot.core import strokes_file
    from brushbot.core.image_io import load_image
    from brushbot.painter import PaintOptions, paint_image
    from brushbot.planners.registry import make_planner
    from brushbot.robot.camera.compare import crop_canvas, expected_canvas, strokes_painted
    from brushbot.robot.compiler import CompileOptions
    from brushbot.robot.job import connect, prepare
    from brushbot.robot.runner import Runner
    from brushbot.robot.sim import protocol_sim
    from brushbot.robot.sim.human import SimulatedHuman

    with tempfile.TemporaryDirectory() as tmp:
        os.environ["BRUSHBOT_STATE_DIR"] = str(Path(tmp) / "state")
        os.environ["BRUSHBOT_CONFIG_DIR"] = str(Path(tmp) / "config")
        painting = paint_image(load_image(ROOT / "examples" / "astronaut.png"), make_planner("greedy"),
                               PaintOptions(strokes=200, tiles=1, size=256)).painting
        strokes = Path(tmp) / "strokes.json"
        strokes_file.save(painting, strokes)
        job = prepare(strokes, None, "sim://pic", CompileOptions(), journal_path=os.devnull)
        world = World()
        protocol_sim.register("pic", world, reset_on_open=False)
        link = connect("sim://pic")
        human = SimulatedHuman(link.ser)
        Runner(job.plan, job.painting, job.cal, job.opts, link, job.journal, human, job.est.step_s).run()
        link.ser.close()
    photo = photograph(world)
    p = job.cal.paper
    r = rectify(photo, p.width_mm, p.height_mm, px_per_mm=2.0)
    seen = crop_canvas(r.sheet, 2.0, (p.width_mm, p.height_mm), (painting.canvas.width_mm, painting.canvas.height_mm))
    want = expected_canvas(painting, strokes_painted(job.plan, painting, len(job.plan.steps), []), seen.shape[1])
    seen = seen[: want.shape[0]]
    diff = np.repeat(1.0 - np.abs(seen - want).max(-1, keepdims=True), 3, -1)
    h = seen.shape[0]
    small = cv2.resize(photo, (int(photo.shape[1] * h / photo.shape[0]), h), interpolation=cv2.INTER_AREA)
    row = [small] + [cv2.cvtColor((np.clip(v, 0, 1) * 255).astype(np.uint8), cv2.COLOR_RGB2BGR) for v in (seen, diff)]
    gap = np.full((h, 8, 3), 255, np.uint8)
    cv2.imwrite(str(out), np.concatenate([row[0], gap, row[1], gap, row[2]], 1), [cv2.IMWRITE_JPEG_QUALITY, 85])
    print(f"wrote {out}: photo | rectified canvas | difference (dark = differs); "
          f"MSE {float(((seen - want) ** 2).mean()):.4f}, markers {len(r.found)}, reprojection {r.reproj_mm:.2f} mm")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--picture", type=Path, default=None)
    args = ap.parse_args()
    found, reproj, errs = zip(*(trial(s) for s in range(args.n)), strict=True)
    e = np.concatenate(errs)
    print(f"n = {args.n} photos, {len(e)} patches")
    print(f"{'markers found':<28} {'reprojection mm':>16} {'patch error (levels)':>28}")
    print(f"{f'min {min(found)} of 8':<28} {f'mean {np.mean(reproj):.2f} max {np.max(reproj):.2f}':>16} "
          f"{f'mean {e.mean():.1f} sd {e.std(ddof=1):.1f} max {e.max():.1f}':>28}")
    if args.picture is not None:
        picture(args.picture)


if __name__ == "__main__":
    main()
