"""From photo to painted sheet: `brushbot paint PHOTO --arm` plans painted on the simulated arm.

    python benchmarks/bench_arm_plan.py PHOTO [...] [--people N] [--minutes 30,60,120] [--baseline]

For each photo and budget the plan is made as `paint --arm --minutes M` makes it, compiled for
the arm (the built-in one), estimated and painted on the simulator with every prompt answered.
The sheet is then looked at as a viewer would: MTCNN (the bundled detector, the photo's longer
side at 400 px, faces of 20 px and more, p > 0.5) and its MSE against the photo at the sheet's
resolution. ``--baseline`` adds the plan the arm could paint before brush passes (`paint --tiles
1`, 200 strokes of the one brush, 10 paints; portrait photos do not fit its 200 x 200 mm canvas on
the sheet and count as painted without a face). ``--people N`` adds the first N photos of
``natural/train`` in which MTCNN finds a face (the photos with people). Prints a row per plan
and a table per budget: strokes per brush, arm time split, dips, cleans, prompts, estimate
against the simulator's clock, sheet MSE and faces found.

``--errors`` paints on an arm built unlike its calibration, as ``bench_robot_closed_loop.py`` does
(links ±3 mm, 2° of play, sag, gain and horn errors, a 20 mm longer brush, the sheet tilted 2 mm),
after calibrating it from 9 simulated touches; every plan is made for that fitted calibration.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cv2
import numpy as np
import torch
from bench_robot_closed_loop import NOMINAL, PAPER, fitted_calibration, tilted  # a sibling script

from brushbot.arm_plan import ArmBudget, plan_for_arm
from brushbot.core.image_io import load_image
from brushbot.core.painting import Painting
from brushbot.painter import PaintOptions, paint_image
from brushbot.perception.mtcnn import MTCNN, MTCNNConfig
from brushbot.planners.registry import make_planner
from brushbot.robot import calibration as calib
from brushbot.robot.compiler import CompileOptions, compile_plan
from brushbot.robot.errors import UnreachableError
from brushbot.robot.estimate import SPLIT, estimate
from brushbot.robot.job import connect
from brushbot.robot.journal import Journal
from brushbot.robot.runner import Runner
from brushbot.robot.sim import protocol_sim
from brushbot.robot.sim.arm_errors import ArmErrors
from brushbot.robot.sim.human import SimulatedHuman
from brushbot.robot.sim.world import World

ROOT = Path(__file__).resolve().parents[1]
NATURAL = ROOT.parent / "shared" / "data" / "natural" / "train"
DETECTOR = MTCNNConfig(image_size=400, min_face=20.0)


def people(n: int, detector: MTCNN) -> list[Path]:
    """The first ``n`` natural photos (by name) in which MTCNN finds a face."""
    out: list[Path] = []
    for p in sorted(NATURAL.glob("*.jpg")):
        if len(out) >= n:
            break
        if detector.face_probs(load_image(p))[0] > DETECTOR.threshold:
            out.append(p)
    return out


def simulate(painting: Painting, cal: calib.Calibration, errors: bool = False,
             opts: CompileOptions | None = None) -> tuple[np.ndarray, float, dict]:
    """Paint on a fresh simulated arm: the canvas part of its sheet (RGB), its clock (s), the estimate.
    With ``errors`` the arm is ``bench_robot_closed_loop``'s (its nominal arm built with unmodelled
    errors, the sheet tilted), and ``cal`` is what touching its marks fitted."""
    opts = opts or CompileOptions()
    plan = compile_plan(painting, cal, opts)
    est = estimate(plan)
    if errors:
        world = World(cal=NOMINAL, errors=ArmErrors.unmodelled(), true_paper=tilted(PAPER, 2.0), px_per_mm=2.0,
                      brush_mm=cal.brush_mm)
    else:
        world = World(cal=cal, px_per_mm=2.0, brush_mm=cal.brush_mm)
    protocol_sim.register("bench-arm", world)
    link = connect("sim://bench-arm")
    journal = Journal(strokes_path="-", strokes_sha256="", calibration_path=None, calibration_sha256=cal.sha256(),
                      port="sim://bench-arm", options={}, total_steps=len(plan.steps), path="/dev/null")
    try:
        Runner(plan, painting, cal, opts, link, journal, SimulatedHuman(link.ser), est.step_s).run()
        clock = float(protocol_sim.entry("bench-arm")["fw"].skew)
    finally:
        link.ser.close()
        protocol_sim.forget("bench-arm")
    cleans, dips = sum(est.cleans.values()), sum(est.dips.values())
    info = {"strokes": est.strokes, "per_brush": {f"{w:g}": n for w, n in sorted(est.strokes_per_brush.items())},
            "arm_s": est.total_s, "job_s": est.total_s + est.human_s,
            "split": {k: est.split_s[k] for k in SPLIT}, "dips": dips, "cleans": cleans,
            "mixes": est.mixes, "restores": est.restores, "brush_changes": est.brush_changes,
            "paints": len(est.strokes_per_color)}
    return world.canvas_image(painting.canvas), clock, info


def look(sheet: np.ndarray, photo: np.ndarray, detector: MTCNN) -> tuple[float, float]:
    """(face probability on the sheet, MSE of the sheet against the photo at the sheet's size)."""
    h, w = sheet.shape[:2]
    ref = cv2.resize(photo.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
    s = sheet.astype(np.float32) / 255.0
    return float(detector.face_probs(s)[0]), float(np.mean((s - ref) ** 2))


def run_one(path: Path, label: str, cal: calib.Calibration, detector: MTCNN, minutes: float | None,
            sheets: Path | None = None, errors: bool = False) -> dict:
    """One plan: the baseline (``minutes`` None) or `paint --arm --minutes M`, painted and looked at."""
    photo = load_image(path)
    t = time.perf_counter()
    if minutes is None:
        painting = paint_image(photo, make_planner("greedy"), PaintOptions(tiles=1)).painting
    else:
        painting = plan_for_arm(photo, make_planner("greedy"), PaintOptions(), ArmBudget(minutes=minutes),
                                calibration=cal).result.painting
    row = {"photo": path.name, "plan": label, "plan_s": time.perf_counter() - t, "painted": False, "face": 0.0}
    try:
        sheet, clock, info = simulate(painting, cal, errors)
    except UnreachableError as exc:
        return {**row, "error": str(exc)[:80]}
    p, err = look(sheet, photo, detector)
    if sheets is not None:
        sheets.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(sheets / f"{path.stem}-{label.replace(' ', '')}.png"), sheet[..., ::-1])
    return {**row, **info, "painted": True, "clock_s": clock, "face": p, "mse": err}


def mm_ss(s: float) -> str:
    return f"{int(s) // 60}:{int(s) % 60:02d}"


def summary(rows: list[dict], label: str, base: dict[str, float]) -> None:
    sel = [r for r in rows if r["plan"] == label]
    done = [r for r in sel if r["painted"]]
    found = sum(r["face"] > DETECTOR.threshold for r in sel)
    print(f"\n### {label}: {len(sel)} photos, {len(done)} painted, face found on {found} sheets "
          f"({found / max(len(sel), 1):.0%})")
    if not done:
        return
    mean = {k: float(np.mean([r[k] for r in done])) for k in ("strokes", "arm_s", "job_s", "dips", "cleans",
                                                               "mixes", "restores", "mse")}
    ratios = [r["mse"] / base[r["photo"]] for r in done if r["photo"] in base]
    est = [r["arm_s"] / r["clock_s"] - 1 for r in done]
    per_brush: dict[str, list[int]] = {}
    for r in done:
        for w, n in r["per_brush"].items():
            per_brush.setdefault(w, []).append(n)
    split = {k: float(np.mean([r["split"][k] for r in done])) for k in SPLIT}
    print(f"- strokes {mean['strokes']:.0f} (" + ", ".join(f"{w} mm {np.mean(v):.0f}" for w, v in
                                                          sorted(per_brush.items(), key=lambda x: -float(x[0])))
          + f"); job {mm_ss(mean['job_s'])} = arm {mm_ss(mean['arm_s'])} + person at prompts")
    print("- arm time split: " + ", ".join(f"{k} {mm_ss(v)}" for k, v in split.items()))
    print(f"- dips {mean['dips']:.0f}, cleans {mean['cleans']:.0f} ({mean['cleans'] / mean['strokes']:.2f} a stroke), "
          f"mixes {mean['mixes']:.1f}, set-aside pots put back {mean['restores']:.1f}")
    print(f"- estimated arm time against the simulator's clock (its wire included): {np.mean(est):+.1%} "
          f"(worst {max(est, key=abs):+.1%})")
    print(f"- sheet MSE {mean['mse']:.4f}" + (f"; against the baseline's sheet {np.median(ratios):.2f}x median "
                                               f"(n = {len(ratios)})" if ratios else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("photos", nargs="*", type=Path)
    ap.add_argument("--people", type=int, default=0, help="add the first N natural photos with a face")
    ap.add_argument("--skip", type=int, default=0, help="skip the first N of those (held out for tuning)")
    ap.add_argument("--minutes", default="60")
    ap.add_argument("--baseline", action="store_true")
    ap.add_argument("-o", "--out", type=Path, default=None, help="rows as JSON")
    ap.add_argument("--sheets", type=Path, default=None, help="save each simulated sheet here")
    ap.add_argument("--errors", action="store_true", help="an arm built unlike its calibration, calibrated by touch")
    args = ap.parse_args()
    torch.set_num_threads(1)
    detector = MTCNN(DETECTOR)
    photos = list(args.photos) + people(args.skip + args.people, detector)[args.skip:] if args.people else args.photos
    cal = fitted_calibration() if args.errors else calib.load(None)
    rows: list[dict] = []
    for path in photos:
        if args.baseline:
            rows.append(run_one(path, "baseline", cal, detector, None, args.sheets, args.errors))
        for m in (float(x) for x in args.minutes.split(",")):
            rows.append(run_one(path, f"{m:g} min", cal, detector, m, args.sheets, args.errors))
        for r in rows[-(len(args.minutes.split(",")) + args.baseline):]:
            print(f"{r['photo']:>14} {r['plan']:>9}: " + (f"{r['strokes']} strokes, job {mm_ss(r['job_s'])}, "
                  f"cleans {r['cleans']}, face {r['face']:.2f}, MSE {r['mse']:.4f}" if r["painted"] else
                  r.get("error", "")), flush=True)
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))
    base = {r["photo"]: r["mse"] for r in rows if r["plan"] == "baseline" and r["painted"]}
    for label in dict.fromkeys(r["plan"] for r in rows):
        summary(rows, label, base)


if __name__ == "__main__":
    main()
