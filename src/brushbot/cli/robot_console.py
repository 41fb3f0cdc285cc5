"""The robot commands' terminal: mixing prompts, the pot check, progress, the Ctrl-C pause menu."""

from __future__ import annotations

import typer
from rich.console import Console
from rich.progress import Progress

from brushbot.robot.job import Job
from brushbot.robot.passes import prompt_text
from brushbot.robot.plan import Prompt

console = Console(highlight=False)


def fmt_time(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}h{s // 60 % 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def swatch(hex_color: str) -> str:
    return f"[on {hex_color}]      [/]"


class ConsoleUI:
    """Prompts, progress and the Ctrl-C pause menu on the terminal."""

    def __init__(self, job: Job, link_serial: object, progress: Progress, task: int, yes: bool = False) -> None:
        self.job, self.bar, self.task = job, progress, task
        self.fill = getattr(link_serial, "fill_pot", None)  # the simulator's "human" fills pots
        self.sim_brush = getattr(link_serial, "change_brush", None)  # ... and changes brushes
        self.yes = yes  # every prompt answered as done (scripted and simulated runs)
        self.interrupted = False
        self.at_prompt = False  # Ctrl-C at a prompt stops at once (the arm is parked there)

    def follow(self, job: Job) -> None:
        """The job goes on with a replanned plan: its prompts are the ones asked from now on."""
        self.job = job

    def _asked(self) -> Prompt | None:
        """The prompt the runner is at: the job's next step (the runner asks before doing it)."""
        plan, k = self.job.plan, self.job.journal.done
        return plan.prompts.get(plan.steps[k].unit) if k < len(plan.steps) else None

    def _prompt(self, text: str, default: str) -> str:
        if self.yes:
            console.print(f"{text} [dim](--yes: done)[/]")
            return default
        self.at_prompt = True
        try:
            return str(typer.prompt(text, default=default, show_default=bool(default), prompt_suffix=" "))
        except typer.Abort:  # click turns Ctrl-C / end of input into Abort
            raise KeyboardInterrupt from None
        finally:
            self.at_prompt = False

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        self.bar.stop()
        p = self._asked()
        console.print(f"\n{swatch(hex_color)}  colour {color + 1}: [bold]{hex_color}[/] ({share:.0%} of the painting)")
        self._prompt(f"{prompt_text(self.job.plan, p)}, then press Enter" if p is not None
                     else f"Mix this paint and put it in pot {pot + 1}, then press Enter", "")
        if self.fill is not None:
            self.fill(pot, hex_color)
        self.bar.start()

    def change_brush(self, brush_mm: float) -> None:
        self.bar.stop()
        p = self._asked()
        self._prompt(f"\n{prompt_text(self.job.plan, p) if p is not None else f'put the {brush_mm:g} mm brush in'}"
                     ", then press Enter", "")
        if self.sim_brush is not None:
            self.sim_brush(brush_mm)
        self.bar.start()

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        self.bar.stop()
        console.print("\nbefore going on, check the pots (stir or top up paint that dried):")
        for pot, color, hex_color in pots:
            console.print(f"  pot {pot + 1}: {swatch(hex_color)} colour {color + 1} [bold]{hex_color}[/]")
        self._prompt("Each pot holds the paint shown? Press Enter", "")
        if self.fill is not None:
            for pot, _, hex_color in pots:
                self.fill(pot, hex_color)
        self.bar.start()

    def progress(self, done: int, total: int, strokes_done: int, strokes_total: int, eta_s: float) -> None:
        self.bar.update(self.task, completed=strokes_done, total=strokes_total,
                             eta=fmt_time(eta_s))

    def pause_requested(self) -> bool:
        return self.interrupted

    def pause_menu(self) -> str:
        self.interrupted = False
        self.bar.stop()
        console.print("\n[bold]paused[/] (brush up)")
        choice = ""
        while choice not in ("c", "r", "s", "p"):
            choice = self._prompt("[c]ontinue, [r]e-dip, [s]kip next stroke, [p]ark and quit",
                                  "c").strip().lower()[:1]
        self.bar.start()
        return {"c": "continue", "r": "redip", "s": "skip", "p": "park"}[choice]

    def note(self, text: str) -> None:
        console.print(text)
