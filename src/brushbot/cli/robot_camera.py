"""The camera's commands: `robot markers` (the page to print), `robot stroke-test` (measure the
brush from a photographed test sheet), and the photos and replans of `robot run --camera`."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer
from PIL import Image

from brushbot.cli.robot_console import console
from brushbot.core.atomic import atomic_path
from brushbot.robot.camera.markers import MarkerLayout, printable_page

if TYPE_CHECKING:
    from brushbot.robot.camera.looking_run import Eye

#: The marker page's resolution: 300 dpi.
PAGE_PX_PER_MM = 300 / 25.4
#: Replans in a job unless --replan-every says otherwise (4 passes: bench_robot_closed_loop.py).
PASSES = 4


def camera_eye(spec: str | None) -> Eye | None:
    """The camera ``spec`` (None: no camera) and how its photos and replans are shown; the camera
    is opened now, so a wrong one fails before anything moves."""
    if spec is None:
        return None
    from brushbot.robot.camera.looking_run import Eye
    from brushbot.robot.camera.source import open_camera

    return Eye(open_camera(spec), _report)


def _report(kind: str, e: dict) -> None:
    if kind == "photo":
        seen = f"mse {e['mse']:.4f} against the plan" if "mse" in e else e["error"]
        console.print(f"photo after {e['strokes']} strokes: {seen} ({e['photo']})")
    elif "not_replanned" in e:
        console.print(f"not replanned after {e['after_strokes']} strokes: {e['not_replanned']}")
    else:
        console.print(f"replanned the {e['strokes']} strokes left for the {e['brush_mm']:g} mm brush from the "
                      f"photo after {e['after_strokes']} strokes ({e['seconds']:.1f} s): {e['strokes_file']}")


def replan_settings(strokes: Path, camera: str | None, target: Path | None, every: int | None) -> dict | None:
    """What ``robot run`` journals of replanning (None: off, and the user is told why)."""
    from brushbot.core import strokes_file
    from brushbot.robot.camera.replan import ReplanSettings, find_target

    if camera is None:
        if target is not None or every is not None:
            raise typer.BadParameter("--target and --replan-every need --camera", param_hint="--camera")
        return None
    if every is not None and every < 0:
        raise typer.BadParameter("--replan-every must be 0 (never) or more strokes", param_hint="--replan-every")
    painting = strokes_file.load(strokes)
    n = every if every is not None else -(-len(painting) // PASSES)
    if n == 0:
        return None
    path, why = find_target(painting, target, strokes)
    if path is None:
        console.print(f"[yellow]replanning off: {why}[/]")
        return None
    console.print(f"painting in passes of {n} strokes, the rest replanned after each from the photo, "
                  f"towards {path}")
    return ReplanSettings(n, path).to_dict()


def markers_cmd(
    out: Path = typer.Argument(..., help="PNG to write (300 dpi, A4): print it at 100 %."),
) -> None:
    """Write the page of ArUco markers to print, cut out and tape around the sheet."""
    if out.suffix.lower() != ".png":
        raise typer.BadParameter("the marker page is written as PNG (name it *.png)", param_hint="OUT")
    layout = MarkerLayout()
    page = printable_page(layout, PAGE_PX_PER_MM)
    with atomic_path(out) as tmp:
        Image.fromarray(page).save(tmp, dpi=(300, 300))
    console.print(f"wrote {out}: 8 markers, black squares {layout.marker_mm:g} mm; tape each "
                  f"{layout.gap_mm:g} mm outside the sheet's corner or edge it is labelled with")


class _StrokeTestUI:
    """The stroke test's only prompt: dark paint in the pot (the simulator's human fills it)."""

    def __init__(self, link_serial: object) -> None:
        self.fill = getattr(link_serial, "fill_pot", None)
        self.sim_brush = getattr(link_serial, "change_brush", None)
        self.asked = False

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        if self.fill is not None:
            self.fill(pot, hex_color)
        elif not self.asked:
            typer.prompt(f"Put a dark paint ({hex_color} or similar) in pot {pot + 1} and a blank sheet "
                         "down, then press Enter", default="", show_default=False)
        self.asked = True

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        pass

    def change_brush(self, brush_mm: float) -> None:
        if self.sim_brush is not None:
            self.sim_brush(brush_mm)
        else:
            typer.prompt(f"Put the {brush_mm:g} mm brush in the gripper, then press Enter", default="",
                         show_default=False)

    def progress(self, *args: object) -> None:
        pass

    def pause_requested(self) -> bool:
        return False

    def pause_menu(self) -> str:
        return "continue"

    def note(self, text: str) -> None:
        console.print(text)


def stroke_test_cmd(
    port: str = typer.Option(..., "--port", help="Serial port or URL of the arm."),
    camera: str = typer.Option(..., "--camera", help="Webcam index, stream URL or simcam://NAME."),
    calibration: Path | None = typer.Option(None, "--calibration", help="Calibration JSON (default: saved)."),
    out: Path | None = typer.Option(None, "--out", help="Stroke model JSON (default: stroke-model.json "
                                    "next to the saved calibration)."),
    width: float | None = typer.Option(None, "--width", help="With --save: the stroke width wanted (mm; "
                                       "default the calibration's brush width)."),
    save: bool = typer.Option(False, "--save", help="Set the calibration's press depth for that width and "
                              "its paint budget to the measured run-out."),
) -> None:
    """Paint test strokes (press depths, one long run from a dip), photograph them, fit the brush."""
    from dataclasses import replace

    from brushbot.robot import calibration as calib
    from brushbot.robot import stroke_test
    from brushbot.robot.camera.rectify import rectify
    from brushbot.robot.camera.source import open_camera
    from brushbot.robot.camera.stroke_fit import fit
    from brushbot.robot.job import connect

    cal = calib.load(calibration)
    sheet = stroke_test.layout(cal)
    take = open_camera(camera)
    link = connect(port)
    try:
        stroke_test.paint(sheet, cal, link, _StrokeTestUI(link.ser))
    finally:
        link.ser.close()
    photo = take()
    r = rectify(photo, cal.paper.width_mm, cal.paper.height_mm, px_per_mm=5.0)
    model = fit(r.sheet, 5.0, sheet)
    target = out or calib.config_dir() / "stroke-model.json"
    model.save(target)
    with atomic_path(target.with_suffix(".jpg")) as tmp:
        Image.fromarray(photo[..., ::-1]).save(tmp, quality=90)
    console.print("press mm  " + " ".join(f"{v:5.2f}" for v in model.press_mm))
    console.print("width mm  " + " ".join(f"{v:5.2f}" for v in model.width_mm))
    console.print(f"thinning {model.thin_per_mm * 100:.3f} % per mm painted; one dip covers {model.run_out_mm:.0f} mm "
                  f"(calibration: {cal.paint_budget_mm:.0f} mm); model: {target}")
    if save:
        w = width if width is not None else cal.brush_mm
        new = replace(cal, press_mm=round(model.press_for(w), 2), brush_mm=w, paint_budget_mm=model.run_out_mm)
        path = calib.save(new, calibration)
        console.print(f"saved {path}: press {new.press_mm:.2f} mm for {w:g} mm strokes, "
                      f"a dip every {new.paint_budget_mm:.0f} mm")
