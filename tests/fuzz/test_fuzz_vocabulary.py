"""Broken and hostile vocabulary folders (vocabulary.json and the files around
it) through ``workbench train``: a model or a one-line error naming the file,
within the time and memory limits, never reading or writing outside the folder."""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from fuzz.cli_worker import CliWorker, check_outcome, examples, snapshot
from fuzz.test_fuzz_recordings import FUZZ_SETTINGS, good_rows, hostile_text, json_values

_counter = itertools.count()
pytestmark = pytest.mark.filterwarnings("ignore::hypothesis.errors.HypothesisWarning")
SECRET = "root:x:0:0:secret outside the folder"


@pytest.fixture(scope="module")
def worker():
    runner = CliWorker()
    yield runner
    runner.close()


def recording_text(label: str | None, seed: int) -> str:
    header = "" if label is None else "# workbench-recording " + json.dumps({"label": label}) + "\n"
    rows = good_rows(30 + seed % 20)
    return header + "t,ax,ay,az,buttons\n" + "\n".join(rows) + "\n"


file_names = st.one_of(
    st.sampled_from(["a/one.csv", "b/two.csv", "a/missing.csv", "../outside.csv",
                     "../../etc/passwd", "/etc/passwd", "a/../../outside.csv", "", ".", "a",
                     "a/link.csv", "a\x00b.csv", "b/" + "n" * 300 + ".csv"]),
    hostile_text)
entries = st.one_of(
    st.fixed_dictionaries({}, optional={
        "group": st.one_of(st.sampled_from(["right_arm", "left_leg", "full_body", "nowhere"]),
                           json_values),
        "description": st.one_of(st.text(max_size=20), json_values),
        "train": st.one_of(st.lists(file_names, max_size=3), json_values),
        "test": st.one_of(st.lists(file_names, max_size=3), json_values)}),
    json_values)


@st.composite
def manifests(draw):
    kind = draw(st.sampled_from(["good", "good", "entries", "any", "text", "none"]))
    if kind == "none":
        return None
    if kind == "text":
        return draw(st.sampled_from(["", "{", "[" * 50_000 + "]" * 50_000, '{"gestures": NaN}',
                                     "\x00\xff", '{"gestures": {"a": {"train": "a/one.csv"}}}']))
    if kind == "any":
        return json.dumps(draw(json_values))
    if kind == "good":
        gestures = {"a": {"group": "right_arm", "train": ["a/one.csv"]},
                    "b": {"group": "left_leg", "train": ["b/two.csv"]}}
    else:
        labels = st.one_of(st.sampled_from(["a", "b", "../x", "", ".", "x" * 100]), hostile_text)
        gestures = draw(st.dictionaries(labels, entries, max_size=3))
    return json.dumps({"format": 1, "gestures": gestures})


@settings(max_examples=examples(30), **FUZZ_SETTINGS)
@given(manifest=manifests(),
       labels=st.tuples(st.sampled_from([None, "a", "../../x", "b", ""]),
                        st.sampled_from([None, "b", "a b", "x" * 5000])),
       folder_names=st.sampled_from([("a", "b"), ("a", "a"), ("..a", "b"), ("a", "b c ")]),
       split=st.sampled_from(["train", "all"]),
       link=st.booleans())
def test_broken_vocabulary_folders(worker, tmp_path_factory, manifest, labels, folder_names,
                                   split, link):
    tmp_path = tmp_path_factory.mktemp("vocab")
    root = tmp_path / f"case{next(_counter)}"
    for name in ("out", "cwd"):
        (root / name).mkdir(parents=True)
    (root / "outside.csv").write_text(SECRET + "\n")
    folder = root / "in"
    for index, (name, label) in enumerate(zip(folder_names, labels)):
        sub = folder / name
        sub.mkdir(parents=True, exist_ok=True)
        (sub / ("one.csv" if index == 0 else "two.csv")).write_text(recording_text(label, index))
    if link:
        (folder / folder_names[0] / "link.csv").symlink_to(root / "outside.csv")
    if manifest is not None:
        (folder / "vocabulary.json").write_bytes(manifest.encode("utf-8", errors="surrogatepass"))
    before = snapshot(tmp_path)
    output = root / "out" / "model.json"
    outcome = worker.run(["train", "--vocabulary", str(folder), "--split", split,
                          "-o", str(output)],
                         root / "cwd", time_limit=60)
    event(f"exit {outcome.code}")
    check_outcome(outcome, names=[folder], root=tmp_path, before=before, allowed=root / "out")
    assert SECRET not in outcome.stderr and SECRET not in outcome.stdout
    if outcome.code == 0:
        assert output.exists()
