"""Mutation testing of the core stages with mutmut, one module at a time.

    python tools/mutation.py                 # every module below, in order
    python tools/mutation.py caf deform      # just these
    python tools/mutation.py --list          # the modules and their tests
    python tools/mutation.py --check caf     # the current tests against the last survivors

For each module, mutmut (3.x) mutates only that file and runs only the fast
tests of that stage (the ones listed below), from a copy of the project in
build/mutation/<module>/mutants. The kill rate per module is printed and
written, with every surviving mutant's diff, to build/mutation/report.md;
survivors that cannot change behaviour are listed in docs/mutation.md.

mutmut reads its configuration from the pyproject.toml of the folder it runs
in, so each module gets a folder of its own holding links to the package and
the tests and a pyproject.toml made from the project's, with a [tool.mutmut]
table naming that module and its tests.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build" / "mutation"
REPORT = BUILD / "report.md"
EQUIVALENTS = ROOT / "docs" / "mutation.md"
TARGET_KILL_RATE = 0.85
TIMEOUT_MULTIPLIER = 5.0
TIMEOUT_CONSTANT_S = 10.0
# module -> (multiplier, constant s), where the default limit is far too long: mutmut
# stops a mutant after (test time + constant) x multiplier x 2 seconds of CPU time,
# which does not grow with the machine's load. The BVH reader's loop mutants (a line
# reader that never advances) each burnt (3 + 10) x 5 x 2 = 130 CPU seconds, minutes
# of wall time under nice; its tests use 3 CPU seconds in all.
TIMEOUTS = {"bvh": (2.0, 2.0)}

# name -> (files to mutate, fnmatch patterns relative to the project root; the fast tests)
MODULES = {
    "protocol": (["workbench/capture/protocol.py"],
                 ["tests/capture/test_capture_protocol.py",
                  "tests/capture/test_capture_report_bytes.py"]),
    "measure": (["workbench/capture/measure.py"],
                ["tests/capture/test_capture_measure.py",
                 "tests/capture/test_capture_simulated.py"]),
    "hmm": (["workbench/recognition/hmm*"],
            ["tests/recognition/test_hmm.py", "tests/recognition/test_hmm_oracle.py"]),
    "recognizer": (["workbench/recognition/recognizer.py"],
                   ["tests/recognition/test_recognizer.py",
                    "tests/recognition/test_recognizer_parts.py",
                    "tests/recognition/test_recognizer_rules.py",
                    "tests/recognition/test_recognizer_edges.py"]),
    "velocity": (["workbench/exaggeration/velocity.py"],
                 ["tests/exaggeration/test_velocity.py",
                  "tests/exaggeration/test_velocity_oracle.py"]),
    "caf": (["workbench/exaggeration/caf.py"],
            ["tests/exaggeration/test_caf.py", "tests/exaggeration/test_caf_oracle.py"]),
    "deform": (["workbench/mesh/deform.py"],
               ["tests/mesh/test_deform.py", "tests/mesh/test_deform_oracle.py"]),
    "ground": (["workbench/adaptation/ground.py"],
               ["tests/adaptation/test_ground_constraint.py",
                "tests/adaptation/test_ground_parts.py",
                "tests/adaptation/test_ground_oracle.py",
                "tests/adaptation/test_ground_exact.py"]),
    "camera": (["workbench/adaptation/camera.py"],
               ["tests/adaptation/test_auto_camera.py", "tests/adaptation/test_framing.py",
                "tests/adaptation/test_camera_oracle.py"]),
    "kinematics": (["workbench/motion/kinematics.py"],
                   ["tests/motion/test_kinematics.py", "tests/motion/test_bvh.py"]),
    "bvh": (["workbench/motion/bvh.py"],
            # test_export.py (15 s of whole-pipeline exports) left out: its BVH
            # writing and reading is what test_bvh*.py check directly, in a second.
            ["tests/motion/test_bvh.py", "tests/motion/test_bvh_oracle.py",
             "tests/motion/test_bvh_limits.py", "tests/motion/test_bvh_units.py",
             "tests/motion/test_bvh_export_points.py", "tests/motion/test_bvh_reading.py",
             "tests/motion/test_bvh_hierarchy.py", "tests/motion/test_bvh_motion_section.py",
             "tests/motion/test_bvh_layout.py"]),
}

STATUS_KILLED = {"killed", "timeout"}


def mutmut_config(files, tests, timeouts=(TIMEOUT_MULTIPLIER, TIMEOUT_CONSTANT_S)) -> str:
    tests = [t for t in tests if (ROOT / t).exists()]
    multiplier, constant = timeouts
    lines = ["", "[tool.mutmut]",
             'source_paths = ["workbench"]',
             f"only_mutate = {json.dumps(files)}",
             f"pytest_add_cli_args_test_selection = {json.dumps(tests)}",
             # No cache shared with the real runs; the shared data is not beside the copy.
             # No unraisable-exception plugin: it runs gc.collect() several times at the
             # end of every session, which in each forked mutant walks (and copies) the
             # whole heap the parent imported -- half of a one-test mutant's time.
             'pytest_add_cli_args = ["-p", "no:cacheprovider", "-p", "no:unraisableexception", '
             '"-m", "not browser and not shared_data"]',
             "use_git_change_detection = false",
             # A mutant's wall-clock limit is (its tests' time in the clean run + the
             # constant) x the multiplier; mutmut's defaults (1 s, 15) let a mutant that
             # loops run for a quarter of an hour, and timed out mutants whose tests take
             # a second when a busy machine (a load of 10-30) starved them for a few.
             f"timeout_multiplier = {multiplier}",
             f"timeout_constant = {constant}",
             ""]
    return "\n".join(lines)


def prepare(name: str) -> Path:
    files, tests = MODULES[name]
    folder = BUILD / name
    folder.mkdir(parents=True, exist_ok=True)
    for entry in ("workbench", "tests", "sample_data"):
        link = folder / entry
        if not link.is_symlink():
            link.symlink_to(ROOT / entry, target_is_directory=True)
    # mutmut copies the package's Python files into mutants/, not its links to the
    # bundled folders; the package then finds them beside itself (workbench.resources).
    (folder / "mutants").mkdir(exist_ok=True)
    for entry in ("sample_data", "notebooks"):
        link = folder / "mutants" / entry
        if not link.is_symlink():
            link.symlink_to(ROOT / entry, target_is_directory=True)
    pyproject = (ROOT / "pyproject.toml").read_text()
    pyproject = re.sub(r"(?ms)^\[tool\.mutmut\].*?(?=^\[|\Z)", "", pyproject)
    (folder / "pyproject.toml").write_text(pyproject + mutmut_config(files, tests, TIMEOUTS.get(name, (TIMEOUT_MULTIPLIER, TIMEOUT_CONSTANT_S))))
    return folder


# One BLAS thread per mutant: the mutants already run side by side, and OpenBLAS's
# spinning threads on a busy machine made small linear algebra (hmmlearn's 2x2
# triangular solves) about ten times slower, which stretched every per-mutant timeout.
SINGLE_THREADED = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                          "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")}


def environment() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env.update(SINGLE_THREADED)
    return env


def mutmut(folder: Path, *args, capture=False, log=None) -> subprocess.CompletedProcess:
    env = environment()
    command = ["nice", "-n", "10", sys.executable, "-m", "mutmut", *args]
    if log is not None:
        with open(log, "w") as out:
            return subprocess.run(command, cwd=folder, env=env, text=True, stdout=out,
                                  stderr=subprocess.STDOUT, check=False)
    return subprocess.run(command, cwd=folder, env=env, text=True,
                          capture_output=capture, check=False)


def results(folder: Path) -> dict[str, str]:
    """mutant name -> status, from ``mutmut results --all true``."""
    out = mutmut(folder, "results", "--all", "true", capture=True).stdout
    found = {}
    for line in out.splitlines():
        match = re.match(r"\s*(\S+__mutmut_\d+):\s*(\S.*)$", line)
        if match:
            found[match.group(1)] = match.group(2).strip()
    return found


DIFFS = """
import json, sys
from mutmut.__main__ import find_mutant, get_diff_for_mutant
out = {}
for name in json.load(sys.stdin):
    out[name] = get_diff_for_mutant(name, path=find_mutant(name).path)
print(json.dumps(out))
"""


def diffs(folder: Path, names: list[str]) -> dict[str, str]:
    """Each mutant's diff, from one process (``mutmut show`` starts one per mutant)."""
    if not names:
        return {}
    env = environment()
    run = subprocess.run([sys.executable, "-c", DIFFS], cwd=folder, env=env, text=True,
                         input=json.dumps(names), capture_output=True, check=False)
    if run.returncode != 0:
        raise SystemExit(f"could not read the mutants' diffs in {folder}: {run.stderr[-2000:]}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def equivalents() -> set[str]:
    """The mutants docs/mutation.md explains as equivalent (their names in backticks),
    leaving out the paragraphs that list the ones killed after the run or not yet killed."""
    if not EQUIVALENTS.exists():
        return set()
    paragraphs = re.split(r"\n\s*\n", EQUIVALENTS.read_text())
    explained = [p for p in paragraphs
                 if not p.lstrip().startswith(("Not yet killed", "Killed after"))]
    return set(re.findall(r"`([\w.ǁ]+__mutmut_\d+)`", "\n\n".join(explained)))


def run_module(name: str, children: int) -> dict:
    folder = prepare(name)
    started = time.monotonic()
    # mutmut keeps its results in the copy: a second run only re-runs the mutants
    # whose function or tests changed.
    run = mutmut(folder, "run", "--max-children", str(children), log=folder / "run.log")
    if run.returncode != 0:
        raise SystemExit(f"mutmut failed on {name}: see {folder / 'run.log'}")
    statuses = results(folder)
    survivors = sorted(m for m, s in statuses.items() if s not in STATUS_KILLED)
    killed = sum(s in STATUS_KILLED for s in statuses.values())
    explained = equivalents()
    summary = {"module": name, "files": MODULES[name][0], "mutants": len(statuses),
               "killed": killed, "survived": len(survivors),
               "equivalent": sum(m in explained for m in survivors),
               "no_tests": sum(s == "no tests" for s in statuses.values()),
               "kill_rate": killed / len(statuses) if statuses else float("nan"),
               "seconds": round(time.monotonic() - started),
               "survivors": diffs(folder, survivors)}
    (BUILD / f"{name}.json").write_text(json.dumps(summary, indent=1))
    return summary


CHECK = """
import json, os, signal, sys
import pytest
from mutmut.mutation.trampoline import set_mutant_under_test
names, args = json.load(sys.stdin)
pytest.main(["--collect-only", "-q", *args])        # imports once, before the forks
verdicts = {}
for name in names:
    pid = os.fork()
    if pid == 0:
        signal.alarm(300)
        sys.stdout = sys.stderr = open(os.devnull, "w")
        set_mutant_under_test(name)
        os._exit(int(pytest.main(["-x", "-q", *args])))
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    verdicts[name] = "survived" if code == 0 else "killed" if code in (1, -14) else f"exit {code}"
print(json.dumps(verdicts))
"""


def check(name: str, mutants: list[str], only: list[str] | None = None,
          exclude: list[str] | None = None) -> dict[str, str]:
    """Run the module's tests as they are now against each named mutant (default: the
    survivors of the last run), switched on through mutmut's trampoline in the run's
    copy of the package: which mutants the tests added since kill. ``exclude``: tests
    (``-k`` words) left out, e.g. the tests of a fix made after the run, which fail on
    the run's copy of the module whatever the mutant."""
    folder = BUILD / name
    if not mutants:
        mutants = list(json.loads((BUILD / f"{name}.json").read_text())["survivors"])
    # files or pytest node ids (FILE::TEST) of files that exist
    tests = [t for t in (only or MODULES[name][1]) if (ROOT / t.split("::")[0]).exists()]
    # the run's copy of the tests, brought up to date (with the helper modules they import)
    for source in sorted((ROOT / "tests").rglob("*.py")):
        target = folder / "mutants" / source.relative_to(ROOT)
        if not target.exists() or target.read_bytes() != source.read_bytes():
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
    args = ["-p", "no:cacheprovider", "-p", "no:unraisableexception",
            "-m", "not browser and not shared_data", *tests]
    if exclude:
        args += ["-k", " and ".join(f"not {word}" for word in exclude)]
    run = subprocess.run([sys.executable, "-c", CHECK], cwd=folder / "mutants", env=environment(),
                         text=True, input=json.dumps([mutants, args]), capture_output=True,
                         check=False)
    if run.returncode != 0:
        raise SystemExit(f"could not check the mutants of {name}: {run.stderr[-2000:]}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def write_report():
    rows, details = [], []
    explained = equivalents()
    for name in MODULES:
        path = BUILD / f"{name}.json"
        if not path.exists():
            continue
        s = json.loads(path.read_text())
        unexplained = [m for m in s["survivors"] if m not in explained]
        rows.append(f"| {name} | {s['mutants']} | {s['killed']} | {s['survived']} | "
                    f"{s['survived'] - len(unexplained)} | {100 * s['kill_rate']:.1f} % |")
        for mutant in unexplained:
            details.append(f"### {mutant}\n\n```diff\n{s['survivors'][mutant].strip()}\n```\n")
    text = ("# Mutation testing\n\n| module | mutants | killed | survived | of them equivalent "
            "| kill rate |\n| --- | ---: | ---: | ---: | ---: | ---: |\n" + "\n".join(rows)
            + "\n\n## Survivors not explained in docs/mutation.md\n\n" + "\n".join(details))
    REPORT.write_text(text)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help=f"any of {', '.join(MODULES)}")
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--children", type=int, default=2, help="mutants run at once")
    parser.add_argument("--report-only", action="store_true",
                        help="rewrite the report from the last runs")
    parser.add_argument("--check", metavar="MODULE",
                        help="run MODULE's current tests against the mutants named after it "
                             "(default: the survivors of its last run)")
    parser.add_argument("--tests", nargs="+", metavar="FILE",
                        help="with --check: only these test files or FILE::TEST node ids "
                             "(the ones added since the run)")
    parser.add_argument("--exclude", nargs="+", metavar="WORD",
                        help="with --check: leave out the tests these -k words name (the tests "
                             "of a fix made after the run)")
    args = parser.parse_args(argv)
    if args.check:
        verdicts = check(args.check, args.modules, args.tests, args.exclude)
        for mutant, verdict in sorted(verdicts.items()):
            print(f"{verdict:9s} {mutant}")
        killed = sum(v == "killed" for v in verdicts.values())
        print(f"{killed} of {len(verdicts)} killed by the tests as they are now")
        return 0
    if args.list:
        for name, (files, tests) in MODULES.items():
            print(f"{name:11s} {' '.join(files)}  <-  {' '.join(tests)}")
        return 0
    unknown = [m for m in args.modules if m not in MODULES]
    if unknown:
        parser.error(f"unknown module(s) {', '.join(unknown)}; choose from {', '.join(MODULES)}")
    BUILD.mkdir(parents=True, exist_ok=True)
    below = []
    if not args.report_only:
        for name in args.modules or list(MODULES):
            s = run_module(name, args.children)
            print(f"{name:11s} {s['killed']:4d}/{s['mutants']:<4d} killed "
                  f"{100 * s['kill_rate']:5.1f} %  ({s['survived']} survived, "
                  f"{s['equivalent']} of them equivalent; {s['seconds']} s)", flush=True)
            if not s["kill_rate"] >= TARGET_KILL_RATE:
                below.append(name)
    rows = write_report()
    print("\n".join(rows))
    print(f"survivors: {REPORT}")
    return 1 if below else 0


if __name__ == "__main__":
    sys.exit(main())
