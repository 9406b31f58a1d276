"""The bundled gesture vocabulary, sample_data/gestures, made by the simulated remote.

Regenerate it (byte for byte the same files) with::

    python -m workbench.capture.sample_data            # writes sample_data/gestures
    python -m workbench.capture.sample_data OUT_DIR    # somewhere else

Every gesture of ``workbench.capture.simulated.GESTURES`` gets one "recorded"
performance for training (``train.csv``: the one sample the paper asks of a
user) and ``len(TEST_VARIATIONS)`` more for testing, performed faster and
smaller, slower and bigger, and with the remote tilted, as people do.
``vocabulary.json`` maps each gesture to the limb group it exaggerates (the
paper's Figure 7: a swipe to the right selects the right arm) and lists the
train/test split. Seeds are fixed; the accelerations are decoded from integer
10-bit counts, so the files do not depend on floating-point details.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from workbench.capture.io import MANIFEST_NAME, format_recording
from workbench.capture.simulated import GESTURES, describe, simulate_gesture
from workbench.resources import sample_gestures
from workbench.storage import atomic_write

BASE_SEED = 20180515
FORMAT_VERSION = 1
DEFAULT_FOLDER = sample_gestures()

# gesture -> limb group (names from workbench.motion.bodymap.GROUP_NAMES).
DEFAULT_GROUPS = {
    "swipe_left": "left_arm",
    "swipe_right": "right_arm",
    "swipe_up": "upper_body",
    "swipe_down": "both_legs",
    "circle": "full_body",
    "shake": "head",
    "push": "right_arm",
    "pull": "left_arm",
    "down_then_left": "left_leg",
    "down_then_right": "right_leg",
}

TRAIN_VARIATION = {"speed": 1.0, "size": 1.0, "tilt_deg": 0.0}
TEST_VARIATIONS = (
    {"speed": 1.3, "size": 0.8, "tilt_deg": 0.0},
    {"speed": 0.8, "size": 1.2, "tilt_deg": 0.0},
    {"speed": 1.0, "size": 1.0, "tilt_deg": 25.0},
    {"speed": 1.15, "size": 1.1, "tilt_deg": -20.0},
)


def sample_files() -> dict:
    """relative path -> file text, for the whole folder (nothing written)."""
    files = {}
    manifest = {"format": FORMAT_VERSION, "made_by": "python -m workbench.capture.sample_data",
                "base_seed": BASE_SEED, "rate": 100.0, "gestures": {}}
    for index, name in enumerate(GESTURES):
        entry = {"group": DEFAULT_GROUPS[name], "description": describe(name),
                 "train": [], "test": []}
        performances = [("train", TRAIN_VARIATION), *[("test", v) for v in TEST_VARIATIONS]]
        for repetition, (split, variation) in enumerate(performances):
            seed = BASE_SEED + 100 * index + repetition
            recording = simulate_gesture(name, seed=seed, **variation)
            relative = f"{name}/{split}.csv" if split == "train" else \
                f"{name}/test_{repetition}.csv"
            files[relative] = format_recording(recording)
            entry[split].append(relative)
        manifest["gestures"][name] = entry
    files[MANIFEST_NAME] = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    return files


def write_sample_data(folder=DEFAULT_FOLDER) -> list[Path]:
    """Write the vocabulary to ``folder``; returns the paths written. Files of
    the folder that the generator does not make are left alone."""
    folder = Path(folder)
    written = []
    for relative, text in sample_files().items():
        path = folder / relative
        atomic_write(path, text, what="sample recording")
        written.append(path)
    return written


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder = Path(argv[0]) if argv else DEFAULT_FOLDER
    paths = write_sample_data(folder)
    size = sum(path.stat().st_size for path in paths)
    print(f"wrote {len(paths)} files ({size / 1024:.0f} KiB) to {folder}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
