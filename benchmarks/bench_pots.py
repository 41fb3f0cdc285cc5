"""The person's side of an arm job: how often the arm stops to ask for paint, against the target.

    python benchmarks/bench_pots.py --plans-only --cache BEFORE   # with the code before, once
    python benchmarks/bench_pots.py --before BEFORE --cache NOW [PHOTO ...] [--people 8] [--minutes 60]

For the photos (default: the astronaut and the first 8 photos of ``natural/train`` with a face,
found as bench_arm_plan finds them) the plan ``paint --arm --minutes M`` makes is compiled and
printed per job: paints, brushes, mixes, set-aside pots put back, stops (times the arm parks for
the person to see to the pots), all against paints x brushes, cleans a stroke, the largest amount
of one paint, the job time, and, painted on the simulator, the sheet's MSE against the photo.
Three rows a photo, side by side: ``before`` (the plan in ``--before``, made by the earlier code,
compiled as it compiled: one pot action a stop, the colour order blind to pots), ``same plan``
(that plan compiled now; not painted: the order keeps occlusion exact) and ``now`` (the plan this
code makes, compiled now). Plans are slow to make, so each is kept in its cache (strokes.json).

Measured at 60 minutes on those 9 photos, means: before 38.8 stops for 10 mixes + 33.8 pots put
back, 0.175 cleans a stroke, 968 strokes, job 58:52, sheet MSE 0.00760; same plan 27.4 stops for
10 + 28.4, 0.213 cleans, 60:22; now 27.9 stops (within paints x brushes = 30 on 7 of 9) for
10 + 29.1, 0.226 cleans, 916 strokes, 60:02, sheet MSE 1.013 x before's (median, 0.996-1.027);
faces on 2 sheets of 9 both ways.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from bench_arm_plan import DETECTOR, look, mm_ss, people, simulate

from brushbot.arm_plan import ArmBudget, plan_for_arm
from brushbot.core import strokes_file
from brushbot.core.image_io import load_image
from brushbot.core.painting import Painting
from brushbot.painter import PaintOptions
from brushbot.perception.mtcnn import MTCNN
from brushbot.planners.registry import make_planner
from brushbot.robot import calibration as calib
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.estimate import estimate

ROOT = Path(__file__).resolve().parents[1]


def cached_plan(photo: Path, minutes: float, cache: Path, cal: calib.Calibration) -> Painting:
    """The arm plan for ``photo`` at ``minutes``, made once and kept in ``cache``."""
    path = cache / f"{photo.stem}-{minutes:g}min.json"
    if path.exists():
        return strokes_file.load(path)
    painting = plan_for_arm(load_image(photo), make_planner("greedy"), PaintOptions(), ArmBudget(minutes=minutes),
                            calibration=cal).result.painting
    cache.mkdir(parents=True, exist_ok=True)
    strokes_file.save(painting, path)
    return painting


def job_row(painting: Painting, cal: calib.Calibration, opts: CompileOptions) -> dict:
    """What the person is asked for in this job, compiled with ``opts``."""
    plan = compile_plan(painting, cal, opts)
    e = estimate(plan)
    asked = [p for p in plan.prompts.values() if p.kind != "brush"]
    paints, brushes = len(e.strokes_per_color), len(e.strokes_per_brush)
    cleans = sum(e.cleans.values())
    return {"paints": paints, "brushes": brushes, "mixes": e.mixes, "restores": e.restores, "stops": e.stops,
            "target": paints * brushes, "cleans": cleans, "strokes": e.strokes,
            "cleans_a_stroke": cleans / max(e.strokes, 1), "most_ml": max(p.ml for p in asked), "job_s": e.job_s}


def show(row: dict) -> str:
    return (f"{row['photo']:>14} {row['plan']:>9}: {row['strokes']} strokes, paints {row['paints']} x brushes "
            f"{row['brushes']} = {row['target']}; stops {row['stops']} for {row['mixes']} mixes + {row['restores']} "
            f"put back, cleans {row['cleans_a_stroke']:.3f} a stroke, largest paint {row['most_ml']:.0f} ml, "
            f"job {mm_ss(row['job_s'])}" + (f", sheet MSE {row['mse']:.5f}" if "mse" in row else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("photos", nargs="*", type=Path)
    ap.add_argument("--people", type=int, default=8)
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--cache", type=Path, required=True, help="plans made by this code")
    ap.add_argument("--before", type=Path, default=None, help="plans made by the earlier code")
    ap.add_argument("--plans-only", action="store_true", help="only make the plans of --cache")
    ap.add_argument("--no-sim", action="store_true", help="do not paint on the simulator (no sheet MSE)")
    ap.add_argument("-o", "--out", type=Path, default=None, help="rows as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    detector = MTCNN(DETECTOR)
    photos = list(args.photos) or [ROOT / "examples" / "astronaut.png"]
    found = args.cache / "people.json"
    if args.people:
        if not found.exists():
            args.cache.mkdir(parents=True, exist_ok=True)
            found.write_text(json.dumps([str(p) for p in people(args.people, detector)]))
        photos += [Path(p) for p in json.loads(found.read_text())[: args.people]]
    cal = calib.load(None)
    earlier = CompileOptions(pots_weight=0.0, pots_per_stop=1)
    rows = []
    for photo in photos:
        if args.plans_only:
            print(f"{photo.name}: {len(cached_plan(photo, args.minutes, args.cache, cal))} strokes", flush=True)
            continue
        image = load_image(photo)
        jobs = [("now", cached_plan(photo, args.minutes, args.cache, cal), CompileOptions(), True)]
        if args.before is not None:
            old = strokes_file.load(args.before / f"{photo.stem}-{args.minutes:g}min.json")
            jobs[:0] = [("before", old, earlier, True), ("same plan", old, CompileOptions(), False)]
        for label, painting, opts, paint in jobs:
            row = {"photo": photo.name, "plan": label, **job_row(painting, cal, opts)}
            if paint and not args.no_sim:
                sheet, _, _ = simulate(painting, cal, opts=opts)
                row["face"], row["mse"] = look(sheet, image, detector)
            rows.append(row)
            print(show(row), flush=True)
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))
    for label in dict.fromkeys(r["plan"] for r in rows):
        sel = [r for r in rows if r["plan"] == label]
        mean = {k: float(np.mean([r[k] for r in sel])) for k in ("strokes", "stops", "mixes", "restores", "target",
                                                                  "cleans_a_stroke", "job_s")}
        met = sum(r["stops"] <= r["target"] for r in sel)
        faces = sum(r.get("face", 0.0) > DETECTOR.threshold for r in sel)
        acts = sum(r["mixes"] + r["restores"] <= r["target"] for r in sel)
        print(f"\n{label} ({len(sel)} jobs): {mean['strokes']:.0f} strokes; stops {mean['stops']:.1f} for "
              f"{mean['mixes']:.1f} mixes + {mean['restores']:.1f} put back, against paints x brushes "
              f"{mean['target']:.1f}: stops within it on {met} of {len(sel)}, pot actions on {acts}; cleans "
              f"{mean['cleans_a_stroke']:.3f} a stroke; job {mm_ss(mean['job_s'])}"
              + (f"; sheet MSE {np.mean([r['mse'] for r in sel]):.5f}, faces {faces}"
                 if "mse" in sel[0] else ""))


if __name__ == "__main__":
    main()
