"""Loading photos robustly: every odd file becomes either an RGB array or one clear error."""

from __future__ import annotations

import hashlib
import io
import warnings
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

from brushbot.core.errors import InputError

#: Refuse images above this many pixels (decompression bombs); 100 MP covers any real photo.
MAX_PIXELS = 100_000_000


def _to_rgb(img: Image.Image) -> np.ndarray:
    """Any PIL mode → float32 RGB in [0, 1]; transparency is composited on white paper."""
    mode = img.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N", "I", "F"):
        arr = np.asarray(img, dtype=np.float64)
        hi = 65535.0 if mode.startswith("I;16") or arr.max() > 255 else 255.0
        if mode == "F" and arr.max() <= 1.0:
            hi = 1.0
        gray = np.clip(arr / hi, 0.0, 1.0).astype(np.float32)
        return np.repeat(gray[..., None], 3, axis=2)
    if mode == "P":
        img = img.convert("RGBA")
    elif mode in ("LA", "La", "PA", "RGBa"):
        img = img.convert("RGBA")
    if img.mode == "RGBA":
        white = Image.new("RGBA", img.size, (255, 255, 255, 255))
        img = Image.alpha_composite(white, img)
    if img.mode != "RGB":
        img = img.convert("RGB")
    return np.asarray(img, dtype=np.float32) / 255.0


@dataclass(frozen=True)
class Photo:
    """A photo read once: its pixels (float32 RGB ``(H, W, 3)`` in [0, 1], EXIF orientation
    applied), its file name and the SHA-256 of its bytes (the provenance strokes.json records)."""

    image: np.ndarray
    name: str
    sha256: str


def read_photo(path: str | Path, max_pixels: int = MAX_PIXELS) -> Photo:
    """Read a photo's file once, hash its bytes and decode them."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"no such file: {p}")
    if p.is_dir():
        raise InputError(f"{p} is a directory, expected an image file")
    data = p.read_bytes()
    if not data:
        raise InputError(f"{p} is empty (0 bytes)")
    return Photo(_decode(data, p, max_pixels), p.name, hashlib.sha256(data).hexdigest())


def load_image(path: str | Path, max_pixels: int = MAX_PIXELS) -> np.ndarray:
    """Read a photo as float32 RGB ``(H, W, 3)`` in [0, 1], EXIF orientation applied."""
    return read_photo(path, max_pixels).image


def _decode(data: bytes, p: Path, max_pixels: int) -> np.ndarray:
    """The pixels of an image file's bytes ``data`` (``p`` names it in errors)."""
    old_limit = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = max_pixels
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as img:
                w, h = img.size
                if w * h > max_pixels:
                    raise InputError(f"{p} is {w}×{h} pixels, over the limit of {max_pixels:,}")
                img.load()
                img = ImageOps.exif_transpose(img) or img
                arr = _to_rgb(img)
    except InputError:
        raise
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise InputError(f"{p} is too large to decode safely (over {max_pixels:,} pixels)") from None
    except UnidentifiedImageError:
        raise InputError(f"{p} is not an image brushbot can read") from None
    except (OSError, SyntaxError, ValueError) as exc:
        raise InputError(f"{p} is corrupt or truncated ({exc})") from None
    finally:
        Image.MAX_IMAGE_PIXELS = old_limit
    if arr.ndim != 3 or arr.shape[0] < 2 or arr.shape[1] < 2:
        raise InputError(f"{p} is too small to paint ({arr.shape[1]}×{arr.shape[0]})")
    return arr


def resize_to_width(image: np.ndarray, width: int) -> np.ndarray:
    """Resize keeping the aspect ratio (area averaging when shrinking)."""
    h, w = image.shape[:2]
    height = max(1, round(h * width / w))
    interp = cv2.INTER_AREA if width < w else cv2.INTER_CUBIC
    out = cv2.resize(image, (width, height), interpolation=interp)
    return np.clip(out, 0.0, 1.0).astype(np.float32)


def save_png(path: str | Path, image: np.ndarray) -> None:
    """Write float RGB [0,1] (or uint8) as PNG atomically."""
    from brushbot.core.atomic import atomic_path

    arr = image if image.dtype == np.uint8 else (np.clip(image, 0, 1) * 255 + 0.5).astype(np.uint8)
    with atomic_path(path, suffix=".png") as tmp:
        Image.fromarray(arr).save(tmp, format="PNG")
