"""A stand-in CUDA device on a CPU-only machine: finds device mismatches without a GPU.

Inside ``with FakeCuda() as dev:`` a tensor moved to ``cuda`` stays a CPU tensor but is
remembered as on the device (by its storage, so its views and a module's parameters are too),
``.device`` says ``cuda:0``, ``torch.Generator(device="cuda")`` gives a generator marked so, and
every torch call is checked as CUDA checks it: mixing device tensors with CPU tensors (other than
0-dim CPU scalars, which CUDA accepts, and CPU indices into a device tensor), reading a device
tensor into numpy, or drawing with a generator of the other device raises :class:`DeviceMismatch`.
It checks where tensors are, not that CUDA has a kernel for every operation.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterator
from typing import Any

import torch
from torch.overrides import TorchFunctionMode

FAKE = torch.device("cuda", 0)
_REAL_GENERATOR = torch.Generator
#: id → weak reference of the storages (or storage-less tensors, such as sparse ones) on the device;
#: shared by every FakeCuda, as memoised constant tables outlive one.
_ON_DEVICE: dict[int, weakref.ref] = {}


class DeviceMismatch(RuntimeError):
    """What CUDA would have raised: tensors (or a generator) on two devices in one operation."""


class _FakeCudaGenerator(_REAL_GENERATOR):
    """A CPU generator that says it is on the device (its draws are the CPU's)."""

    @property
    def device(self) -> torch.device:  # type: ignore[override]
        return FAKE


class _AnyGenerator(type(_REAL_GENERATOR)):
    def __instancecheck__(cls, obj: Any) -> bool:
        return isinstance(obj, _REAL_GENERATOR)


class _Generator(_REAL_GENERATOR, metaclass=_AnyGenerator):
    """What ``torch.Generator`` is inside the mode: a marked generator for ``cuda``, else the real one."""

    def __new__(cls, device: Any = "cpu") -> torch.Generator:  # type: ignore[misc]
        return _FakeCudaGenerator() if torch.device(device).type == "cuda" else _REAL_GENERATOR(device)


def _key(t: torch.Tensor) -> Any:
    if t.layout == torch.strided:
        try:
            return t.untyped_storage()
        except (RuntimeError, NotImplementedError):
            pass
    return t


def _mark(t: torch.Tensor) -> None:
    key = _key(t)
    k = id(key)
    _ON_DEVICE[k] = weakref.ref(key, lambda ref, k=k: _ON_DEVICE.pop(k) if _ON_DEVICE.get(k) is ref else None)


def on_device(t: torch.Tensor) -> bool:
    """Whether ``t`` is on the fake device."""
    key = _key(t)
    ref = _ON_DEVICE.get(id(key))
    return ref is not None and ref() is key


def tensors_in(tree: Any) -> Iterator[torch.Tensor]:
    """Every tensor in nested lists, tuples and dict values."""
    if isinstance(tree, torch.Tensor):
        yield tree
    elif isinstance(tree, (list, tuple)):
        for x in tree:
            yield from tensors_in(x)
    elif isinstance(tree, dict):
        for x in tree.values():
            yield from tensors_in(x)


def _where(flag: bool) -> str:
    return "cuda:0" if flag else "cpu"


def _name(func: Any) -> str:
    return getattr(func, "__qualname__", None) or getattr(func, "__name__", None) or str(func)


T = torch.Tensor
#: Calls that only look at shapes or rebind storages: no device check, outputs as their first tensor.
_AS_SELF = {T.expand_as, T.view_as, T.reshape_as, T.__deepcopy__, T.copy_, T.data.__set__, T.grad.__set__,
            torch._has_compatible_shallow_copy_type}


class FakeCuda(TorchFunctionMode):
    """The checking mode (:func:`on_device` tells where a tensor is)."""

    def __enter__(self) -> FakeCuda:
        torch.Generator = _Generator  # type: ignore[misc]
        return super().__enter__()

    def __exit__(self, *exc: Any) -> None:
        torch.Generator = _REAL_GENERATOR  # type: ignore[misc]
        super().__exit__(*exc)

    def __torch_function__(self, func, types, args=(), kwargs=None):
        kwargs = dict(kwargs or {})
        if func == T.device.__get__:
            return FAKE if on_device(args[0]) else func(*args)
        if func == T.is_cuda.__get__:
            return on_device(args[0]) or func(*args)
        if func == T.grad.__get__:
            grad = func(*args)  # made by autograd's engine, which this mode does not see
            if grad is not None and on_device(args[0]):
                _mark(grad)
            return grad
        if func == T.numpy and on_device(args[0]):
            raise DeviceMismatch("can't convert cuda:0 device type tensor to numpy: copy it to the CPU first")
        if func in (T.to, T.cuda, T.cpu):
            return self._move(func, args, kwargs)
        if func in _AS_SELF:
            out = func(*args, **kwargs)
            if isinstance(out, torch.Tensor) and out is not args[0] and on_device(args[0]):
                _mark(out)
            return out
        if func in (T.__getitem__, T.__setitem__):
            return self._index(func, args)
        return self._general(func, args, kwargs)

    def _move(self, func, args, kwargs):
        t, rest = args[0], args[1:]
        copy = bool(kwargs.pop("copy", False))
        if func is T.cuda:
            target, dtype, nb, fmt = True, None, bool(kwargs.get("non_blocking", False)), None
        elif func is T.cpu:
            target, dtype, nb, fmt = False, None, False, None
        else:
            device, dtype, nb, fmt = torch._C._nn._parse_to(*rest, **kwargs)
            if rest and isinstance(rest[0], torch.Tensor):
                target = on_device(rest[0])
            else:
                target = on_device(t) if device is None else device.type == "cuda"
        moved = target != on_device(t)
        out = T.to(t, device="cpu", dtype=dtype or t.dtype, non_blocking=nb, copy=copy or moved,
                   memory_format=fmt or torch.preserve_format)
        if target and out is not t:
            _mark(out)
        return out

    def _index(self, func, args):
        t, index = args[0], args[1]
        here = on_device(t)
        for i in tensors_in(index):
            if on_device(i) and not here:
                raise DeviceMismatch(f"{_name(func)}: cuda:0 indices into a cpu tensor")
        if func is T.__setitem__:
            value = args[2]
            advanced = any(True for _ in tensors_in(index))
            if isinstance(value, torch.Tensor) and value.dim() > 0 and on_device(value) != here and advanced:
                raise DeviceMismatch(f"index_put_: a {_where(on_device(value))} value into a {_where(here)} tensor")
            return func(*args)
        out = func(*args)
        if here:
            _mark(out)
        return out

    def _general(self, func, args, kwargs):
        ins = list(tensors_in((args, kwargs)))
        flags = [on_device(t) for t in ins]
        if kwargs.get("device") is not None:
            target = torch.device(kwargs["device"]).type == "cuda"
            if target:
                kwargs["device"] = "cpu"
        else:
            target = any(flags)
            if target and any(not f and t.dim() > 0 for t, f in zip(ins, flags, strict=True)):
                found = sorted({f"{_where(f)} {tuple(t.shape)}" for t, f in zip(ins, flags, strict=True)})
                raise DeviceMismatch(f"{_name(func)}: tensors on two devices: {', '.join(found)}")
        gens = [g for g in (*args, kwargs.get("generator")) if isinstance(g, _REAL_GENERATOR)]
        for g in gens:
            if isinstance(g, _FakeCudaGenerator) != target:
                raise DeviceMismatch(f"{_name(func)}: a {_where(not target)} generator for an operation on "
                                     f"{_where(target)}")
        out = func(*args, **kwargs)
        if target:
            cpu_inputs = {id(_key(t)) for t, f in zip(ins, flags, strict=True) if not f}
            same = {id(t) for t in ins}
            for t in tensors_in(out):
                if id(t) not in same and id(_key(t)) not in cpu_inputs:
                    _mark(t)
        return out
