"""Broken and hostile recording files through ``workbench measure`` and
``workbench record --source replay``: a correct result or a one-line error
naming the file (and the line), within the time and memory limits, and nothing
written outside the output folder."""

from __future__ import annotations

import itertools
import json

import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

from fuzz.cli_worker import CliWorker, check_outcome, examples, snapshot

# No shrinking: each example costs a command run, and the failing file is shown as found.
FUZZ_SETTINGS = dict(deadline=None, database=None, suppress_health_check=list(HealthCheck),
                     phases=[Phase.explicit, Phase.generate])
_counter = itertools.count()
# A failing example holds whole files: hypothesis warns that its repr is long.
pytestmark = pytest.mark.filterwarnings("ignore::hypothesis.errors.HypothesisWarning")


@pytest.fixture(scope="module")
def worker():
    runner = CliWorker()
    yield runner
    runner.close()


def good_rows(n: int, rate: float = 100.0) -> list[str]:
    return [f"{i / rate:.6f},{0.01 * (i % 7):.4f},{-0.02 * (i % 5):.4f},1.0000,{4 if 3 <= i < n - 3 else 0}"
            for i in range(n)]


hostile_text = st.one_of(
    st.text(max_size=30),
    st.sampled_from(["", ".", "..", "../../x", "/etc/passwd", "a" * 5000, "\x00" * 100, "nan", "inf",
                     "-inf", "1e308", "-1e308", "1e-300", "true", "9" * 5000, "0x10", "1_000"]),
)
json_scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20),
                         st.floats(allow_nan=False, allow_infinity=False), hostile_text)
json_values = st.recursive(json_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12)


@st.composite
def headers(draw):
    header = {"format": 1, "label": "circle", "rate": 100.0, "source": "simulated"}
    keys = st.sampled_from(["format", "label", "rate", "source", "device", "calibration", "metadata"])
    for key in draw(st.one_of(st.just([]), st.lists(keys, max_size=4))):
        header[key] = draw(json_values)
    text = json.dumps(header)
    kind = draw(st.sampled_from(["plain", "plain", "plain", "deep", "broken", "huge", "none"]))
    if kind == "deep":
        depth = draw(st.integers(30, 30_000))
        text = '{"metadata": ' + "[" * depth + "]" * depth + "}"
    elif kind == "broken":
        text = text[:draw(st.integers(0, len(text)))]
    elif kind == "huge":
        text = json.dumps({"label": "circle", "metadata": {"x": "y" * draw(st.integers(60_000, 70_000))}})
    return None if kind == "none" else "# workbench-recording " + text


@st.composite
def recording_texts(draw):
    """(text, line) of a recording file, ``line`` the 1-based line a targeted
    corruption sits on (None when the damage has no single line)."""
    header = draw(headers())
    n = draw(st.one_of(st.integers(10, 80), st.integers(0, 12)))
    lines = ([header] if header is not None else []) + ["t,ax,ay,az,buttons"] + good_rows(n)
    target = None
    for _ in range(draw(st.sampled_from([0, 0, 1, 2, 3]))):
        kind = draw(st.sampled_from(["field", "columns", "row", "duplicate", "time", "insert"]))
        data_lines = range(2 if header is not None else 1, len(lines))
        if kind == "columns":
            index = 1 if header is not None else 0
            lines[index] = draw(st.sampled_from([
                "t,ax,ay", "t,ax,ay,az,ax", ",".join(["t", "ax", "ay", "az"] + ["x"] * 100_000),
                "t,ax,ay,az,buttons," + ",".join(f"c{i}" for i in range(100)), "", "#"]))
        elif not data_lines:
            continue
        elif kind == "field":
            row = draw(st.sampled_from(list(data_lines)))
            fields = lines[row].split(",")
            fields[draw(st.integers(0, len(fields) - 1))] = draw(hostile_text).replace("\n", "")
            lines[row] = ",".join(fields)
        elif kind == "row":
            row = draw(st.sampled_from(list(data_lines)))
            lines[row] = draw(hostile_text).replace("\n", " ").replace("\r", " ")
        elif kind == "duplicate":
            row = draw(st.sampled_from(list(data_lines)))
            lines.insert(row, lines[row])
        elif kind == "time":
            row = draw(st.sampled_from(list(data_lines)))
            fields = lines[row].split(",")
            fields[0] = draw(st.sampled_from(["1e308", "-1e308", "100000", "-5", "61", "1e-300"]))
            lines[row] = ",".join(fields)
        elif kind == "insert":
            lines.insert(draw(st.integers(0, len(lines))), draw(hostile_text).replace("\n", " "))
    text = "\n".join(lines) + "\n"
    if draw(st.integers(0, 5)) == 0:
        text = text[:draw(st.integers(0, len(text)))]  # truncated anywhere
    return text, target


@st.composite
def non_number_cases(draw):
    """A valid file with one accelerometer field replaced by a word: the error names that line."""
    n = draw(st.integers(12, 60))
    lines = ["t,ax,ay,az,buttons"] + good_rows(n)
    row = draw(st.integers(1, n))
    fields = lines[row].split(",")
    fields[draw(st.integers(1, 3))] = draw(st.text("abcxyz\x00é ;", min_size=1, max_size=5000))
    lines[row] = ",".join(fields)
    return "\n".join(lines) + "\n", row + 1


def _sandbox(tmp_path):
    root = tmp_path / f"case{next(_counter)}"
    for name in ("in", "out", "cwd"):
        (root / name).mkdir(parents=True)
    return root


def _run_both(worker, tmp_path, text, line=None, label=None):
    root = _sandbox(tmp_path)
    path = root / "in" / "gesture.csv"
    path.write_bytes(text.encode("utf-8", errors="surrogatepass"))
    before = snapshot(tmp_path)
    outcome = worker.run(["measure", str(path), "--json"], root / "cwd")
    event(f"exit {outcome.code}")  # --hypothesis-show-statistics: how many succeed
    check_outcome(outcome, names=[path], root=tmp_path, before=before, allowed=root / "out",
                  line=line)
    if outcome.code == 0:
        json.loads(outcome.stdout, parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    argv = ["record", "--source", "replay", str(path), "-o", str(root / "out" / "copy.csv")]
    if label is not None:
        argv.append(f"--label={label}")
    outcome = worker.run(argv, root / "cwd")
    check_outcome(outcome, names=[path, "--label"], root=tmp_path, before=before,
                  allowed=root / "out", line=line)
    if outcome.code == 0:
        copy = worker.run(["measure", str(root / "out" / "copy.csv")], root / "cwd")
        assert copy.code == 0, copy.stderr  # every recording written reads back


@settings(max_examples=examples(70), **FUZZ_SETTINGS)
@given(case=recording_texts(), label=st.one_of(st.none(), hostile_text))
def test_broken_recordings(worker, tmp_path_factory, case, label):
    text, line = case
    _run_both(worker, tmp_path_factory.mktemp("rec"), text, line, label)


@settings(max_examples=examples(15), **FUZZ_SETTINGS)
@given(case=non_number_cases())
def test_a_bad_number_names_its_line(worker, tmp_path_factory, case):
    text, line = case
    _run_both(worker, tmp_path_factory.mktemp("num"), text, line)


def test_the_harness_catches_a_traceback(worker, tmp_path):
    """The checks can fail: a usage error (exit 2, several lines) is reported."""
    outcome = worker.run(["measure", "--json"], tmp_path)  # argparse error: exit 2
    with pytest.raises(AssertionError):
        check_outcome(outcome, names=["x"], root=tmp_path, before=snapshot(tmp_path),
                      allowed=tmp_path)
