"""NumPy reference of one APSOPF frame step and one APF frame step, with the C++ core's random
streams (Philox4x32-10 keyed by seed; counters (frame, particle, iteration, stream|attempt|block)).

The likelihood and the validity test are passed in as functions, so the step logic is checked on its
own: the tests use the NumPy reference likelihood and the (separately cross-checked) validity test.
"""
from __future__ import annotations

import numpy as np

from swarmtrack.reference.periodic import attractor_near, weighted_mean

MASK = np.uint64(0xFFFFFFFF)
STREAM = {"propagate": 1, "resample": 2, "velocity": 3, "replace": 4, "crossover": 5, "part_spread": 6}


def philox4x32_10(counter, key):
    """counter: (..., 4) integers < 2^32; key: (k0, k1) -> (..., 4) uint64 holding 32-bit outputs."""
    c = [np.asarray(counter, dtype=np.uint64)[..., i] for i in range(4)]
    k0, k1 = np.uint64(key[0]), np.uint64(key[1])
    for _ in range(10):
        p0 = np.uint64(0xD2511F53) * c[0]
        p1 = np.uint64(0xCD9E8D57) * c[2]
        c = [(p1 >> np.uint64(32)) ^ c[1] ^ k0, p1 & MASK, (p0 >> np.uint64(32)) ^ c[3] ^ k1, p0 & MASK]
        k0 = (k0 + np.uint64(0x9E3779B9)) & MASK
        k1 = (k1 + np.uint64(0xBB67AE85)) & MASK
    return np.stack(c, axis=-1)


class Streams:
    def __init__(self, seed):
        self.key = (int(seed) & 0xFFFFFFFF, (int(seed) >> 32) & 0xFFFFFFFF)

    def words(self, frame, particles, iteration, stream, attempt, block):
        """(len(particles), 4) raw 32-bit words (as uint64) of one block per particle."""
        particles = np.asarray(particles)
        word = (STREAM[stream] << 24) | ((attempt & 0xFF) << 16) | (block & 0xFFFF)
        ctr = np.stack([np.full(len(particles), frame), particles, np.full(len(particles), iteration),
                        np.full(len(particles), word)], axis=1)
        return philox4x32_10(ctr, self.key)

    def uniforms(self, frame, particles, iteration, stream, attempt, block):
        """(len(particles), 4) uniforms in (0, 1)."""
        return (self.words(frame, particles, iteration, stream, attempt, block).astype(np.float64) + 0.5) / 4294967296.0

    def uniform(self, frame, particles, iteration, stream, attempt=0):
        return self.uniforms(frame, particles, iteration, stream, attempt, 0)[:, 0]

    def normals(self, frame, particles, iteration, stream, attempt, n):
        """(len(particles), n) standard normals: Box-Muller in single precision on word pairs of consecutive
        blocks, each normal the exact double product of the float radius and cosine or sine."""
        x = np.concatenate([self.words(frame, particles, iteration, stream, attempt, b) for b in range((n + 3) // 4)],
                           axis=1)
        u = ((x[:, 0::2] >> np.uint64(9)).astype(np.float32) + np.float32(0.5)) * np.float32(2.0 ** -23)
        t = (x[:, 1::2] >> np.uint64(8)).astype(np.float32) * np.float32(2.0 ** -24)
        r = np.sqrt(np.float32(-2.0) * unit_log(u)).astype(np.float64)
        c, s = cos_sin_turn(t)
        z = np.empty(x.shape, dtype=np.float64)
        z[:, 0::2], z[:, 1::2] = r * c.astype(np.float64), r * s.astype(np.float64)
        return z[:, :n]


# The core's log and cos/sin (cpp/src/normals.cpp: fdlibm's logf, Cephes' sinf and cosf), operation for
# operation in float32 (NumPy's float32 arithmetic is IEEE single), so that the normals agree to the bit.
_F = np.float32
_LG = (_F(float.fromhex("0xaaaaaap-24")), _F(float.fromhex("0xccce13p-25")), _F(float.fromhex("0x91e9eep-25")),
       _F(float.fromhex("0xf89e26p-26")))
_LN2_HI, _LN2_LO = _F(6.9313812256e-01), _F(9.0580006145e-06)
_S = (_F(-1.6666654611e-1), _F(8.3321608736e-3), _F(-1.9515295891e-4))
_C = (_F(4.166664568298827e-2), _F(-1.388731625493765e-3), _F(2.443315711809948e-5))
_TWO_PI = _F(6.28318530718)


def unit_log(x):
    """log x for normal float32 x in (0, 1]."""
    bits = np.asarray(x, dtype=np.float32).view(np.uint32)
    m = ((bits & np.uint32(0x007FFFFF)) | np.uint32(0x3F800000)).view(np.float32)
    exponent = ((bits >> np.uint32(23)).astype(np.int32) - 127).astype(np.float32)
    high = m > _F(1.41421356)
    m = np.where(high, _F(0.5) * m, m)
    k = np.where(high, exponent + _F(1.0), exponent)
    f = m - _F(1.0)
    s = f / (_F(2.0) + f)
    z = s * s
    w = z * z
    r = z * (_LG[0] + w * _LG[2]) + w * (_LG[1] + w * _LG[3])
    hfsq = _F(0.5) * f * f
    return k * _LN2_HI - ((hfsq - (s * (hfsq + r) + k * _LN2_LO)) - f)


def cos_sin_turn(t):
    """cos and sin of 2 pi t for float32 t in [0, 1]."""
    t = np.asarray(t, dtype=np.float32)
    q = np.floor(_F(4.0) * t + _F(0.5))
    r = t - _F(0.25) * q
    x = r * _TWO_PI
    z = x * x
    sin_x = ((_S[2] * z + _S[1]) * z + _S[0]) * z * x + x
    cos_x = ((_C[2] * z + _C[1]) * z + _C[0]) * z * z - _F(0.5) * z + _F(1.0)
    quadrant = q - _F(4.0) * np.floor(_F(0.25) * q)
    odd = (quadrant == 1) | (quadrant == 3)
    c = np.where((quadrant == 1) | (quadrant == 2), _F(-1.0), _F(1.0)) * np.where(odd, sin_x, cos_x)
    s = np.where(quadrant >= 2, _F(-1.0), _F(1.0)) * np.where(odd, cos_x, sin_x)
    return c, s


def _replace_invalid(x, fallback, valid_fn, streams, frame, iteration):
    ok = valid_fn(x)
    good = np.flatnonzero(ok)
    before = x.copy()
    for i in np.flatnonzero(~ok):
        if len(good) == 0:
            x[i] = fallback[i]
        else:
            u = streams.uniform(frame, [i], iteration, "replace")[0]
            x[i] = before[good[min(len(good) - 1, int(u * len(good)))]]
    return x


# The DOF ranges of the body parts crossover exchanges: the legs, the arms, the thorax with the head.
BODY_PARTS = ((6, 10), (10, 14), (14, 20), (20, 26), (26, 31))


def _cross_over(x, pbest, rate, streams, frame, iteration):
    """Each particle, with probability rate, takes each body part (with probability 1/2) from a random
    partner's personal best (an invalid offspring is replaced as any invalid particle)."""
    n = len(x)
    idx = np.arange(n)
    u = streams.uniforms(frame, idx, iteration, "crossover", 0, 0)
    w = streams.uniforms(frame, idx, iteration, "crossover", 0, 1)
    pick = np.concatenate([u[:, 2:], w[:, :3]], axis=1)
    out = x.copy()
    for i in np.flatnonzero(u[:, 0] < rate):
        partner = min(n - 1, int(u[i, 1] * n))
        for p, (a, b) in enumerate(BODY_PARTS):
            if pick[i, p] < 0.5:
                out[i, a:b] = pbest[partner, a:b]
    return out


def _part_spread_scales(n, rate, scale, streams, frame):
    """Per particle and DOF, the factor on P_0 at a frame's start: scale on one random limb (the first four
    body parts: legs and arms) of the particles that re-spread one (probability rate), 1 elsewhere
    (SwarmOptions.part_spread_rate)."""
    out = np.ones((n, 31))
    limbs = BODY_PARTS[:4]
    if rate > 0:
        u = streams.uniforms(frame, np.arange(n), 0, "part_spread", 0, 0)
        for i in np.flatnonzero(u[:, 0] < rate):
            a, b = limbs[min(len(limbs) - 1, int(u[i, 1] * len(limbs)))]
            out[i, a:b] = scale
    return out


def _ring_best(fp, k):
    """For each particle i, the best of particles i - k .. i + k (cyclic; the first in that order on a tie)."""
    n = len(fp)
    out = np.empty(n, dtype=int)
    for i in range(n):
        ring = [(i + o) % n for o in range(-k, k + 1)]
        out[i] = ring[int(np.argmax(fp[ring]))]
    return out


def _normalise(loglik, beta=1.0):
    w = np.exp(beta * (loglik - loglik.max()))
    return w / w.sum()


def apsopf_step(pbest_prev, shift, frame, seed, max_abs_diff, loglik_fn, valid_fn, particles=50, budget=1000,
                alpha0=0.8, beta0=0.5, p0_scale=1.0, clamp_fraction=1 / 3, early_stop=True, stop_tolerance=1e-3,
                stop_patience=3, min_iterations=5, crossover_rate=0.0, neighbours=0, part_spread_rate=0.0,
                part_spread_scale=3.0, periodic=()):
    """Algorithm 1 for one frame (crossover_rate > 0: body parts of random partners' personal bests after
    each move, SwarmOptions.crossover_rate; neighbours > 0: a ring topology, SwarmOptions.neighbours;
    part_spread_rate > 0: the start re-spreads limbs, SwarmOptions.part_spread_rate; periodic: the
    model's periodic DOFs). Returns dict(particles=personal bests, weights, log_likelihoods,
    mean_pose, iterations, evaluations, best_per_iteration)."""
    s = Streams(seed)
    n, M = particles, budget // particles
    idx = np.arange(n)
    p0 = p0_scale * np.asarray(max_abs_diff)
    wide = _part_spread_scales(n, part_spread_rate, part_spread_scale, s, frame)
    x = pbest_prev + shift + wide * p0 * s.normals(frame, idx, 0, "propagate", 0, 31)   # x ~ N(p_{t-1}, P_0)
    x = _replace_invalid(x, pbest_prev, valid_fn, s, frame, 0)
    v = np.zeros_like(x)
    vmax = clamp_fraction * np.asarray(max_abs_diff)
    best, evaluations = [], 0
    for it in range(M):
        f = loglik_fn(x)
        evaluations += n
        if it == 0:
            pbest, fp = x.copy(), f.copy()
        else:
            better = f > fp
            pbest[better], fp[better] = x[better], f[better]
        g = int(np.argmax(fp))
        best.append(fp[g])
        done = it + 1
        if early_stop and done >= min_iterations and done > stop_patience and \
                best[done - 1] - best[done - 1 - stop_patience] < stop_tolerance:
            break
        if it == M - 1:
            break
        beta = beta0 * np.exp(1.0 - it / M)                    # Eq. 7
        P = alpha0 ** it * p0                                  # Eq. 6
        r = s.normals(frame, idx, it + 1, "velocity", 0, 93)
        social = pbest[_ring_best(fp, neighbours)] if neighbours else np.broadcast_to(pbest[g], x.shape)
        p_near = attractor_near(pbest, x, periodic)                  # the short way round, periodic DOFs
        g_near = attractor_near(social, x, periodic)
        v = r[:, :31] * P + beta * np.abs(r[:, 31:62]) * (p_near - x) + beta * np.abs(r[:, 62:]) * (g_near - x)
        v = np.clip(v, -vmax, vmax)
        x = x + v
        if crossover_rate > 0:
            x = _cross_over(x, pbest, crossover_rate, s, frame, it + 1)
        x = _replace_invalid(x, pbest, valid_fn, s, frame, it + 1)
    w = _normalise(fp)
    return dict(particles=pbest, weights=w, log_likelihoods=fp, mean_pose=weighted_mean(pbest, w, periodic),
                iterations=len(best),
                evaluations=evaluations, best_per_iteration=np.array(best))


def _resample(weights, n, u0):
    targets = (np.arange(n) + u0) / n
    return np.minimum(np.searchsorted(np.cumsum(weights), targets, side="left"), len(weights) - 1)


def beta_for_survival(loglik, rate):
    """Newton's method on log(beta), inside a bisection bracket, so that ESS / N of exp(beta (l - max l))
    equals rate (as the core)."""
    n = len(loglik)
    d = loglik - loglik.max()

    def excess(x):
        beta = np.exp(x)
        w = np.exp(np.maximum(beta * d, -700.0))
        s1, s2, a1, a2 = w.sum(), (w * w).sum(), (w * d).sum(), (w * w * d).sum()
        return s1 * s1 / (n * s2) - rate, beta * 2.0 * s1 * (a1 * s2 - s1 * a2) / (n * s2 * s2)

    lo, hi = np.log(1e-6), np.log(1e6)
    if excess(hi)[0] > 0:
        return np.exp(hi)
    if excess(lo)[0] < 0:
        return np.exp(lo)
    var = (d * d).mean() - d.mean() ** 2
    x = 0.5 * np.log(-np.log(rate) / var) if var > 0 else 0.5 * (lo + hi)
    if not lo < x < hi:
        x = 0.5 * (lo + hi)
    for _ in range(100):
        e, slope = excess(x)
        if e == 0:
            break
        if e > 0:
            lo = x
        else:
            hi = x
        with np.errstate(divide="ignore", invalid="ignore"):
            step = x - e / slope
        nxt = step if lo < step < hi else 0.5 * (lo + hi)
        converged = abs(nxt - x) < 1e-12
        x = nxt
        if converged or hi - lo < 1e-12:
            break
    return np.exp(x)


def _propagate(parents, shift, scale, frame, iteration, streams, valid_fn, max_redraws):
    out = parents.copy()
    pending = np.arange(len(parents))
    for attempt in range(max_redraws + 1):
        if len(pending) == 0:
            break
        cand = parents[pending] + shift + scale * streams.normals(frame, pending, iteration, "propagate", attempt, 31)
        ok = valid_fn(cand)
        out[pending[ok]] = cand[ok]
        pending = pending[~ok]
    out[pending] = parents[pending]  # still invalid after every redraw: keep the parent
    return out


def apf_step(particles_prev, weights_prev, shift, frame, seed, max_abs_diff, loglik_fn, valid_fn, layers=5,
             budget=1000, survival_rate=0.5, covariance_decay=0.5, p0_scale=1.0, max_redraws=20, periodic=()):
    """Deutscher & Reid's annealed particle filter for one frame (without crossover)."""
    s = Streams(seed)
    n = budget // layers
    p0 = p0_scale * np.asarray(max_abs_diff)
    current, w = particles_prev, weights_prev
    betas, rates = [], []
    for m in range(layers):
        idx = _resample(w, n, s.uniform(frame, [0], m, "resample")[0])
        scale = p0 * covariance_decay ** (0.5 * m)
        x = _propagate(current[idx], shift if m == 0 else 0.0, scale, frame, m, s, valid_fn, max_redraws)
        loglik = loglik_fn(x)
        beta = beta_for_survival(loglik, survival_rate)
        w = _normalise(loglik, beta)
        betas.append(beta)
        rates.append(1.0 / (n * (w * w).sum()))
        current = x
    return dict(particles=current, weights=w, log_likelihoods=loglik, mean_pose=weighted_mean(current, w, periodic),
                betas=np.array(betas),
                survival_rates=np.array(rates), evaluations=n * layers)
