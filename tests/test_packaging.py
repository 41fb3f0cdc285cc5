"""A plain (non-editable) install must carry the bundled weights and the schema."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_the_wheel_carries_weights_schema_and_firmware_sources(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                        str(ROOT), "-w", str(tmp_path)], capture_output=True, text=True)
    if r.returncode != 0 and "No module named" in r.stderr:
        pytest.skip("pip/setuptools unavailable: " + r.stderr.strip().splitlines()[-1])
    assert r.returncode == 0, r.stderr
    wheel = next(tmp_path.glob("brushbot-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "brushbot/core/strokes.schema.json" in names
    assert "brushbot/_weights/vgg16_imagenet_l17.pt" in names
    assert "brushbot/_weights/mtcnn/pnet.pt" in names
    for policy in (ROOT / "weights" / "policies").glob("*.pt"):
        assert f"brushbot/_weights/policies/{policy.name}" in names
        assert f"brushbot/_weights/policies/{policy.stem}.md" in names
    assert "brushbot/robot/firmware/main.c" in names
    assert not any("/build/" in n for n in names)
    # Installed elsewhere, the weights resolve from the package, not from this checkout.
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True)
    code = ("import brushbot, sys; from brushbot.perception.weights_path import weights_file; "
            "p = weights_file('vgg16_imagenet_l17.pt'); print(brushbot.__file__); print(p)")
    out = subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(target)!r}); {code}"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    mod, weights = out.stdout.split()
    assert mod.startswith(str(target)) and weights.startswith(str(target))
