"""The person at a simulated arm, for previews, scripted runs and benchmarks."""

from __future__ import annotations


class SimulatedHuman:
    """The person at a simulated arm: fills each pot and changes each brush as asked, never pauses."""

    def __init__(self, ser: object) -> None:
        self.ser = ser

    def ask_mix(self, color: int, hex_color: str, share: float, pot: int, ml: float = 0.0,
                previous: str | None = None) -> None:
        self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def change_brush(self, brush_mm: float) -> None:
        self.ser.change_brush(brush_mm)  # type: ignore[attr-defined]

    def confirm_pots(self, pots: list[tuple[int, int, str]]) -> None:
        for pot, _, hex_color in pots:
            self.ser.fill_pot(pot, hex_color)  # type: ignore[attr-defined]

    def progress(self, *args: object) -> None:
        pass

    def pause_requested(self) -> bool:
        return False

    def pause_menu(self) -> str:
        return "continue"

    def note(self, text: str) -> None:
        pass
