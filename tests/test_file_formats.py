"""Malformed Brown/PARSEC text files give a clear ValueError naming the file (hypothesis-generated)."""
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st_h

import swarmtrack as st
from swarmtrack.body import read_poses


@settings(max_examples=40, deadline=None)
@given(count=st_h.integers(0, 120).filter(lambda n: n != 58))
def test_shape_file_with_wrong_count(tmp_path_factory, count):
    path = tmp_path_factory.mktemp("shape") / "BodyShapeParameters.txt"
    path.write_text(" ".join(["50"] * count))
    with pytest.raises(st.FormatError, match="BodyShapeParameters.txt: expected 58"):
        st.BodyModel.from_brown_files(path)


@settings(max_examples=40, deadline=None)
@given(junk=st_h.text(alphabet="abcxyz!@#,;", min_size=1, max_size=8), where=st_h.integers(0, 57))
def test_shape_file_with_text(tmp_path_factory, junk, where):
    path = tmp_path_factory.mktemp("shape") / "BodyShapeParameters.txt"
    items = ["50"] * 58
    items[where] = junk
    path.write_text(" ".join(items))
    with pytest.raises(st.FormatError, match=f"item {where + 1} is not a number"):
        st.BodyModel.from_brown_files(path)


def test_shape_file_with_bad_values(tmp_path, body):
    body.write_brown_files(tmp_path)
    shape = tmp_path / "BodyShapeParameters.txt"
    values = shape.read_text().split()
    values[45] = "-10"  # a negative length
    shape.write_text(" ".join(values))
    with pytest.raises(st.FormatError, match="BodyShapeParameters.txt: length L\\[5\\]"):
        st.BodyModel.from_brown_files(shape)
    values[45] = "nan"
    shape.write_text(" ".join(values))
    with pytest.raises(st.FormatError, match="not finite"):
        st.BodyModel.from_brown_files(shape)


def test_pose_parameters_with_min_above_max(tmp_path, body):
    body.write_brown_files(tmp_path)
    p = tmp_path / "PoseParameters.txt"
    values = p.read_text().split()
    values[31 + 9], values[62 + 9] = "1", "0"
    p.write_text(" ".join(values))
    with pytest.raises(st.FormatError, match=r"PoseParameters.txt: DOF 9 \(left knee\): min 1 \(item 41\) "
                                             r"> max 0 \(item 72\); need min <= max"):
        st.BodyModel.from_brown_files(tmp_path / "BodyShapeParameters.txt", p)


@settings(max_examples=30, deadline=None)
@given(count=st_h.integers(1, 200).filter(lambda n: n % 31))
def test_poses_file_with_partial_line(tmp_path_factory, count):
    path = tmp_path_factory.mktemp("poses") / "poses.txt"
    path.write_text(" ".join(["0.1"] * count))
    with pytest.raises(st.FormatError, match="poses.txt: expected a multiple of 31"):
        read_poses(path)
