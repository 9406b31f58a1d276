"""SessionState: the traits the panels share, their validation and add_recording."""

from __future__ import annotations

import numpy as np
import pytest
from traitlets import TraitError

from workbench.capture.recording import Recording
from workbench.ui.state import EXPANSION_RANGE, SessionState


def _recording(label="circle", n=20):
    t = np.arange(n) / 100.0
    return Recording(t=t, accel=np.zeros((n, 3)), label=label, source="simulated")


@pytest.mark.parametrize("name, value", [
    ("noise_kind", "pink"), ("snr", 0.0), ("snr", -1.0), ("n_copies", -1), ("n_frames", 0),
    ("n_components", -1), ("n_states", 0), ("order_group", "tail"), ("method", "magic"),
    ("expansion", EXPANSION_RANGE[0] - 0.01), ("expansion", EXPANSION_RANGE[1] + 0.01),
    ("camera_distance", 0.0), ("limb_groups", {"circle": "wing"}),
])
def test_invalid_values_are_refused_and_state_kept(name, value):
    state = SessionState()
    before = getattr(state, name)
    with pytest.raises(TraitError, match=name.split("_")[0]):
        setattr(state, name, value)
    assert getattr(state, name) == before


def test_valid_values_are_kept():
    state = SessionState()
    state.expansion = 3.3
    state.n_copies = 0
    state.method = "caf"
    state.limb_groups = {"kick": "right_leg"}
    assert (state.expansion, state.n_copies, state.method) == (3.3, 0, "caf")


def test_add_recording_extends_vocabulary_and_notifies():
    state = SessionState()
    seen = []
    state.observe(lambda change: seen.append(sorted(change["new"])), "vocabulary")
    first, second = _recording("circle"), _recording("circle")
    state.add_recording(first)
    state.add_recording(second)
    state.add_recording(_recording(None))
    assert state.vocabulary["circle"] == [first, second]
    assert len(state.recordings) == 3
    assert state.limb_groups == {"circle": "right_arm"}
    assert seen == [["circle"], ["circle"]]  # an unlabelled recording is not vocabulary


def test_add_recording_keeps_an_edited_group():
    state = SessionState(limb_groups={"kick": "right_leg"})
    state.add_recording(_recording("kick"))
    assert state.limb_groups["kick"] == "right_leg"
