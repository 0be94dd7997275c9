"""The belief file the belief stage writes and ``pipeline.plan belief=<file>`` reads: versioned, complete, and
refused with a clear error when it is not."""
from __future__ import annotations

import json

import numpy as np
import pytest

from perception.belief.belief_file import belief_files, load_belief_file
from perception.belief.particles import FORMAT_VERSION


def _object_folder(tmp_path):
    folder = tmp_path / "drawers_100000"
    folder.mkdir()
    (folder / "mobility.urdf").write_text("<robot name='x'/>")
    return folder


def test_belief_file_round_trip_keeps_object_and_views(tmp_path, cabinet_belief):
    folder = _object_folder(tmp_path)
    belief = cabinet_belief({"object": {"name": "drawers", "folder": str(folder)}, "camera": {"fovy_deg": 40.0}})
    path = belief.save(tmp_path / "beliefs" / "belief_000.npz")
    loaded = load_belief_file(path)
    assert loaded.object_folder == folder and loaded.path == path
    assert loaded.belief.meta["format_version"] == FORMAT_VERSION == 2
    assert np.array_equal(loaded.belief.extrinsics, belief.extrinsics)
    assert np.array_equal(loaded.belief.axis, belief.axis) and np.array_equal(loaded.belief.segments, belief.segments)
    assert belief_files(path) == [path] == belief_files(path.parent)
    other = belief.save(tmp_path / "more" / "belief_000.npz")
    assert belief_files([str(other.parent), path]) == [other, path]  # a list: its files in list order


def test_incomplete_or_unknown_files_are_refused(tmp_path, cabinet_belief):
    folder = _object_folder(tmp_path)
    with pytest.raises(ValueError, match=r"meta has no \['camera'\]"):
        load_belief_file(cabinet_belief({"object": {"folder": str(folder)}}).save(tmp_path / "a.npz"))
    with pytest.raises(ValueError, match=r"meta has no \['object.folder'\]"):
        load_belief_file(cabinet_belief({"object": {"name": "x"}, "camera": {}}).save(tmp_path / "b.npz"))
    with pytest.raises(FileNotFoundError, match="has no mobility.urdf"):
        load_belief_file(cabinet_belief({"object": {"folder": str(tmp_path)}, "camera": {}}).save(tmp_path / "c.npz"))
    old = tmp_path / "old.npz"
    with np.load(tmp_path / "a.npz") as data:
        arrays = {k: data[k] for k in data.files}
    arrays["meta"] = np.array(json.dumps(json.loads(str(arrays["meta"])) | {"format_version": 1}))
    np.savez(old, **arrays)
    with pytest.raises(ValueError, match="format_version 1 is not supported .*reads 2"):
        load_belief_file(old)


def test_belief_paths_name_what_is_expected(tmp_path):
    with pytest.raises(FileNotFoundError, match="expected oracle, detector, a belief file or a folder"):
        belief_files(tmp_path / "nothing")
    with pytest.raises(FileNotFoundError, match="a folder without belief files"):
        belief_files(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"belief=\[\]"):
        belief_files([])


def test_execution_camera_pose_from_view_0():
    """The plan puts the execution camera at a file's view 0 (``robot.judge.camera_pose`` of its extrinsics)."""
    import sapien

    from robot.judge import camera_pose

    pose = sapien.Pose([0.3, -1.2, 1.1], [0.9, 0.1, 0.3, -0.2])
    cv_of_entity = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1.0]])  # x fwd, y left, z up
    extrinsics = cv_of_entity @ np.linalg.inv(pose.to_transformation_matrix())
    assert np.allclose(camera_pose(extrinsics).to_transformation_matrix(), pose.to_transformation_matrix())
