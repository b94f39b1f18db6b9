"""NumPy reference of the feature maps (edge distance map and per-pixel Gaussian-mixture silhouettes).

Mirrors cpp/src/edge_map.cpp and cpp/src/background_model.cpp step by step; see FeatureOptions for the
definitions.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage


def rgb_to_grey(image):
    """OpenCV's fixed-point RGB -> grey: (4899 R + 9617 G + 1868 B + 2^13) >> 14."""
    image = np.asarray(image)
    if image.ndim == 2:
        return image.copy()
    rgb = image.astype(np.int64)
    return ((4899 * rgb[..., 0] + 9617 * rgb[..., 1] + 1868 * rgb[..., 2] + 8192) >> 14).astype(np.uint8)


def _correlate(img, kx, ky):
    """Separable correlation with OpenCV's BORDER_REFLECT_101 (numpy's 'reflect')."""
    rx, ry = len(kx) // 2, len(ky) // 2
    p = np.pad(img, ((ry, ry), (rx, rx)), mode="reflect")
    tmp = sum(kx[i] * p[:, i:i + img.shape[1]] for i in range(len(kx)))
    return sum(ky[j] * tmp[j:j + img.shape[0], :] for j in range(len(ky)))


def gaussian_kernel(ksize, sigma):
    """The blur kernel in units of 2^-14, summing to exactly 2^14 (the centre absorbs the rounding)."""
    x = np.arange(ksize) - (ksize - 1) / 2
    k = np.exp(-x * x / (2 * sigma * sigma))
    q = np.floor(k / k.sum() * 2**14 + 0.5).astype(np.int64)
    q[ksize // 2] += 2**14 - q.sum()
    return q


def edge_distance_map(grey, edge_threshold=20.0, blur_ksize=7, blur_sigma=1.5, silhouette=None,
                      mask_edges_with_silhouette=False, mask_dilation_px=5):
    """uint8 (H, W) grey -> uint8 (H, W) edge distance map, 255 on an edge."""
    g = np.asarray(grey, dtype=np.int64)
    gx = _correlate(g, np.array([-1, 0, 1]), np.array([1, 2, 1]))
    gy = _correlate(g, np.array([1, 2, 1]), np.array([-1, 0, 1]))
    edges = (gx * gx + gy * gy > 16.0 * edge_threshold**2).astype(np.int64)
    if mask_edges_with_silhouette and silhouette is not None:
        import cv2  # only for the shape of OpenCV's elliptical structuring element
        r = mask_dilation_px
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)).astype(bool)
        near = ndimage.binary_dilation(np.asarray(silhouette) > 0, structure=disk)
        edges[~near] = 0
    k = gaussian_kernel(blur_ksize, blur_sigma)
    blurred = _correlate(edges.astype(np.int64), k, k)               # exact integers
    line = 2**14 * int(k[blur_ksize // 2])                            # a one-pixel line's value
    return np.minimum(255, (255 * blurred + line // 2) // line).astype(np.uint8)


def learn_background(frames, gmm_components=3, gmm_iterations=10, min_std=6.0):
    """(k, H, W[, C]) uint8 -> per-pixel mixture (means, stds (K, C, H, W), weights (K, H, W)) as float32.

    Vectorised over pixels; the same EM as the C++ core (quantile initialisation, log-domain E step,
    variance floor min_std^2, an empty component restarts at the pixel's global statistics).
    """
    f = np.asarray(frames, dtype=np.float64)
    if f.ndim == 3:
        f = f[..., None]
    k, H, W, C = f.shape
    K = gmm_components
    x = f.reshape(k, H * W, C).transpose(1, 0, 2)  # (P, k, C)
    floor = min_std * min_std
    gmean = x.mean(axis=1)                                          # (P, C)
    gvar = np.maximum(((x - gmean[:, None]) ** 2).mean(axis=1), floor)
    lum = x.sum(axis=2)
    order = np.argsort(lum, axis=1, kind="stable")
    idx = [order[:, min(k - 1, int((j + 0.5) * k / K))] for j in range(K)]
    mu = np.stack([np.take_along_axis(x, i[:, None, None], axis=1)[:, 0] for i in idx], axis=1)  # (P, K, C)
    var = np.repeat(gvar[:, None], K, axis=1)
    w = np.full((H * W, K), 1.0 / K)
    for _ in range(gmm_iterations):
        d = x[:, :, None, :] - mu[:, None]                          # (P, k, K, C)
        logp = np.log(w)[:, None] - 0.5 * (d * d / var[:, None] + np.log(var[:, None])).sum(axis=3)
        r = np.exp(logp - logp.max(axis=2, keepdims=True))
        r /= r.sum(axis=2, keepdims=True)                            # (P, k, K)
        n = r.sum(axis=1)                                           # (P, K)
        empty = n < 1e-3
        safe = np.where(empty, 1.0, n)
        m = np.einsum("pik,pic->pkc", r, x) / safe[..., None]
        v = np.einsum("pik,pikc->pkc", r, (x[:, :, None, :] - m[:, None]) ** 2) / safe[..., None]
        mu = np.where(empty[..., None], gmean[:, None], m)
        var = np.where(empty[..., None], gvar[:, None], np.maximum(v, floor))
        w = np.where(empty, 1e-3, n / k)
        w = w / w.sum(axis=1, keepdims=True)
    # Heaviest component first (stable for ties), as the core stores them.
    rank = np.argsort(-w, axis=1, kind="stable")
    w = np.take_along_axis(w, rank, axis=1)
    mu = np.take_along_axis(mu, rank[..., None], axis=1)
    var = np.take_along_axis(var, rank[..., None], axis=1)
    means = mu.transpose(1, 2, 0).reshape(K, C, H, W).astype(np.float32)
    stds = np.sqrt(var).transpose(1, 2, 0).reshape(K, C, H, W).astype(np.float32)
    weights = w.T.reshape(K, H, W).astype(np.float32)
    return means, stds, weights


def classify(image, means, stds, weights, foreground_odds=1.0):
    """uint8 image -> uint8 silhouette (255 foreground): no component with w N(x) >= odds / 256^C."""
    K, C, H, W = means.shape
    x = np.asarray(image, dtype=np.float32).reshape(H, W, C).transpose(2, 0, 1)  # (C, H, W)
    s = stds.astype(np.float64)
    log_uniform = np.log(foreground_odds) - C * np.log(256.0)
    tau = (2 * (np.log(weights.astype(np.float64)) - 0.5 * C * np.log(2 * np.pi) - log_uniform
                - np.log(s).sum(axis=1))).astype(np.float32)
    inv_var = (1.0 / (s * s)).astype(np.float32)
    background = np.zeros((H, W), dtype=bool)
    for j in range(K):
        d2 = np.zeros((H, W), dtype=np.float32)
        for c in range(C):
            d = x[c] - means[j, c]
            d2 = d2 + d * d * inv_var[j, c]
        background |= d2 <= tau[j]
    return np.where(background, 0, 255).astype(np.uint8)
