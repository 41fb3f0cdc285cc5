"""The Haar cascade second opinion: known faces found, made-up non-faces not."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from brushbot.core.image_io import load_image
from brushbot.perception.haar import HaarConfig, HaarFaceDetector

EXAMPLES = Path(__file__).parents[1] / "examples"


def test_haar_finds_the_astronaut_at_her_face() -> None:
    image = load_image(EXAMPLES / "astronaut.png")
    boxes = HaarFaceDetector().detect(image)[0]
    assert len(boxes) >= 1
    cx, cy = (boxes[0][:2] + boxes[0][2:]) / 2
    assert 90 < cx < 130 and 35 < cy < 85


def test_haar_rejects_flat_and_noise_and_accepts_tensors() -> None:
    rng = np.random.default_rng(3)
    batch = torch.from_numpy(np.stack([np.full((128, 128, 3), 0.5), rng.random((128, 128, 3))]))
    probs = HaarFaceDetector().face_probs(batch.permute(0, 3, 1, 2).float())
    assert probs.tolist() == [0.0, 0.0]


def test_haar_profile_option_only_adds_detections() -> None:
    image = load_image(EXAMPLES / "grace_hopper.jpg")
    with_profile = HaarFaceDetector().face_probs(image)
    frontal_only = HaarFaceDetector(HaarConfig(profile=False)).face_probs(image)
    assert with_profile[0] >= frontal_only[0]
