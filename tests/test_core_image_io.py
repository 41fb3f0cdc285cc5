import numpy as np
import pytest
from PIL import Image

from brushbot.core.errors import InputError
from brushbot.core.image_io import load_image


def save(tmp_path, name, img, **kw):
    p = tmp_path / name
    img.save(p, **kw)
    return p


def test_rgb_png_loads_as_float_rgb(tmp_path):
    arr = np.zeros((10, 20, 3), np.uint8)
    arr[..., 0] = 255
    out = load_image(save(tmp_path, "a.png", Image.fromarray(arr)))
    assert out.shape == (10, 20, 3) and out.dtype == np.float32
    assert out[..., 0].min() == 1.0 and out[..., 1].max() == 0.0


@pytest.mark.parametrize("mode", ["L", "P", "CMYK", "I;16", "LA", "1", "F"])
def test_odd_modes_become_rgb(tmp_path, mode):
    base = Image.fromarray((np.arange(64 * 32).reshape(32, 64) % 256).astype(np.uint8))
    img = base.convert(mode) if mode not in ("I;16", "F") else base
    if mode == "I;16":
        img = Image.frombytes("I;16", base.size, (np.asarray(base).astype("<u2") * 257).tobytes())
    if mode == "F":
        img = Image.fromarray(np.asarray(base).astype(np.float32) / 255.0)
    ext = "tif" if mode in ("CMYK", "I;16", "F") else "png"
    out = load_image(save(tmp_path, f"x.{ext}", img))
    assert out.shape == (32, 64, 3)
    assert 0.0 <= out.min() and out.max() <= 1.0


def test_transparency_is_composited_on_white(tmp_path):
    arr = np.zeros((8, 8, 4), np.uint8)  # fully transparent black
    out = load_image(save(tmp_path, "t.png", Image.fromarray(arr, "RGBA")))
    assert np.allclose(out, 1.0)


def test_exif_orientation_is_respected(tmp_path):
    arr = np.zeros((10, 30, 3), np.uint8)
    img = Image.fromarray(arr)
    exif = Image.Exif()
    exif[0x0112] = 6  # rotate 90° on display
    out = load_image(save(tmp_path, "r.jpg", img, exif=exif.tobytes()))
    assert out.shape[:2] == (30, 10)


@pytest.mark.parametrize("kind", ["missing", "dir", "empty", "text", "truncated"])
def test_bad_inputs_give_one_clear_error(tmp_path, kind):
    p = tmp_path / "in.png"
    if kind == "dir":
        p = tmp_path
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "text":
        p.write_text("hello, not an image")
    elif kind == "truncated":
        Image.fromarray(np.random.default_rng(0).integers(0, 255, (64, 64, 3), np.uint8)).save(p)
        p.write_bytes(p.read_bytes()[:200])
    with pytest.raises(InputError) as exc:
        load_image(p)
    assert "\n" not in str(exc.value)


def test_decompression_bombs_are_refused(tmp_path):
    p = save(tmp_path, "big.png", Image.new("L", (400, 400)))
    with pytest.raises(InputError, match="limit|too large"):
        load_image(p, max_pixels=10_000)


def test_a_photo_is_read_once_and_hashed_from_the_same_bytes(tmp_path, monkeypatch):
    import hashlib
    from pathlib import Path

    from brushbot.core.image_io import read_photo

    arr = (np.random.default_rng(3).random((12, 9, 3)) * 255).astype(np.uint8)
    p = save(tmp_path, "p.png", Image.fromarray(arr))
    reads = []
    real = Path.read_bytes
    monkeypatch.setattr(Path, "read_bytes", lambda self: reads.append(self) or real(self))
    photo = read_photo(p)
    assert reads == [p] and photo.name == "p.png"
    assert photo.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    assert np.array_equal(photo.image, load_image(p))
