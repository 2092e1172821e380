"""Oriented-box overlap against a point-sampling reference."""

from __future__ import annotations

import math

import numpy as np

from oapp_sumo.core.geometry import boxes_overlap


def _inside(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    c, s = math.cos(box[4]), math.sin(box[4])
    d = points - box[:2]
    u = d @ np.array([c, s])
    v = d @ np.array([-s, c])
    return (np.abs(u) <= box[2] / 2) & (np.abs(v) <= box[3] / 2)


def _sample(box: np.ndarray, n: int = 40) -> np.ndarray:
    u, v = np.meshgrid(np.linspace(-0.5, 0.5, n) * box[2], np.linspace(-0.5, 0.5, n) * box[3])
    c, s = math.cos(box[4]), math.sin(box[4])
    return np.stack([box[0] + c * u - s * v, box[1] + s * u + c * v], -1).reshape(-1, 2)


def test_side_overlap_is_detected() -> None:
    ego = np.array([0.0, 0.0, 4.5, 1.8, 0.0])
    # 0.19 m lateral overlap, the case SUMO's lane-based check missed.
    other = np.array([[1.0, 1.8 - 0.19, 4.5, 1.8, 0.0], [1.0, 1.9, 4.5, 1.8, 0.0]])
    assert boxes_overlap(ego, other).tolist() == [True, False]


def test_against_sampling_reference() -> None:
    rng = np.random.default_rng(0)
    agree = 0
    n = 400
    for _ in range(n):
        a = np.array([0, 0, rng.uniform(3, 12), rng.uniform(1.6, 2.6), rng.uniform(-np.pi, np.pi)])
        b = np.array(
            [
                *rng.uniform(-8, 8, 2),
                rng.uniform(3, 12),
                rng.uniform(1.6, 2.6),
                rng.uniform(-np.pi, np.pi),
            ]
        )
        ref = bool(_inside(_sample(b), a).any() or _inside(_sample(a), b).any())
        agree += bool(boxes_overlap(a, b[None])[0]) == ref
    assert agree / n >= 0.99


def test_empty() -> None:
    assert boxes_overlap(np.zeros(5), np.zeros((0, 5))).shape == (0,)
