"""One place for brushbot's cache, whoever asks."""

from pathlib import Path

from brushbot.core.cache_location import cache_dir


def test_the_cache_is_brushbot_cache_else_xdg_else_home(tmp_path, monkeypatch):
    monkeypatch.setenv("BRUSHBOT_CACHE", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir() == tmp_path / "mine"
    monkeypatch.delenv("BRUSHBOT_CACHE")
    assert cache_dir() == tmp_path / "xdg" / "brushbot"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == Path(tmp_path / "home" / ".cache" / "brushbot")
