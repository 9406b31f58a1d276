"""Run ``workbench.cli.main`` on many generated files, each under limits.

A fuzz case writes hostile files into a fresh folder and runs one command line
through the real entry point. Starting Python (and numpy, scipy) for every case
would cost a second each, so one worker process runs the cases in turn: it
starts with its address space limited (``resource.setrlimit``, MEMORY_LIMIT),
imports the workbench once, then for each case calls ``main(argv)`` in the
case's folder with a time limit (``signal.alarm``, TIME_LIMIT_S) and reports
the exit code, stdout, stderr and any exception that escaped ``main`` (a
traceback, MemoryError, the time limit). A worker that dies is replaced.

``check_outcome`` holds what every case must satisfy: exit 0, or exit 1 with
one line on stderr naming the file; no traceback; nothing written outside the
case's output folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

MEMORY_LIMIT = int(1.5 * 1024 ** 3)
TIME_LIMIT_S = 20
# Hypothesis runs this many examples per fuzz test; WORKBENCH_FUZZ_EXAMPLES raises it.
EXAMPLES_ENV = "WORKBENCH_FUZZ_EXAMPLES"


def examples(default: int) -> int:
    value = os.environ.get(EXAMPLES_ENV, "").strip()
    return int(value) if value else default


_WORKER = r'''
import contextlib, io, json, os, resource, signal, sys, traceback
resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
import numpy  # noqa: F401 - imported once, before the cases
import workbench.cli, workbench.capture.io, workbench.motion.bvh  # noqa: E401
import workbench.pipeline.commands, workbench.recognition.recognizer  # noqa: E401

class TimeLimit(BaseException):
    pass

def on_alarm(signum, frame):
    raise TimeLimit()

signal.signal(signal.SIGALRM, on_alarm)
reply = os.fdopen(REPLY_FD, "w")
for line in sys.stdin:
    case = json.loads(line)
    out, err = io.StringIO(), io.StringIO()
    escaped = None
    os.chdir(case["cwd"])
    signal.alarm(case["time_limit"])
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = workbench.cli.main(case["argv"])
    except TimeLimit:
        code, escaped = None, "time limit of %d s exceeded" % case["time_limit"]
    except SystemExit as exit_:
        code = exit_.code
    except BaseException:
        code, escaped = None, traceback.format_exc()
    finally:
        signal.alarm(0)
    reply.write(json.dumps({"code": code, "stdout": out.getvalue()[-20000:],
                            "stderr": err.getvalue()[-20000:], "escaped": escaped}) + "\n")
    reply.flush()
'''


@dataclass
class Outcome:
    code: int | None
    stdout: str
    stderr: str
    escaped: str | None  # a traceback, or why the worker stopped


class CliWorker:
    """One long-lived worker process running ``main(argv)`` under the limits."""

    def __init__(self, memory_limit: int = MEMORY_LIMIT):
        self.memory_limit = memory_limit
        self.process = None

    def _start(self):
        read_end, write_end = os.pipe()
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1",
                   MKL_NUM_THREADS="1", PYTHONPATH=os.pathsep.join(sys.path))
        code = (_WORKER.replace("MEMORY_LIMIT_BYTES", str(self.memory_limit))
                .replace("REPLY_FD", str(write_end)))
        self.process = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                        pass_fds=(write_end,), env=env, text=True)
        os.close(write_end)
        self.replies = os.fdopen(read_end, "r")

    def run(self, argv: list[str], cwd: Path, time_limit: int = TIME_LIMIT_S) -> Outcome:
        if self.process is None or self.process.poll() is not None:
            self._close_replies()
            self._start()
        self.process.stdin.write(json.dumps({"argv": [str(a) for a in argv], "cwd": str(cwd),
                                             "time_limit": time_limit}) + "\n")
        self.process.stdin.flush()
        line = self.replies.readline()
        if not line:  # the worker died (killed past the memory limit, a crash)
            status = self.process.wait(timeout=30)
            stderr = self.process.stderr.read()[-4000:]
            self.process.stderr.close()
            self.process = None
            return Outcome(None, "", stderr, f"the worker died (status {status}): {stderr}")
        reply = json.loads(line)
        return Outcome(reply["code"], reply["stdout"], reply["stderr"], reply["escaped"])

    def _close_replies(self):
        replies, self.replies = getattr(self, "replies", None), None
        if replies is not None:
            replies.close()

    def close(self):
        if self.process is not None:
            if self.process.poll() is None:
                self.process.stdin.close()
                try:
                    self.process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    self.process.kill()
                    self.process.wait()
            self.process.stderr.close()
        self.process = None
        self._close_replies()


def snapshot(root: Path) -> dict:
    """Every file under ``root`` with its size and modification time."""
    return {str(p.relative_to(root)): (p.lstat().st_size, p.lstat().st_mtime_ns)
            for p in root.rglob("*")}


def check_outcome(outcome: Outcome, *, names, root: Path, before: dict, allowed: Path,
                  line: int | None = None) -> None:
    """What every case must satisfy (AssertionError otherwise).

    names : strings of which the error must contain one (the file it is about)
    root, before, allowed : nothing under ``root`` may change except inside ``allowed``
    line : when given, a refusal must name this line
    """
    detail = f"\nexit {outcome.code}\nstderr: {outcome.stderr[-3000:]}\nescaped: {outcome.escaped}"
    assert outcome.escaped is None, "escaped main():" + detail
    assert "Traceback" not in outcome.stderr, detail
    assert outcome.code in (0, 1), detail
    if outcome.code == 1:
        lines = [text for text in outcome.stderr.splitlines()
                 if not text.startswith(" ") and "Warning:" not in text]
        assert len(lines) == 1 and lines[0].startswith("workbench ") and ": error: " in lines[0], \
            "not a one-line error:" + detail
        assert len(lines[0]) < 1500, "error message too long:" + detail
        assert any(str(name) in lines[0] for name in names), "the error names no file:" + detail
        if line is not None:
            assert f"line {line}" in lines[0], f"the error names no line {line}:" + detail
    else:
        for word in ("Infinity", "NaN"):
            assert word not in outcome.stdout, f"{word} printed with exit 0:" + detail
    after = snapshot(root)
    allowed_prefix = str(allowed.relative_to(root))
    changed = {name for name in set(after) | set(before)
               if after.get(name) != before.get(name)
               and not (name == allowed_prefix or name.startswith(allowed_prefix + os.sep))}
    assert not changed, f"written outside {allowed}: {sorted(changed)[:10]}" + detail
