"""glTF 2.0 export: the file's contents, and the Khronos validator on every real clip."""

from __future__ import annotations

import json
import struct

import numpy as np
import pytest

from tests.conftest import BVH_DIR, real_bvh_clips, require_shared
from workbench.mesh.character import build_character, character_for_motion, segment_ends
from workbench.mesh.deform import deform, hierarchy_index
from workbench.mesh.gltf import (
    ValidatorUnavailable, export_glb, look_at_quaternion, read_accessor, read_glb, validate_glb,
)
from workbench.motion.bodymap import body_map

from .helpers import real_result, synthetic_case

CAMERA = {"position": [300.0, 150.0, 300.0], "target": [0.0, 90.0, 0.0], "up": [0.0, 1.0, 0.0],
          "fov_deg": 40.0}
GROUPS = ("left_arm", "right_arm", "both_legs", "full_body", "upper_body", "left_leg")


def _validator_report(path):
    try:
        return validate_glb(path)
    except ValidatorUnavailable as exc:
        pytest.skip(f"glTF validator unavailable ({exc}); install it with `make node-tools`")


_accessor = read_accessor


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    skel, bmap, rest, result = synthetic_case("left_arm", magnitude=3.0)
    character = build_character(skel, bmap, rest, unit_scale=0.01)
    path = export_glb(tmp_path_factory.mktemp("glb") / "synthetic.glb", result, bmap, character,
                      expansion=2.0, camera=CAMERA)
    return path, character, deform(character, result, bmap, 2.0)


def test_file_layout(exported):
    path, character, d = exported
    raw = path.read_bytes()
    magic, version, total = struct.unpack_from("<III", raw)
    assert (magic, version, total) == (0x46546C67, 2, len(raw))
    doc, data = read_glb(path)
    assert doc["asset"]["version"] == "2.0"
    segment_nodes = [n for n in doc["nodes"] if "mesh" in n]
    assert [n["name"] for n in segment_nodes] == list(character.names)
    assert all(len(m["primitives"][0]["targets"]) == 2 for m in doc["meshes"])
    anim = doc["animations"][0]
    paths = sorted({(c["target"]["node"], c["target"]["path"]) for c in anim["channels"]})
    assert len(paths) == 16 * 3
    times = _accessor(doc, data, anim["samplers"][0]["input"])
    assert len(times) == d.n_frames and np.all(np.diff(times) > 0)
    cams = [n for n in doc["nodes"] if "camera" in n]
    assert len(cams) == 1 and doc["cameras"][0]["perspective"]["yfov"] == pytest.approx(np.deg2rad(40))
    assert doc["extras"]["ms_unit_m"] == pytest.approx(d.ms_unit * 0.01)


def test_file_reproduces_the_deformation_in_metres(exported):
    """Rebuild world vertices from the file (morph targets, weights, TRS) at a few frames."""
    from scipy.spatial.transform import Rotation

    path, character, d = exported
    doc, data = read_glb(path)
    anim = doc["animations"][0]
    tracks = {(c["target"]["node"], c["target"]["path"]):
              _accessor(doc, data, anim["samplers"][c["sampler"]]["output"]) for c in anim["channels"]}
    expected = d.world_vertices() * 0.01
    for frame in (0, int(np.argmax(d.fade)), d.n_frames - 1):
        for k, mesh in enumerate(doc["meshes"]):
            prim = mesh["primitives"][0]
            base = _accessor(doc, data, prim["attributes"]["POSITION"]).astype(float)
            t0 = _accessor(doc, data, prim["targets"][0]["POSITION"])
            t1 = _accessor(doc, data, prim["targets"][1]["POSITION"])
            w = tracks[(k, "weights")].reshape(-1, 2)[frame]
            local = base + w[0] * t0 + w[1] * t1
            R = Rotation.from_quat(tracks[(k, "rotation")][frame]).as_matrix()
            world = local @ R.T + tracks[(k, "translation")][frame]
            assert np.abs(world - expected[frame, k]).max() < 1e-4, (frame, mesh["name"])


def test_camera_looks_at_its_target():
    from scipy.spatial.transform import Rotation

    q = look_at_quaternion(CAMERA["position"], CAMERA["target"], CAMERA["up"])
    R = Rotation.from_quat(q).as_matrix()
    view = np.subtract(CAMERA["target"], CAMERA["position"])
    assert np.allclose(R @ [0, 0, -1], view / np.linalg.norm(view))
    assert (R @ [0, 1, 0])[1] > 0  # up stays up
    with pytest.raises(ValueError, match="coincide"):
        look_at_quaternion([1, 2, 3], [1, 2, 3], [0, 1, 0])


def test_validator_accepts_the_synthetic_export(exported):
    report = _validator_report(exported[0])
    issues = report["issues"]
    assert issues["numErrors"] == 0, issues["messages"]
    assert issues["numWarnings"] == 0, issues["messages"]
    assert report["info"]["animationCount"] == 1


def test_validator_finds_a_broken_file(exported, tmp_path):
    doc, data = read_glb(exported[0])
    doc["accessors"][0]["count"] = 10 ** 6  # past the end of its bufferView
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    broken = tmp_path / "broken.glb"
    broken.write_bytes(struct.pack("<III", 0x46546C67, 2, 28 + len(text) + len(data))
                       + struct.pack("<II", len(text), 0x4E4F534A) + text
                       + struct.pack("<II", len(data), 0x004E4942) + data)
    assert _validator_report(broken)["issues"]["numErrors"] > 0


def test_missing_validator_says_how_to_install_it(exported, tmp_path):
    with pytest.raises(ValidatorUnavailable, match="make node-tools"):
        validate_glb(exported[0], validator_dir=tmp_path)


@pytest.mark.shared_data
def test_validator_accepts_every_real_clip(tmp_path):
    require_shared(BVH_DIR)
    from workbench.motion.bvh import load_bvh
    from workbench.motion.kinematics import forward_kinematics

    clips = real_bvh_clips()
    assert clips
    for i, clip in enumerate(clips):
        motion = load_bvh(clip)
        positions = forward_kinematics(motion)
        bmap = body_map(motion.skeleton)
        character = character_for_motion(motion, bmap, positions)
        result = real_result(positions, motion.frame_time, bmap, GROUPS[i % len(GROUPS)])
        out = export_glb(tmp_path / f"{clip.stem}.glb", result, bmap, character, camera=CAMERA)
        issues = _validator_report(out)["issues"]
        assert issues["numErrors"] == 0, (clip.name, issues["messages"][:5])
        # the mesh spans its joints on the real clip too (every 50th frame or so)
        d = deform(character, result, bmap)
        frames = slice(0, None, max(1, d.n_frames // 50))
        world = d.world_vertices(frames)
        prox, dist = segment_ends(character, np.asarray(result.positions)[frames])
        assert np.allclose(world[:, :, 0], prox, atol=1e-6 * character.height), clip.name
        assert np.allclose(world[:, :, -1], dist, atol=1e-6 * character.height), clip.name
        arm = [character.names.index(f"left_{p}") for p in ("upper_arm", "forearm", "hand")]
        assert list(hierarchy_index(character, bmap, "left_arm")[arm]) == [0, 1, 2], clip.name


def test_export_from_a_unit_scale_builds_the_character(tmp_path):
    skel, bmap, rest, result = synthetic_case("both_legs")
    out = export_glb(tmp_path / "scale.glb", result, bmap, 0.01, max_fps=10)
    doc, data = read_glb(out)
    times = _accessor(doc, data, doc["animations"][0]["samplers"][0]["input"])
    assert len(times) < len(result.fade) // 2 and times[-1] == pytest.approx(
        (len(result.fade) - 1) * result.frame_time)
