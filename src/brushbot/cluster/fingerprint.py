"""A content hash of a shard's inputs, so a finished shard is reused only for the same work.

Python's pickle of a torch module is not stable across processes (storage ids), so tensors are
hashed by their bytes, dtype and shape; everything else by its pickle.
"""

from __future__ import annotations

import hashlib
import io
import pickle
from typing import Any

import numpy as np
import torch


def _tensor_bytes(t: torch.Tensor) -> tuple[bytes, str, tuple[int, ...]]:
    flat = t.detach().cpu().contiguous().reshape(-1)
    return flat.view(torch.uint8).numpy().tobytes(), str(t.dtype), tuple(t.shape)


class _StablePickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, torch.Tensor):
            return tuple, (_tensor_bytes(obj),)
        if isinstance(obj, np.ndarray):
            return tuple, ((np.ascontiguousarray(obj).tobytes(), str(obj.dtype), obj.shape),)
        return NotImplemented


def fingerprint(*parts: Any, length: int = 16) -> str:
    """A hex digest of ``parts`` that is the same in every process for the same content."""
    buf = io.BytesIO()
    _StablePickler(buf, protocol=4).dump(parts)
    return hashlib.sha256(buf.getvalue()).hexdigest()[:length]
