"""NumPy reference of the core's periodic DOFs (cpp/include/swarmtrack/periodic.hpp, Tracker::weighted_mean,
the first-order shift): differences the short way round, returning their input's bits when it is already
within half a turn, and the weighted mean around the heaviest particle."""
from __future__ import annotations

import numpy as np

HALF_TURN = np.pi
TURN = 2 * np.pi


def _round_half_away(x):
    """std::round: halves away from zero (np.round rounds them to even)."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def shortest_turn(d):
    """d plus the whole turns that bring it into [-pi, pi]; d itself where it is there."""
    d = np.asarray(d, dtype=float)
    outside = (d > HALF_TURN) | (d < -HALF_TURN)
    return np.where(outside, d - TURN * _round_half_away(d / TURN), d)


def near_turn(value, reference):
    """value plus the whole turns that bring it within half a turn of reference; value itself where it is."""
    value = np.asarray(value, dtype=float)
    d = value - reference
    outside = (d > HALF_TURN) | (d < -HALF_TURN)
    return np.where(outside, value - TURN * _round_half_away(d / TURN), value)


def weighted_mean(particles, weights, periodic=()):
    """sum_i w_i x_i; on a periodic DOF whose particles are not all within half a turn of the heaviest one
    (the first of the largest weight), the mean of the values brought there, summed in particle order."""
    particles, weights = np.asarray(particles, dtype=float), np.asarray(weights, dtype=float)
    mean = weights @ particles
    heaviest = int(np.argmax(weights))
    for d in periodic:
        near = near_turn(particles[:, d], particles[heaviest, d])
        if np.array_equal(near, particles[:, d]):
            continue
        total = 0.0
        for w, x in zip(weights, near):
            total += w * x
        mean[d] = total
    return mean


def first_order_shift(last_mean, previous_mean, max_abs_diff, periodic=()):
    """The last change of the estimate (the short way round on a periodic DOF), clamped to +-max_abs_diff."""
    change = np.asarray(last_mean, dtype=float) - previous_mean
    for d in periodic:
        change[d] = shortest_turn(change[d])
    return np.clip(change, -np.asarray(max_abs_diff), max_abs_diff)


def attractor_near(a, x, periodic=()):
    """(n, 31) attractors a as a velocity rule sees them from positions x: periodic DOFs within half a turn."""
    a = np.array(a, dtype=float, copy=True)
    for d in periodic:
        a[:, d] = near_turn(a[:, d], x[:, d])
    return a
