"""Start from nothing: the subject's size from the visual hull, the first pose by a global search.

Shape: the built-in Brown model stands 1700 mm tall (head top over the floor in its default stance); every
length and radius is scaled by the subject's height over that, the height being the median top of the
subject's visual hull over the first frames (the hull's top is the highest point all views agree on).

First pose: the subject stands where the hull is; the heading is unknown and the front and the back of a
person look alike in silhouettes, so every one of `headings` headings is tried: poses drawn around the
standing pose at that heading are scored by the likelihood, and the best few headings are refined by a
cross-entropy search over all 31 parameters (the elite's mean and spread, redrawn), keeping poses the hard
prior accepts. When the best pose and the best one facing the other way score alike on one frame, a first
track from each decides (`datasets.pose2sim`): the wrong way round fits the following frames worse.
Deterministic for a seed.
"""
from __future__ import annotations

import numpy as np

MODEL_HEIGHT_MM = 1700.0     # head top of BodyModel.default() in its default pose, feet on the floor
HEADING = 2
POSITION = slice(3, 6)
# Spread (rad) of the joint angles drawn around the standing pose: legs and arms move, the rest little.
_JOINT_SPREAD = np.array([0.15, 0.15, 0.0,  0.0, 0.0, 0.0,
                          0.35, 0.35, 0.2, 0.4,  0.35, 0.35, 0.2, 0.4,
                          0.1, 0.1, 0.5, 0.5, 0.4, 0.5,  0.1, 0.1, 0.5, 0.5, 0.4, 0.5,
                          0.15, 0.15,  0.2, 0.2, 0.2])


def scaled_body(body, height_mm):
    """body with all lengths and radii scaled to a standing height of height_mm."""
    from swarmtrack.body import BodyModel
    s = float(height_mm) / MODEL_HEIGHT_MM
    limbs = np.array(body.limbs, dtype=float)
    limbs[:, :2] *= s
    return BodyModel(limbs, np.array(body.lengths) * s, body.motion_std, body.lower, body.upper,
                     self_intersection_tolerance_mm=body.self_intersection_tolerance_mm)


def height_from_tops(tops, low=1200.0, high=2200.0) -> float:
    """The subject's height (mm) from per-frame hull tops: their median, within [low, high] mm."""
    tops = np.asarray([t for t in tops if np.isfinite(t)], dtype=float)
    if not len(tops):
        raise ValueError("no subject found in the first frames' silhouettes (is anyone in every view?); "
                         "give the shape with --shape FILE")
    return float(np.clip(np.median(tops), low, high))


def standing_pose(body, position_xy, heading):
    """The default stance of body at (x, y) on the floor, facing heading (rad)."""
    pose = body.default_pose()
    pose[5] = pose[5] * float(np.asarray(body.lengths)[[2, 3]].sum()) / 870.0   # pelvis height scales with the legs
    pose[3], pose[4] = position_xy
    pose[HEADING] = heading
    return pose


def _draw(rng, mean, spread, n, lower, upper):
    poses = mean[None, :] + rng.standard_normal((n, len(mean))) * spread[None, :]
    return np.clip(poses, lower, upper)


def search_initial_pose(lik, body, position_xy, seed=0, headings=12, per_heading=150, keep=4, rounds=12,
                        samples=200, elite=20):
    """The best poses found around (x, y) by heading hypotheses and a cross-entropy search (see the module).

    lik: a Likelihood with the first frame's observation set; headings: how many, evenly spread, or a list of
    headings (rad) to try. Returns (candidates, details): up to `keep` (log-likelihood, pose) pairs, best first,
    one per refined heading hypothesis."""
    rng = np.random.default_rng(seed)
    lower, upper = np.array(body.lower), np.array(body.upper)
    spread = _JOINT_SPREAD.copy()
    spread[POSITION] = [100.0, 100.0, 40.0]
    hypotheses = ([2 * np.pi * k / headings for k in range(headings)] if np.isscalar(headings)
                  else [float(h) for h in headings])
    first = []
    for h in hypotheses:
        mean = standing_pose(body, position_xy, h)
        s = spread.copy()
        s[HEADING] = np.pi / len(hypotheses) if np.isscalar(headings) else 0.15
        poses = _draw(rng, mean, s, per_heading, lower, upper)
        poses[0] = mean
        poses = poses[np.asarray(body.is_valid(poses), dtype=bool)]
        ll = np.asarray(lik.evaluate(np.ascontiguousarray(poses)))
        best = int(np.argmax(ll))
        first.append((float(ll[best]), h, poses[best]))
    first.sort(key=lambda x: -x[0])
    results = []
    for score, h, start in first[:keep]:
        mean, s = start.copy(), spread.copy()
        s[HEADING] = 0.2
        best_pose, best_ll = start, score
        for _ in range(rounds):
            poses = _draw(rng, mean, s, samples, lower, upper)
            poses = poses[np.asarray(body.is_valid(poses), dtype=bool)]
            if len(poses) < elite:
                continue
            ll = np.asarray(lik.evaluate(np.ascontiguousarray(poses)))
            order = np.argsort(-ll)[:elite]
            if ll[order[0]] > best_ll:
                best_ll, best_pose = float(ll[order[0]]), poses[order[0]]
            mean = poses[order].mean(0)
            s = np.maximum(poses[order].std(0), 0.05 * spread)
        results.append((best_ll, h, np.asarray(best_pose, dtype=float)))
    results.sort(key=lambda x: -x[0])
    details = {"headings_tried": len(hypotheses), "position_xy_mm": [float(v) for v in position_xy],
               "refined": [{"start_heading_deg": float(np.degrees(h)) % 360,
                            "heading_deg": float(np.degrees(p[HEADING])) % 360, "loglik": float(ll)}
                           for ll, h, p in results],
               "evaluations": len(hypotheses) * per_heading + len(results) * rounds * samples}
    return [(ll, p) for ll, _, p in results], details


def turned_away(candidates, min_turn=np.pi / 2):
    """The best candidate whose heading differs from the best one's by more than min_turn (the subject seen
    the other way round), or None."""
    h0 = candidates[0][1][HEADING]
    for ll, pose in candidates[1:]:
        d = np.angle(np.exp(1j * (pose[HEADING] - h0)))
        if abs(d) > min_turn:
            return ll, pose
    return None
