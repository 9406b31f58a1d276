"""Broken and hostile BVH files through ``workbench exaggerate``: a correct
result or a one-line error naming the file (and the line), within the time and
memory limits, and nothing written outside the output folder."""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from fuzz.cli_worker import CliWorker, check_outcome, examples, snapshot
from fuzz.test_fuzz_recordings import FUZZ_SETTINGS, hostile_text
from motion.rigs import rig_bvh

CHANNELS = ("Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
GROUPS = ("right_arm", "left_arm", "right_leg", "left_leg", "full_body")
numbers = st.one_of(st.floats(-200, 200), st.sampled_from([0.0, 1e308, -1e308, 1e7, 1e-300]),
                    st.sampled_from(["nan", "inf", "-inf", "1e309", "x", "", "0x1"]))
_counter = itertools.count()
# A failing example holds whole files: hypothesis warns that its repr is long.
pytestmark = pytest.mark.filterwarnings("ignore::hypothesis.errors.HypothesisWarning")


@pytest.fixture(scope="module")
def worker():
    runner = CliWorker()
    yield runner
    runner.close()


def _number(value) -> str:
    return value if isinstance(value, str) else f"{value:.6g}"


@st.composite
def random_trees(draw):
    """A random hierarchy (any shape, any channels) with a matching motion."""
    n = draw(st.integers(1, 25))
    parents = [-1] + [draw(st.integers(0, i - 1)) for i in range(1, n)]
    pool = draw(st.lists(st.sampled_from(["Hips", "Spine", "LeftArm", "RightArm", "LeftUpLeg",
                                          "RightUpLeg", "Head", "j", "x_end"]), min_size=1))
    names = [draw(st.sampled_from(pool)) + (str(i) if draw(st.booleans()) else "") for i in range(n)]
    channels = [draw(st.lists(st.sampled_from(CHANNELS), max_size=6, unique=True)) for _ in range(n)]
    children = {i: [j for j in range(n) if parents[j] == i] for i in range(n)}
    lines = ["HIERARCHY"]

    def write(index, depth):  # hypothesis trees are small: recursion is fine here
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if index == 0 else 'JOINT'} {names[index]}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET " + " ".join(_number(draw(numbers)) for _ in range(3)))
        if channels[index]:
            lines.append(f"{pad}  CHANNELS {len(channels[index])} {' '.join(channels[index])}")
        for child in children[index]:
            write(child, depth + 1)
        if not children[index] and draw(st.booleans()):
            lines.extend([pad + "  End Site", pad + "  {", pad + "    OFFSET 0 1 0", pad + "  }"])
        lines.append(pad + "}")

    write(0, 0)
    n_channels = sum(map(len, channels))
    n_frames = draw(st.integers(1, 12))
    lines += ["MOTION", f"Frames: {n_frames}", "Frame Time: 0.0333333"]
    for _ in range(n_frames):
        lines.append(" ".join(_number(draw(st.floats(-90, 90))) for _ in range(n_channels)))
    return lines


def deep_chain(depth: int) -> list[str]:
    lines = ["HIERARCHY", "ROOT Hips", "{", "OFFSET 0 90 0", "CHANNELS 3 Xposition Yposition Zposition"]
    for index in range(depth):
        lines += [f"JOINT j{index}", "{", "OFFSET 0 0.1 0", "CHANNELS 1 Xrotation"]
    lines += ["}"] * (depth + 1) + ["MOTION", "Frames: 2", "Frame Time: 0.1"]
    lines += [" ".join(["0"] * (3 + depth))] * 2
    return lines


@st.composite
def bvh_texts(draw):
    kind = draw(st.sampled_from(["rig", "rig", "rig", "tree", "deep"]))
    if kind == "rig":
        lines = rig_bvh(draw(st.sampled_from(["motionbuilder", "mixamo", "opaque"])),
                        n_frames=draw(st.integers(1, 60))).splitlines()
    elif kind == "tree":
        lines = draw(random_trees())
    else:
        lines = deep_chain(draw(st.sampled_from([5, 200, 1022, 1500, 10_000])))
    motion = lines.index("MOTION")
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 2, 3]))):
        mutation = draw(st.sampled_from(["frames", "time", "value", "offset", "line", "drop",
                                         "brace", "channels", "name", "truncate", "tokens"]))
        if mutation == "frames":
            lines[motion + 1] = "Frames: " + draw(st.sampled_from(
                ["0", "-1", "1.5", "999999999999", "99999999", "10", "", "x", "9" * 100]))
        elif mutation == "time":
            lines[motion + 2] = "Frame Time: " + draw(st.sampled_from(
                ["0", "-0.1", "1e308", "1e-300", "nan", "inf", "x", "", "100"]))
        elif mutation == "value" and len(lines) > motion + 3:
            row = draw(st.integers(motion + 3, len(lines) - 1))
            words = lines[row].split() or ["0"]
            words[draw(st.integers(0, len(words) - 1))] = _number(draw(numbers)) or "0"
            lines[row] = " ".join(words)
        elif mutation == "offset":
            rows = [i for i, line in enumerate(lines[:motion]) if "OFFSET" in line]
            if rows:
                row = draw(st.sampled_from(rows))
                lines[row] = "OFFSET " + " ".join(_number(draw(numbers)) for _ in range(3))
        elif mutation == "line":
            lines.insert(draw(st.integers(0, len(lines))), draw(hostile_text).replace("\n", " "))
        elif mutation == "drop" and len(lines) > 1:
            del lines[draw(st.integers(0, len(lines) - 1))]
        elif mutation == "brace":
            lines.insert(draw(st.integers(1, motion)), draw(st.sampled_from(["{", "}", "}}}", "{{"])))
        elif mutation == "channels":
            rows = [i for i, line in enumerate(lines[:motion]) if "CHANNELS" in line]
            if rows:
                lines[draw(st.sampled_from(rows))] = "CHANNELS " + draw(st.sampled_from(
                    ["999999999 Xrotation", "2 Xrotation Xrotation", "3 Xrotation Yrotation",
                     "1 Bogus", "-1", "7 " + " ".join(CHANNELS + ("Xrotation",))]))
        elif mutation == "name":
            rows = [i for i, line in enumerate(lines[:motion]) if "JOINT" in line]
            if rows:
                row = draw(st.sampled_from(rows))
                lines[row] = "JOINT " + draw(st.sampled_from(["Hips", "x" * 100_000, "../../x", "{"]))
        elif mutation == "truncate":
            text = "\n".join(lines)
            lines = text[:draw(st.integers(0, len(text)))].split("\n")
            if "MOTION" not in lines:
                break
            motion = lines.index("MOTION")
        elif mutation == "tokens":
            lines.insert(draw(st.integers(1, motion)), "OFFSET 0 0 0 " * 10_000)
        if "MOTION" in lines:
            motion = lines.index("MOTION")
        else:
            break
    return "\n".join(lines) + "\n"


@settings(max_examples=examples(40), **FUZZ_SETTINGS)
@given(text=bvh_texts(), group=st.sampled_from(GROUPS),
       order=st.one_of(st.just(("2", "0", "1")), st.just(("2", "0", "1")), st.tuples(
           st.sampled_from(["2", "0.5", "1e308", "-3", "nan"]),
           st.sampled_from(["0", "0.2", "1e308", "-1e308"]),
           st.sampled_from(["1", "0.05", "1e308"]))),
       extra=st.sampled_from([[], ["--no-ground"], ["--method", "caf"], ["--method", "smooth"]]),
       camera=st.booleans())
def test_broken_bvh_files(worker, tmp_path_factory, text, group, order, extra, camera):
    magnitude, start, duration = order
    tmp_path = tmp_path_factory.mktemp("bvh")
    root = tmp_path / f"case{next(_counter)}"
    for name in ("in", "out", "cwd"):
        (root / name).mkdir(parents=True)
    clip = root / "in" / "clip.bvh"
    clip.write_text(text, encoding="utf-8")
    before = snapshot(tmp_path)
    argv = ["exaggerate", str(clip), "--group", group, f"--magnitude={magnitude}",
            f"--start={start}", f"--duration={duration}", "-o", str(root / "out" / "x.bvh"),
            "--json", *extra]
    if camera:
        argv += ["--camera", str(root / "out" / "camera.json")]
    outcome = worker.run(argv, root / "cwd")
    event(f"exit {outcome.code}")  # --hypothesis-show-statistics: how many succeed
    check_outcome(outcome, names=[clip], root=tmp_path,
                  before=before, allowed=root / "out")
    if outcome.code == 0:
        summary = json.loads(outcome.stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
        assert summary["output"] == str(root / "out" / "x.bvh")
        again = worker.run(["exaggerate", str(root / "out" / "x.bvh"), "--group", group,
                            "--magnitude", "1", "--start", "0", "--duration", "1",
                            "-o", str(root / "out" / "y.bvh")], root / "cwd")
        # What the workbench writes it reads back (the rig may still not suit the group).
        assert again.escaped is None and "Traceback" not in again.stderr, again.stderr
        assert again.code == 0 or "BVH" not in again.stderr.split("error:")[-1][:40], again.stderr
