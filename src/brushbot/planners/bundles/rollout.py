"""Running a painter (a trained actor, or the greedy painter with no network): paint a batch of
targets stroke bundle by stroke bundle, with the paint-time schedule of bundle sizes."""

from __future__ import annotations

import torch

from brushbot.agent.actor import Actor
from brushbot.agent.observation import EnvSpec, observe, refresh, static_obs
from brushbot.objectives.losses import MASK_FLOOR, image_loss, mse, paint_weight, scoring_loss, uses_mask
from brushbot.planners.actions import decode
from brushbot.planners.greedy.painter import GreedyPainter
from brushbot.planners.placement import Placement
from brushbot.render.fitted import composite_fitted
from brushbot.render.raster import blank
from brushbot.render.straight import paint_pixels

#: What paints a bundle at a time: a trained actor, or the greedy painter (no network).
Painter = Actor | GreedyPainter

#: Gumbel noise (fraction of the map's best gain) on a refined placement's choice when a bundle is
#: painted several ways (``samples`` > 1): its greedy choice would paint them all alike. The first
#: way of each is the greedy one, so the best of them is never worse than it.
SAMPLE_EXPLORE = 0.1


#: Strokes per bundle from :data:`LATE_FROM` of the trained horizon on (80 strokes for the
#: bundled policies; before it, fewer), for a placement that does not set its own
#: (:attr:`~brushbot.planners.placement.Placement.paint_bundles`) and for a pass over a painted
#: canvas (the tiles'). The finishing strokes are small and spread out, so painting 20 at a time
#: costs little: on the first 16 faces/val (128², MSE at 200 strokes, from stroke 100 on) l1,
#: cm-l2, gan 6–11 % better than 5. What ``brushbot paint`` uses; training keeps the trained size.
LATE_BUNDLE = 20
LATE_FROM = 0.4


#: Strokes per bundle from :data:`MIDDLE_FROM` of the trained horizon (30 strokes for the bundled
#: policies) until :data:`LATE_FROM`, where the picture's big shapes are blocked in; as
#: :data:`LATE_BUNDLE`, the default of placements and of passes over a painted canvas. Bundles of
#: 25 from stroke 50 on measured 0.00303 against 0.00266 (32 faces/val, cm-l1, MSE@200).
MIDDLE_BUNDLE = 10
MIDDLE_FROM = 0.15


def bundle_sizes(strokes: int, spec: EnvSpec, late: int | None = None, middle: int | None = None) -> list[int]:
    """How many strokes each bundle of a painting of ``strokes`` paints: the trained bundle size,
    with ``middle`` that many per bundle from :data:`MIDDLE_FROM` of the trained horizon on, and
    with ``late`` that many from :data:`LATE_FROM` of it on, where the strokes are small and far
    apart enough to be placed together (fewer, bigger bundles: less time). The last bundle is cut
    to what is left, so exactly ``strokes`` are painted."""
    k, horizon = spec.strokes_per_step, spec.max_steps * spec.strokes_per_step
    late_start, middle_start = round(horizon * LATE_FROM), round(horizon * MIDDLE_FROM)
    sizes: list[int] = []
    done = 0
    while done < strokes:
        size = k
        if late is not None and done >= late_start:
            size = late
        elif middle is not None and done >= middle_start:
            size = middle
        sizes.append(min(size, strokes - done))
        done += sizes[-1]
    return sizes


#: From this fraction of the trained horizon on a painting's fine round scores its best-rated
#: variants exactly, by the reward's own loss (``planners/greedy/exact.py``,
#: ``objectives.losses.Reward.scored_by``).
#: From the first stroke: the early strokes, where a subject becomes recognisable, are the ones
#: the closed form judges worst. Measured on 60 faces/train, greedy cm-l1, ImageNet mask: first
#: face detection median 75 strokes (21.7 % by 50) against 80 (16.7 %) from stroke 50, MSE@200
#: 0.00230 against 0.00227; 200 strokes at 128² 0.153 s against 0.124 s (one thread, busy machine).
EXACT_FROM = 0.0


def exact_start(spec: EnvSpec) -> int:
    """The stroke from which ``brushbot paint`` scores the fine round exactly."""
    return round(spec.max_steps * spec.strokes_per_step * EXACT_FROM)


def paint_bundles(placement: Placement, over_painted: bool = False) -> tuple[int, int]:
    """The (middle, late) bundle sizes ``brushbot paint`` paints with: the placement's own, or
    over a canvas already painted (the tiles' finer pass, where every stroke is a finishing one)
    :data:`MIDDLE_BUNDLE` and :data:`LATE_BUNDLE`: on six 512-px paints (the examples and four
    BSDS photos) the tiles painted in bundles of 5 and 10 ended at the same MSE (0.004902 against
    0.004898) in ~8 % more time."""
    return (MIDDLE_BUNDLE, LATE_BUNDLE) if over_painted else placement.paint_bundles


def paint_settings(strokes: int, spec: EnvSpec, placement: Placement, late: int | None = None,
                   middle: int | None = None, exact: bool = True, over_painted: bool = False) -> dict:
    """What ``brushbot paint`` hands :func:`rollout` for a painting of ``strokes`` by an actor of
    this ``placement``: the bundle sizes (``middle``, ``late``; None: :func:`paint_bundles`), the
    finishing half's cell-choice sharpness and where the exact fine round starts (the model card
    measures a policy this way too)."""
    own_middle, own_late = paint_bundles(placement, over_painted)
    sizes = bundle_sizes(strokes, spec, own_late if late is None else late, own_middle if middle is None else middle)
    return {"sizes": sizes, "finish": placement.finish_sharpness(spec.use_mask),
            "exact_from": exact_start(spec) if exact else None}


def finishing(step, spec: EnvSpec):
    """Whether a step (an int or a tensor of them) is in the finishing half of the horizon."""
    return step >= spec.max_steps // 2


@torch.no_grad()
def rollout(actor: Painter, targets: torch.Tensor, spec: EnvSpec, *, reward: str, steps: int | None = None,
            canvas: torch.Tensor | None = None, on_step=None, seed: int = 0,
            masks: torch.Tensor | None = None, samples: int = 1, select_loss: str = "l2",
            finish: float | None = None, sizes: list[int] | None = None, exact_from: int | None = None,
            palette: torch.Tensor | None = None, mask_floor: float = MASK_FLOOR,
            ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Paint ``targets`` ``(B, 3, H, W)`` (square) for ``steps`` bundles, or bundles of ``sizes``
    (:func:`bundle_sizes`; the actor is told the step a painting of trained bundles would be at).

    Returns control points ``(B, n, 3, 2)`` in canvas units (n strokes in all), their colours
    ``(B, n, 3)`` and the final canvases. The step counter fed to the actor saturates at the trained horizon,
    so longer paintings keep going in the policy's "finishing" mode. ``seed`` fixes the actor's
    random choice among high-error cells, so a painting is reproducible.

    With ``samples`` > 1 every bundle is painted that many ways (the actor's cell choice is
    random) and the one that lowers ``select_loss`` most is kept: slower, better paintings.

    ``finish`` is the cell-choice sharpness from half the trained horizon on (None: the trained
    sharpness throughout; :func:`paint_settings` gives what ``brushbot paint`` uses).

    ``exact_from``: from this many strokes on, a refined placement's last local round scores its
    best variants exactly on the canvas, by the per-pixel loss :func:`scoring_loss` gives
    ``reward`` (None: never; :func:`exact_start` gives what ``brushbot paint`` uses).

    ``palette`` ``(K, 3)``: the exact round scores every candidate in the paint nearest its fitted
    colour (for an opaque stroke the paint with the least squared error) and paints the one it
    picks in it, so strokes are chosen as they will look and later ones answer the canvas as it
    will be painted; strokes before the exact round keep their fitted colour. Measured (the two
    examples and BSDS 100075, 100080 at 128², one pass, 10 paints): MSE 1.7–5.2 % lower than
    scoring in the fitted colour and painting the nearest paint.
    """
    gen = torch.Generator(device=targets.device).manual_seed(seed)
    was_training = actor.training
    actor.eval()
    b, _, h, w = targets.shape
    k = spec.strokes_per_step
    sizes = [k] * (spec.max_steps if steps is None else steps) if sizes is None else sizes
    canvas = blank(b, h, w, device=targets.device) if canvas is None else canvas
    ctrls, cols = [], []
    many = samples > 1
    ys = targets.repeat_interleave(samples, 0) if many else targets
    ms = None if masks is None else (masks.repeat_interleave(samples, 0) if many else masks)
    static = static_obs(ys, spec, ms)
    weights = None if ms is None else paint_weight(ms, mask_floor)
    pick = torch.arange(b, device=targets.device)
    explore: float | torch.Tensor = 0.0
    if many:  # the first way of painting each bundle is the greedy one
        later_ways = torch.arange(len(ys), device=targets.device) % samples != 0
        explore = later_ways.to(targets.dtype)[:, None] * SAMPLE_EXPLORE
    score = scoring_loss(reward)
    begun = actor.placement.begin(ys, static.target, weights if uses_mask(score) else None, spec.obs_size, score,
                                  palette)
    obs = None
    reads = None
    done = 0
    for t, size in enumerate(sizes):
        step = min(done // k, spec.max_steps - 1)
        now = canvas.repeat_interleave(samples, 0) if many else canvas
        view = actor.placement.view(begun, now, exact_from is not None and done >= exact_from)
        if obs is None:  # built once, in the actor's memory layout, then refreshed in place
            step0 = torch.full((len(ys),), step, device=targets.device)
            obs = observe(now, ys, step0, spec, static=static).contiguous(memory_format=torch.channels_last)
            reads = actor.reads_observation(view)
        elif reads:
            refresh(obs, now, step, spec)
        late = finish is not None and finishing(step, spec)
        action, _, chosen = actor.act(obs, view, generator=gen, sharpness=finish if late else None,
                                      explore=explore, strokes=None if size == k else size)
        done += size
        if chosen is not None:  # painted from the coverage the exact round measured
            ctrl = chosen.ctrl()
            rgb = chosen.colour
            canvas = paint_pixels(now, chosen.pixel, chosen.alpha, rgb)
        else:
            ctrl = decode(action, spec.brush)
            canvas, rgb = composite_fitted(now, ctrl, ys, spec.brush)
        if many:
            best = image_loss(select_loss, canvas, ys, weights).view(b, samples).argmin(1)
            keep = pick * samples + best
            canvas, ctrl, rgb = canvas[keep], ctrl[keep], rgb[keep]
        ctrls.append(ctrl)
        cols.append(rgb)
        if on_step is not None:
            on_step(t + 1, canvas)
    actor.train(was_training)
    if not ctrls:  # nothing to paint
        return canvas.new_zeros(b, 0, 3, 2), canvas.new_zeros(b, 0, 3), canvas
    return torch.cat(ctrls, 1), torch.cat(cols, 1), canvas


def mse_curve(actor: Painter, targets: torch.Tensor, spec: EnvSpec, counts: tuple[int, ...], *, reward: str,
              masks: torch.Tensor | None = None, **settings) -> dict[int, float]:
    """Plain MSE of one painting of ``targets`` after each of ``counts`` strokes, taken at the
    first bundle that reaches the count; ``settings`` are :func:`rollout`'s (``sizes`` needed:
    :func:`paint_settings`, or the trained bundles). How a run validates and a model card measures."""
    ends = torch.tensor(settings["sizes"]).cumsum(0).tolist()
    out: dict[int, float] = {}

    def record(step: int, canvas: torch.Tensor) -> None:
        for n in counts:
            if n not in out and n <= ends[step - 1]:
                out[n] = float(mse(canvas, targets).mean())

    rollout(actor, targets, spec, reward=reward, on_step=record, masks=masks, **settings)
    return out
