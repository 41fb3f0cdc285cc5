"""Markdown tables from an evaluation's summary.json (for docs/RESULTS.md).

    python tools/results_tables.py out/eval-faces-val > tables.md

Only tables and numbers: the reading of them against the paper's claim is for a person to write.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

#: Stroke counts of the quality table (the content-masking benchmark's and the paper's grid).
QUALITY_AT = (10, 30, 50, 100, 200, 750)


def _value_at(steps: list[int], curve: list[float], n: int) -> float | None:
    return curve[steps.index(n)] if n in steps else None


def _fmt(v: float | None, spec: str) -> str:
    return "–" if v is None else format(v, spec)


def face_table(s: dict[str, Any]) -> str:
    budgets = [b for b in (10, 30, 50, 100, 200, 300, 500) if b < s["strokes"]] + [s["strokes"]]
    head = "| planner | " + " | ".join(f"≤ {b}" for b in budgets) + " |"
    lines = [head, "|---" * (len(budgets) + 1) + "|"]
    for p, c in s["curves"].items():
        vals = [_fmt(_value_at(s["steps"], c["face_within"], b), ".1%") for b in budgets]
        lines.append(f"| {p} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def quality_table(s: dict[str, Any], metric: str, spec: str) -> str:
    at = [n for n in QUALITY_AT if n < s["strokes"]] + [s["strokes"]]
    lines = ["| planner | " + " | ".join(f"{n}" for n in at) + " |", "|---" * (len(at) + 1) + "|"]
    for p, c in s["curves"].items():
        cells = [_fmt(_value_at(s["steps"], c[metric], n), spec) for n in at]
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary_table(s: dict[str, Any]) -> str:
    lines = ["| planner | images | final MSE | PSNR dB | SSIM | CM-MSE | feature distance* | paint time s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in s["planners"]:
        f = r["final"]
        lines.append(f"| {r['planner']} | {r['images']} | {f['mse']:.4f} | {f['psnr']:.2f} | "
                     f"{f['ssim']:.3f} | {f['cm_mse']:.4f} | {r['feature_distance']:.1f} | "
                     f"{r['paint_seconds']:.0f} |")
    return "\n".join(lines)


def markdown(s: dict[str, Any]) -> str:
    parts = [
        f"Command: `{s['command']}` — {s['images']} images, {s['strokes']} strokes, "
        f"MTCNN threshold {s['threshold']}.",
        "### Paintings with a face detected within N strokes (MTCNN)", face_table(s),
        "### Mean MSE after N strokes", quality_table(s, "mse", ".4f"),
        "### Mean content-weighted MSE after N strokes", quality_table(s, "cm_mse", ".4f"),
        "### Mean SSIM after N strokes", quality_table(s, "ssim", ".3f"),
        "### Final paintings", summary_table(s),
        f"\\* {s['feature_distance_label']}. Scoring took {s['score_seconds']:.0f} s.",
    ]
    return "\n\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="Markdown tables from a brushbot evaluate output folder.")
    ap.add_argument("folder", type=Path)
    args = ap.parse_args(argv)
    print(markdown(json.loads((args.folder / "summary.json").read_text())), end="")


if __name__ == "__main__":
    main()
