"""Mutation check for the robot layer: break each guarded thing on purpose, in a temporary copy of
the repository, and show that its tests fail.

    python tests/robot_mutations.py            # every mutation (a few minutes)
    python tests/robot_mutations.py wrong-pot  # only the named ones

Each mutation is an exact text replacement (the script stops if the code it targets moved) plus
the tests that must catch it; the copy's ``src`` goes first on ``PYTHONPATH``, so the mutated code
is what the tests (and the processes they start) import. Exit status 1 if any mutant survives.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOT = "src/brushbot/robot/"


@dataclass(frozen=True)
class Mutation:
    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


MUTATIONS = (
    Mutation("firmware-dedup", ROBOT + "firmware/protocol.c", "if (seq == motion_last_done || motion_recent(seq)) {",
             "if (0) {",
             ("tests/test_robot_firmware.py",)),
    Mutation("simulator-dedup", ROBOT + "sim/device.py", "if seq == self.last_done or seq in self.recent:",
             "if False:",
             ("tests/test_robot_protocol.py",)),
    Mutation("firmware-ignores-prev", ROBOT + "firmware/protocol.c", "if (prev && prev != motion_last_accepted) {",
             "if (0) {", ("tests/test_robot_firmware.py",)),
    Mutation("simulator-ignores-prev", ROBOT + "sim/device.py", "if prev and prev != self.last_accepted:",
             "if False:", ("tests/test_robot_sim.py::test_exactly_once_under_faults",)),
    Mutation("soft-start-harsh", ROBOT + "firmware/main.c", "SOFT_PWM(80, 450);", "SOFT_PWM(250, 250);",
             ("tests/test_robot_firmware.py",)),
    Mutation("resume-ignores-last", ROBOT + "runner.py", "and st.last in seqs:", "and False:",
             ("tests/test_robot_sim.py::test_resume_trusts_the_boards_last_move_after_a_lost_ack",)),
    Mutation("wrong-pot", ROBOT + "compiler.py", "p = np.asarray(c.pots[pot], dtype=np.float64)",
             "p = np.asarray(c.pots[(pot + 1) % len(c.pots)], dtype=np.float64)",
             ("tests/test_robot_sim.py::test_simulated_painting_matches_the_planned_render",)),
    Mutation("resume-skips-pots", ROBOT + "runner.py", "        if pots:\n            self.ui.confirm_pots(pots)",
             "        if False:\n            self.ui.confirm_pots(pots)",
             ("tests/test_robot_fit.py::test_painting_on_an_arm_with_errors_after_touch_calibration",)),
    Mutation("no-backlash-compensation", ROBOT + "backlash.py", "if not self.half.any():", "if True:",
             ("tests/test_robot_fit.py::test_five_touches_fit_tool_gains_and_heights",)),
    Mutation("no-progress-log", ROBOT + "journal.py", "fd = os.open(self.log_path",
             "return\n        fd = os.open(self.log_path",
             ("tests/test_robot_killed_host.py::test_moves_logged_after_the_last_save_survive_a_kill",)),
    Mutation("firmware-no-ramps", ROBOT + "firmware/motion.c", "uint16_t cap = (uint16_t)(step + MAX_ACCEL);",
             "uint16_t cap = top;", ("tests/test_robot_firmware.py",)),
    Mutation("firmware-no-corners", ROBOT + "firmware/motion.c",
             "leave = motion_queued ? corner(d, speed10, &queue[q_head]) : 0;",
             "leave = motion_queued ? corner(d, speed10, &queue[q_head]) * 0 : 0;",
             ("tests/test_robot_firmware.py",)),
    Mutation("simulator-no-ramps", ROBOT + "servo.py", "min(step + ACCEL, top)", "top",
             ("tests/test_robot_protocol.py",)),
    Mutation("calibrate-watchdog-on", ROBOT + "calibration_run.py", 'for op, args in (("W", (0,)), ("R", ())):',
             "for op, args in ():", ("tests/test_robot_calibrate.py::test_calibrate_at_human_pace_then_parks",)),
)


def _copy(dst: Path) -> None:
    skip = shutil.ignore_patterns(".venv", "build", "__pycache__", ".pytest_cache", "out", ".git")
    for name in ("src", "tests", "pyproject.toml"):
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=skip, symlinks=True)
        else:
            shutil.copy2(src, dst / name)


def run(m: Mutation) -> bool:
    """True when the tests caught the mutant (failed)."""
    with tempfile.TemporaryDirectory(prefix=f"brushbot-mutant-{m.name}-") as tmp:
        work = Path(tmp)
        _copy(work)
        target = work / m.path
        text = target.read_text()
        if text.count(m.old) != 1:
            raise SystemExit(f"{m.name}: the code to mutate is not in {m.path} exactly once")
        target.write_text(text.replace(m.old, m.new))
        env = {**os.environ, "PYTHONPATH": str(work / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""),
               "OMP_NUM_THREADS": "1"}
        r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-p", "no:cacheprovider", *m.tests],
                           cwd=work, env=env, capture_output=True, text=True)
        lines = r.stdout.strip().splitlines()
        summary = [ln for ln in lines if " passed" in ln or " failed" in ln or " skipped" in ln]
        failed = [ln.split()[1].split("::")[-1] for ln in lines if ln.startswith("FAILED ")]
        last = (summary or ["?"])[-1] + (f" ({failed[0]})" if failed else "")
        if "skipped" in last and "failed" not in last:
            print(f"{m.name:24s} SKIPPED ({last})")
            return True
        caught = r.returncode != 0
        print(f"{m.name:24s} {'caught' if caught else 'SURVIVED'}: {last}", flush=True)
        return caught


def main(names: list[str]) -> int:
    chosen = [m for m in MUTATIONS if not names or m.name in names]
    if names and len(chosen) != len(names):
        raise SystemExit(f"unknown mutation; known: {', '.join(m.name for m in MUTATIONS)}")
    return 0 if all([run(m) for m in chosen]) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
