"""BodyShapeParameters.txt as real data sets write it: what bodytrack accepts loads; the rest is refused in
one line naming the file, the entry, the value and the rule."""
import numpy as np
import pytest

import swarmtrack as st

UNUSED = [4, 8, 12, 16]        # feet and hands: not in the kinematic chain


def _write_shape(path, limbs, lengths):
    # The Brown layout: one limb per line, then the 18 lengths on one line (integers where whole).
    rows = [" ".join(f"{x:.17g}" for x in row) for row in limbs] + [" ".join(f"{x:.17g}" for x in lengths)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("unused", [0.0, -12.5, 1e5])
def test_unused_lengths_may_be_zero_or_any_finite_value(tmp_path, body, unused):
    lengths = body.lengths.copy()
    lengths[UNUSED] = unused
    shape = _write_shape(tmp_path / "BodyShapeParameters.txt", body.limbs, lengths)
    loaded = st.BodyModel.from_brown_files(shape)
    np.testing.assert_array_equal(loaded.lengths, lengths)
    poses = np.stack([body.default_pose()] * 2)
    poses[1, 19] = -1.2
    reference = st.BodyModel.from_brown_files(_write_shape(tmp_path / "ref.txt", body.limbs, body.lengths))
    for method in ("markers", "limb_frames", "is_valid", "pair_depths"):
        np.testing.assert_array_equal(getattr(loaded, method)(poses), getattr(reference, method)(poses), err_msg=method)


@pytest.mark.parametrize("row, col, value, message", [
    (None, 2, 0, "length L[2] = 0 must be finite and positive"),          # the left thigh's cone
    (None, 1, -5, "length L[1] = -5 must be finite and positive"),        # a hip offset
    (None, 16, "nan", "item 57 is not finite"),                          # unused, but still a number
    (3, 1, 0, "limb 3 (right_thigh) top radius = 0 must be finite and positive"),
    (0, 2, -0.5, "limb 0 (torso) x scale = -0.5 must be finite and positive"),
])
def test_bad_entries_are_named_with_value_and_rule(tmp_path, body, row, col, value, message):
    limbs, lengths = body.limbs.astype(object), body.lengths.astype(object)
    if row is None:
        lengths[col] = value
    else:
        limbs[row, col] = value
    path = tmp_path / "BodyShapeParameters.txt"
    path.write_text("\n".join(" ".join(str(x) for x in r) for r in limbs) + "\n" + " ".join(map(str, lengths)) + "\n")
    with pytest.raises(st.FormatError) as info:
        st.BodyModel.from_brown_files(path)
    text = str(info.value)
    assert text.startswith(str(path)) and message in text and "\n" not in text, text


def test_a_brown_folder_with_zero_foot_and_hand_lengths_loads(tmp_path, body):
    from swarmtrack.datasets import brown
    from swarmtrack.synth import make_sequence
    seq = make_sequence(frames=2, seed=0, width=64, height=48)
    folder = brown.export_brown(seq, tmp_path / "seq")
    lengths = seq.body.lengths.copy()
    lengths[UNUSED] = 0
    _write_shape(folder / "BodyShapeParameters.txt", seq.body.limbs, lengths)
    again = st.datasets.load(folder)
    np.testing.assert_array_equal(again.body.lengths[UNUSED], 0)
    np.testing.assert_array_equal(again.body.markers(again.initial_pose), seq.body.markers(again.initial_pose))
