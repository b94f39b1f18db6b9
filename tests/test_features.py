"""Edge and silhouette maps: the C++ core against the NumPy reference, and bad input."""
import numpy as np
import pytest

import swarmtrack as st
from swarmtrack.reference import features as ref
from swarmtrack.reference.scene import Scene


@pytest.fixture(scope="module", params=[False, True], ids=["grey", "colour"])
def scene(request, body):
    return Scene(body, seed=1, n_cameras=2, width=160, height=120, colour=request.param)


def _extract(scene, options):
    fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras], options)
    for c, bg in enumerate(scene.backgrounds):
        fx.learn_background(c, bg)
    return fx, fx.extract(scene.images)


@pytest.mark.parametrize("options", [
    dict(),
    dict(edge_threshold=8.0, blur_ksize=9, blur_sigma=2.5),
    dict(mask_edges_with_silhouette=True, mask_dilation_px=3),
    dict(gmm_components=2, min_std=3.0, foreground_odds=4.0),
], ids=["default", "blur", "masked", "gmm"])
def test_maps_match_reference(scene, options):
    o = st.FeatureOptions(**options)
    fx, obs = _extract(scene, o)
    for c, image in enumerate(scene.images):
        model = fx.background_model(c)
        means, stds, weights = ref.learn_background(scene.backgrounds[c], o.gmm_components, o.gmm_iterations,
                                                    o.min_std)
        # The mixtures agree to float32 rounding (both fit in float64, store float32); components of
        # (nearly) equal weight may be stored in the other order, at a handful of pixels.
        for name, ours in (("means", means), ("stds", stds), ("weights", weights)):
            close = np.isclose(model[name], ours, rtol=1e-5, atol=1e-3)
            assert np.mean(~close) < 1e-3, name
        sil = obs.silhouette_map(c)
        sil_ref = ref.classify(image, model["means"], model["stds"], model["weights"], o.foreground_odds)
        assert np.mean(sil != sil_ref) < 1e-3  # only pixels exactly at the decision boundary may differ
        grey = ref.rgb_to_grey(image)
        edge_ref = ref.edge_distance_map(grey, o.edge_threshold, o.blur_ksize, o.blur_sigma, sil,
                                         o.mask_edges_with_silhouette, o.mask_dilation_px)
        # Integer Sobel and fixed-point blur on both sides: identical maps.
        np.testing.assert_array_equal(obs.edge_map(c), edge_ref)


def test_silhouette_finds_the_subject(scene):
    _, obs = _extract(scene, st.FeatureOptions())
    for c, image in enumerate(scene.images):
        sil = obs.silhouette_map(c) > 0
        diff = np.abs(image.astype(int) - scene.backgrounds[c][0].astype(int))
        changed = (diff.max(axis=-1) if diff.ndim == 3 else diff) > 40
        assert sil[changed].mean() > 0.9            # the painted body is foreground
        assert sil[~changed].mean() < 0.05          # the rest is background
        assert obs.edge_map(c).max() == 255 and obs.edge_map(c).min() == 0


def test_ready_made_masks_are_used(scene):
    fx = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
    masks = [np.zeros(im.shape[:2], np.uint8) for im in scene.images]
    masks[0][10:20, 30:40] = 255
    obs = fx.extract(scene.images, masks)
    assert obs.silhouette_map(0).sum() == 100 * 255
    assert obs.silhouette_map(1).sum() == 0


def test_bad_images_name_the_camera(scene):
    fx, _ = _extract(scene, st.FeatureOptions())
    good = scene.images
    with pytest.raises(ValueError, match="images\\[1\\].*uint8"):
        fx.extract([good[0], good[1].astype(np.float32)])
    with pytest.raises(ValueError, match="images\\[0\\].*is 80x120, camera 0 is 160x120"):
        fx.extract([np.ascontiguousarray(good[0][:, :80]), good[1]])
    with pytest.raises(ValueError, match="expected 2 images"):
        fx.extract(good[:1])
    with pytest.raises(ValueError, match="images\\[1\\].*shape"):
        fx.extract([good[0], np.zeros((120, 160, 4), np.uint8)])
    fresh = st.FeatureExtractor([(c.width, c.height) for c in scene.cameras])
    with pytest.raises(ValueError, match="camera 0: no background model"):
        fresh.extract(good)
    with pytest.raises(ValueError, match="background frames of camera 1: expected a non-empty"):
        fresh.learn_background(1, np.zeros((0, 120, 160), np.uint8))
    with pytest.raises(ValueError, match="blur_ksize"):
        st.FeatureOptions(blur_ksize=4)


def test_image_views_give_the_contiguous_copys_maps(scene):
    fx, obs = _extract(scene, st.FeatureOptions())
    # A view of a larger frame (a crop with a row stride) and a Fortran-order copy: copied once at the boundary.
    views = [np.pad(im, [(0, 0), (0, 7)] + [(0, 0)] * (im.ndim - 2))[:, :im.shape[1]] for im in scene.images]
    views[1] = np.asfortranarray(scene.images[1])
    again = fx.extract(views)
    for c in range(len(scene.images)):
        np.testing.assert_array_equal(again.edge_map(c), obs.edge_map(c))
        np.testing.assert_array_equal(again.silhouette_map(c), obs.silhouette_map(c))
