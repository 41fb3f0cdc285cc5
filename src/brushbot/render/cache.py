"""Memoised constant tensors (sample weights, pixel grids, index tables) for the hot paths."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

import torch

T = TypeVar("T")


def cached_tensors(maxsize: int = 64) -> Callable[[Callable[..., T]], Callable[..., T]]:
    """``functools.lru_cache`` for functions that build constant tensors from hashable arguments.

    The tensors are always built outside inference mode: a tensor first made under
    ``torch.inference_mode()`` (painting) could not later be saved for backward (training or
    refining in the same process). Callers must not modify what they get.
    """
    def wrap(fn: Callable[..., T]) -> Callable[..., T]:
        @functools.lru_cache(maxsize=maxsize)
        @functools.wraps(fn)
        def build(*args, **kwargs):
            with torch.inference_mode(False):
                return fn(*args, **kwargs)
        return build
    return wrap
