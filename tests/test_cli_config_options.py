"""Commands generated from config dataclasses (``cli/config_options.py``): a field is an option."""

import subprocess
import sys
from dataclasses import dataclass, field

import typer
from typer.testing import CliRunner

from brushbot.cli.config_options import config_command, given, options_from
from brushbot.cli.errors import run_guarded
from brushbot.core.options import option

runner = CliRunner()
asked: list[str] = []


def _sizes() -> tuple[str, ...]:
    asked.append("sizes")
    return ("small", "large")


@dataclass
class Toy:
    count: int = option(3, "How many.", flags=("-c",), min=1, metavar="N")
    size: str | None = option(None, "Which size.", choices=_sizes, shown="small for one, else large")
    loud: bool = option(False, "Shout.")
    hidden: object = field(default=None, metadata={"cli": False})


def _app(seen: dict) -> typer.Typer:
    app = typer.Typer()

    @options_from(Toy, given_only=True)
    def toy(**options) -> None:
        """A toy command."""
        seen.update(given(options))

    app.command("toy", cls=config_command(toy))(toy)

    @app.callback()
    def _root() -> None:
        """Toys."""

    return app


def test_each_field_is_an_option_with_its_help_bounds_and_shown_default():
    r = runner.invoke(_app({}), ["toy", "--help"], env={"COLUMNS": "200", "TERM": "dumb"})
    assert r.exit_code == 0, r.output
    assert "--count" in r.output and "-c" in r.output and "How many." in r.output and "[default: (3)]" in r.output
    assert "<small|large>" in r.output and "[default: (small for one, else large)]" in r.output
    assert "--loud" in r.output and "--hidden" not in r.output


def test_the_command_receives_only_what_was_given():
    seen: dict = {}
    assert runner.invoke(_app(seen), ["toy"]).exit_code == 0
    assert seen == {}
    assert runner.invoke(_app(seen), ["toy", "-c", "5", "--size", "large", "--loud"]).exit_code == 0
    assert seen == {"count": 5, "size": "large", "loud": True}


def test_a_value_outside_the_choices_or_bounds_is_one_line_naming_them(capsys):
    for args, named in ((["toy", "--size", "huge"], "'small', 'large'"), (["toy", "-c", "0"], "--count")):
        assert run_guarded(_app({}), args) == 2
        err = capsys.readouterr().err
        assert err.startswith("brushbot: error: ") and err.count("\n") == 1 and named in err, err


def test_choices_are_named_only_when_their_command_runs_or_shows_its_help():
    asked.clear()
    assert runner.invoke(_app({}), ["--help"]).exit_code == 0  # the list of commands
    assert asked == []
    assert runner.invoke(_app({}), ["toy", "--help"]).exit_code == 0
    assert asked


def test_listing_the_commands_loads_no_torch():
    """`brushbot --help` builds every command, paint's from the library's options: none of them
    imports torch (the reward names come from its registry only when paint's help or --reward asks)."""
    code = "import sys; from brushbot.cli.app import get_app; get_app(); print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
