"""Reading a pickle of NumPy arrays without letting it run code.

A pickle can name any importable callable and call it while loading; the ckpt we convert from is
such a file (nested dicts of ``numpy.ndarray``). This unpickler resolves only the globals NumPy's
array reconstruction needs and refuses every other one, so a hostile file fails with
:class:`UnsafePickleError` before anything it names is imported or called.
"""

from __future__ import annotations

import io
import pickle
from pathlib import Path

import numpy as np

#: The globals an array pickle names (numpy 2 moved ``numpy.core`` to ``numpy._core``).
ALLOWED = frozenset({
    ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "_reconstruct"),
    ("numpy", "ndarray"),
    ("numpy", "dtype"),
})


class UnsafePickleError(pickle.UnpicklingError):
    """The pickle names a global outside :data:`ALLOWED`."""


def _array_reconstruct() -> object:
    try:
        from numpy._core.multiarray import _reconstruct
    except ImportError:  # numpy < 2
        from numpy.core.multiarray import _reconstruct
    return _reconstruct


class ArrayUnpickler(pickle.Unpickler):
    """Resolves only :data:`ALLOWED`; everything else raises before it is imported."""

    def find_class(self, module: str, name: str) -> object:
        if (module, name) not in ALLOWED:
            raise UnsafePickleError(f"refusing to load {module}.{name}: only NumPy arrays are allowed")
        if name == "_reconstruct":
            return _array_reconstruct()
        return np.ndarray if name == "ndarray" else np.dtype


def load_arrays(path: Path) -> object:
    """The pickled object, built from dicts, lists, scalars and NumPy arrays only."""
    return ArrayUnpickler(io.BytesIO(Path(path).read_bytes())).load()
