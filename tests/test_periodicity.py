"""Periodicity classification on synthetic sequences with known character."""

import numpy as np
import pytest

from stochgear.analysis.periodicity import classify, classify_many


def curve(theta):
    """A closed curve in 3-D whose (x, y) projection is a figure eight (not star-shaped)."""
    return np.stack([np.sin(2 * theta), np.sin(theta), np.cos(theta) + 0.3 * np.cos(3 * theta)], axis=1)


@pytest.mark.parametrize("k", [1, 2, 3, 5, 8, 17, 32])
def test_period_k_orbits(k):
    rng = np.random.default_rng(k)
    base = rng.normal(size=(k, 4))
    pts = np.tile(base, (100 // k + 1, 1))[:100] + rng.normal(0, 1e-6, (100, 4))
    assert classify(pts) == (f"period-{k}", k)


@pytest.mark.parametrize("rho", [np.sqrt(2) - 1, (np.sqrt(5) - 1) / 2, 0.1234567, np.pi / 10])
def test_rotation_on_a_twisted_closed_curve_is_quasi_periodic(rho):
    theta = 2 * np.pi * rho * np.arange(100)
    theta = theta + 0.3 * np.sin(theta)  # a non-uniform (but monotone) conjugacy
    assert classify(curve(theta))[0] == "quasi-periodic"


def test_torus_on_two_islands_is_quasi_periodic():
    theta = 2 * np.pi * 0.381966 * np.arange(100)
    pts = curve(theta) * 0.1 + np.where(np.arange(100) % 2 == 0, 1.0, -1.0)[:, None]
    assert classify(pts)[0] == "quasi-periodic"


def test_chaotic_maps_are_irregular():
    x, y = 0.1, 0.1
    henon = []
    for _ in range(1100):
        x, y = 1 - 1.4 * x * x + y, 0.3 * x
        henon.append((x, y))
    assert classify(np.array(henon[1000:]))[0] == "irregular"
    z = 0.3
    logistic = []
    for _ in range(1100):
        z = 4 * z * (1 - z)
        logistic.append((z, z * z))
    assert classify(np.array(logistic[1000:]))[0] == "irregular"


def test_tolerance_and_divergence():
    pts = np.tile([[0.0, 0.0], [1.0, 1.0]], (50, 1)) + np.random.default_rng(0).normal(0, 1e-3, (100, 2))
    assert classify(pts, tol=1e-2) == ("period-2", 2)
    assert classify(pts, tol=1e-5)[1] == 0
    bad = pts.copy()
    bad[10, 0] = np.nan
    assert classify(bad) == ("diverged", 0)


def test_classify_many_keeps_leading_shape():
    pts = np.zeros((3, 2, 100, 2))
    labels, periods = classify_many(pts)
    assert labels.shape == (3, 2) and np.all(periods == 1)
