"""Distilling the exact search into the shortlist placement's ranker.

The ranker (``agent/ranker.py``) is trained to put first the proposals that gain most
once refined (``learning/distill_data.py`` labels them): a listwise cross-entropy between the
softmax of its scores over a state's proposals and the softmax of their refined gains as
fractions of the state's best, at :data:`TEMPERATURE` — so the few best are told apart and the
order of poor strokes hardly matters. Whole paintings are held out to measure it by: the
fraction of the best refined gain that its first choice, and its first five on average, reach.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from brushbot.agent.placement.shortlist import SHORTLIST
from brushbot.agent.ranker import Ranker
from brushbot.learning.distill_data import Labelled

Progress = Callable[[int, int], None]

#: The target's temperature in fractions of the best gain: a proposal of 0.95 × the best weighs
#: 1/e of it. Measured offline (3,264 l2 states, held-out paintings): 0.05 put the first choice at
#: a larger fraction of the best than 0.1 or 0.02.
TEMPERATURE = 0.05


def ranking_loss(scores: torch.Tensor, classes: torch.Tensor, refined: torch.Tensor,
                 temperature: float = TEMPERATURE) -> torch.Tensor:
    """Listwise cross-entropy of a ranker's scores ``(B, BINS, g, g)`` at the labelled proposals
    ``classes`` ``(B, n)`` against their refined gains ``(B, n)``."""
    picked = scores.flatten(1).gather(1, classes.long())
    ratio = refined / refined.amax(1, keepdim=True).clamp_min(1e-9)
    target = (ratio / temperature).softmax(1)
    return -(target * picked.log_softmax(1)).sum(1).mean()


@torch.no_grad()
def ranking_quality(ranker: Ranker, data: Labelled, batch: int = 256) -> dict[str, float]:
    """The loss, and the fraction of each state's best refined gain that the ranker's first
    choice (``top1``), its first five on average (``top5``) and the best of its shortlist
    (``listed``: its first :data:`~brushbot.agent.placement.shortlist.SHORTLIST`) reach, over
    ``data``."""
    was = ranker.training
    ranker.eval()
    dev = next(ranker.parameters()).device
    loss = top1 = top5 = listed = 0.0
    for idx in torch.arange(len(data)).split(batch):
        scores = ranker(data.obs[idx].to(dev).float(), data.gains[idx].to(dev))
        cls, ref = data.classes[idx].to(dev).long(), data.refined[idx].to(dev)
        loss += float(ranking_loss(scores, cls, ref)) * len(idx)
        order = scores.flatten(1).gather(1, cls).topk(5, 1).indices
        best = ref.amax(1).clamp_min(1e-9)
        top1 += float((ref.gather(1, order[:, :1])[:, 0] / best).sum())
        top5 += float((ref.gather(1, order).mean(1) / best).sum())
        short = scores.flatten(1).gather(1, cls).topk(min(SHORTLIST, cls.shape[1]), 1).indices
        listed += float((ref.gather(1, short).amax(1) / best).sum())
    ranker.train(was)
    n = max(len(data), 1)
    return {"loss": loss / n, "top1": top1 / n, "top5": top5 / n, "listed": listed / n}


def held_out(data: Labelled, every: int) -> torch.Tensor:
    """Which states ``(N,)`` belong to the held-out paintings: every ``every``-th painting."""
    return data.painting % every == 0


def train_ranker(ranker: Ranker, data: Labelled, *, epochs: int, lr: float, batch: int, seed: int,
                 hold_every: int, on_epoch: Callable[[dict], None] | None = None,
                 progress: Progress | None = None) -> list[dict]:
    """Train ``ranker`` on ``data``'s training paintings; before the first epoch (epoch 0: the
    ranker as it starts, neutral) and after each one its :func:`ranking_quality` on the held-out
    ones, with the epoch's mean training loss. The learning rate drops to 0.3 of itself for the
    last 30 % of the epochs."""
    dev = next(ranker.parameters()).device  # the states stay on the CPU; each minibatch goes there
    held = held_out(data, hold_every)
    train, val = data.subset(torch.nonzero(~held)[:, 0]), data.subset(torch.nonzero(held)[:, 0])
    opt = torch.optim.Adam(ranker.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)
    steps = epochs * ((len(train) + batch - 1) // batch)
    history = [{"epoch": 0, "train_loss": None, **{f"val_{k}": v for k, v in ranking_quality(ranker, val).items()}}]
    done = 0
    if on_epoch:
        on_epoch(history[0])
    ranker.train()
    for epoch in range(epochs):
        if epoch == int(epochs * 0.7):
            for group in opt.param_groups:
                group["lr"] = lr * 0.3
        total = 0.0
        for idx in torch.randperm(len(train), generator=gen).split(batch):
            loss = ranking_loss(ranker(train.obs[idx].to(dev).float(), train.gains[idx].to(dev)),
                                train.classes[idx].to(dev), train.refined[idx].to(dev))
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss.detach()) * len(idx)
            done += 1
            if progress:
                progress(done, steps)
        row = {"epoch": epoch + 1, "train_loss": total / max(len(train), 1),
               **{f"val_{k}": v for k, v in ranking_quality(ranker, val).items()}}
        history.append(row)
        if on_epoch:
            on_epoch(row)
    ranker.eval()
    return history
