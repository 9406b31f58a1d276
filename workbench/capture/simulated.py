"""A simulated Wii Remote: hand trajectories turned into what the remote reports.

For people without a remote, and for tests and sample data. A gesture is a hand
trajectory p(t) (metres) and an orientation R(t) of the remote; the
accelerometer measures the specific force in its own rotating frame,

    f(t) = R(t)^T (p''(t) + g_up) / g,     g_up = (0, 0, 9.80665) m/s^2,

so a remote at rest lying flat reads +1 g on z. Then sensor noise is added, the
value is quantised to the 10-bit counts of a calibration (by default the real
EEPROM dump of the notes) and decoded back to g exactly as the driver decodes a
report. Samples come at 100 Hz; B is held over the gesture, with the remote at
rest for a while before the press and after the release.

The trajectories are a few closed-form curves (minimum-jerk point-to-point
moves, sideways swings on an arc about the elbow with the remote turning along,
two-stroke L shapes, a circle, a windowed oscillation). Their durations and sizes were set
against real recordings (see ``_GESTURES``).

Frames
------
World: x to the user's right, y forward (away from the user), z up.
Remote, held pointing forward with its buttons up: x right, y along the remote
towards its tip, z out of the button face (right-handed). ``tilt_deg`` rolls the
remote about its own y axis (a hand turned clockwise is positive).

Glossary (shapes)
-----------------
n          number of samples
positions  (n, 3) hand position in metres, world frame
rotations  (n, 3, 3) remote -> world rotation matrices
raw        (n, 3) int64 10-bit counts
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from workbench.capture.protocol import Calibration, REAL_CALIBRATION_BLOCK, decode_calibration
from workbench.capture.recording import BUTTON_B, Recording

STANDARD_GRAVITY = 9.80665  # m/s^2
SIMULATED_DEVICE = "simulated Nintendo RVL-CNT-01"
DEFAULT_NOISE_G = 0.01      # sensor noise + hand tremor, standard deviation per axis, in g
REST_BEFORE_S = 0.4         # remote at rest before the press
REST_AFTER_S = 0.3          # and after the release
# The hand starts moving a little after the press and stops a little before the release.
PRESS_LEAD_S = 0.2
# Sideways swipes swing the forearm about the elbow: the hand follows an arc of
# this radius and the remote turns with it (its y axis stays along the forearm).
ARC_RADIUS_M = 0.6

# name -> (base duration in s, size in m, description). Durations and sizes give
# accelerations like those of people recorded with a real Wii Remote (the UCR
# GestureWiimote data: swipes of 3-4 g peak to peak on their axis, circles
# about 2.5 g, shakes saturating at 5-6 g); tests/capture compare the two.
_GESTURES = {
    "swipe_left": (0.42, 0.45, "the hand swings 45 cm to the left"),
    "swipe_right": (0.42, 0.45, "the hand swings 45 cm to the right"),
    "swipe_up": (0.38, 0.40, "the hand moves 40 cm up"),
    "swipe_down": (0.38, 0.40, "the hand moves 40 cm down"),
    "circle": (1.40, 0.20, "a clockwise circle of 20 cm radius in front of the user"),
    "shake": (0.90, 0.06, "three left-right shakes of 6 cm amplitude"),
    "push": (0.42, 0.35, "the hand pushes 35 cm forward"),
    "pull": (0.42, 0.35, "the hand pulls 35 cm back"),
    "down_then_left": (0.75, 0.30, "an L: 30 cm down, then 30 cm to the left"),
    "down_then_right": (0.75, 0.30, "an L: 30 cm down, then 30 cm to the right"),
}
GESTURES = tuple(_GESTURES)

_DIRECTIONS = {
    "swipe_left": (-1, 0, 0), "swipe_right": (1, 0, 0), "swipe_up": (0, 0, 1),
    "swipe_down": (0, 0, -1), "push": (0, 1, 0), "pull": (0, -1, 0),
}
# Two strokes one after the other, the second starting before the first ends.
_CORNERS = {"down_then_left": ((0, 0, -1), (-1, 0, 0)), "down_then_right": ((0, 0, -1), (1, 0, 0))}
_CORNER_OVERLAP = 0.1


def describe(name: str) -> str:
    return _GESTURES[_check(name)][2]


def _check(name: str) -> str:
    if name not in _GESTURES:
        raise ValueError(f"unknown gesture {name!r}; known: {', '.join(GESTURES)}")
    return name


def minimum_jerk(u):
    """s(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1]: zero velocity and acceleration at both ends."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 3 * (10 - 15 * u + 6 * u ** 2)


def rotation_x(angle):
    """(n,) radians -> (n, 3, 3) rotations about x."""
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1),
                     np.stack([z, s, c], -1)], -2)


def rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


def rotation_y(angle):
    c, s = np.cos(angle), np.sin(angle)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1),
                     np.stack([-s, z, c], -1)], -2)


@dataclass(frozen=True)
class Trajectory:
    """A hand trajectory sampled at ``rate``: positions (n, 3) m, rotations (n, 3, 3),
    and the sample window [press, release) during which B is held."""

    positions: np.ndarray
    rotations: np.ndarray
    press: int
    release: int
    rate: float
    metadata: dict = field(default_factory=dict)


def gesture_trajectory(name: str, *, seed: int = 0, speed: float = 1.0, size: float = 1.0,
                       tilt_deg: float = 0.0, rate: float = 100.0,
                       variation: float = 1.0, performance: "Performance | None" = None
                       ) -> Trajectory:
    """The hand trajectory of one performance of gesture ``name``.

    ``speed`` divides the duration, ``size`` scales the movement, ``tilt_deg``
    rolls the remote. ``seed`` draws the person-to-person variation (about 8 % in
    duration and size, a small wrist rotation, a slightly curved path, where the
    press falls); ``variation=0`` turns it off.

    ``performance`` (from :meth:`PersonModel.performance`) replaces those
    draws by one person's performance: its tempo and its uneven course within
    the gesture, size, tilt, rests, press and release times, tremor and the
    person's own style (path bow, wrist turn); ``speed``, ``size`` and
    ``tilt_deg`` then multiply or add to it.
    """
    _check(name)
    if speed <= 0 or size <= 0 or rate <= 0:
        raise ValueError("speed, size and rate must be positive")
    rng = np.random.default_rng(seed)

    def normal():   # a person varies, within reason: a normal draw kept within 2 sigma
        return float(np.clip(rng.standard_normal(), -2.0, 2.0))

    base_duration, base_size, _ = _GESTURES[name]
    warp = ()
    if performance is None:
        duration = base_duration / speed * math.exp(variation * 0.08 * normal())
        extent = base_size * size * math.exp(variation * 0.08 * normal())
        lead = lag = PRESS_LEAD_S * (1 + variation * 0.3 * rng.uniform(-1, 1))
        rest_before = REST_BEFORE_S + variation * 0.05 * rng.uniform(-1, 1)
        rest_after = REST_AFTER_S + variation * 0.05 * rng.uniform(-1, 1)
        curve = variation * 0.06 * normal()      # sideways bow of a straight move
        wrist = variation * math.radians(3.0) * normal()   # wrist pitch during a move
    else:
        duration = base_duration / (speed * performance.speed)
        # A faster performance is also a shorter one (people keep their peak
        # hand speed roughly constant): without it the accelerations of one
        # person would spread more than those of the ten UCR people.
        extent = base_size * size * performance.size / performance.speed ** TEMPO_SHORTENS
        tilt_deg = tilt_deg + performance.tilt_deg
        lead, lag = performance.press_lead_s, performance.release_lag_s
        rest_before, rest_after = performance.rest_before_s, performance.rest_after_s
        curve, wrist = performance.curve, math.radians(performance.wrist_deg)
        warp = performance.warp

    n_move = max(int(round(duration * rate)), 2)
    # The rest before the press, then the lead from the press to the motion
    # (negative: the press comes after the hand started moving).
    n_before = int(round((rest_before + max(lead, 0.0)) * rate))
    n_after = int(round((rest_after + max(lag, 0.0)) * rate))
    n = n_before + n_move + n_after
    u = (np.arange(n) - n_before) / (n_move - 1)   # 0 at motion start, 1 at its end
    if warp:
        u = uneven_tempo(u, warp)
    s = minimum_jerk(u)
    bump = np.sin(np.pi * s)                        # 0 at both ends, 1 mid-way
    positions = np.zeros((n, 3))
    pitch = wrist * bump
    roll = np.zeros(n)
    yaw = np.zeros(n)
    if name in ("swipe_left", "swipe_right"):
        sign = 1.0 if name == "swipe_right" else -1.0
        half = math.asin(min(extent / (2 * ARC_RADIUS_M), 0.99))
        angle = (2 * s - 1) * half
        positions[:, 0] = sign * ARC_RADIUS_M * (np.sin(angle) + math.sin(half))
        positions[:, 1] = ARC_RADIUS_M * (np.cos(angle) - math.cos(half))
        positions[:, 2] = extent * curve * bump
        yaw = -sign * angle
    elif name in _DIRECTIONS:
        direction = np.asarray(_DIRECTIONS[name], dtype=np.float64)
        # A perpendicular in which the straight move bows a little (hands move in arcs).
        side = np.cross(direction, (0.0, 1.0, 0.0) if abs(direction[1]) < 0.5 else (0, 0, 1.0))
        side /= np.linalg.norm(side)
        positions = extent * (s[:, None] * direction + curve * bump[:, None] * side)
    elif name in _CORNERS:
        first, second = (np.asarray(d, dtype=np.float64) for d in _CORNERS[name])
        part = (1 + _CORNER_OVERLAP) / 2
        s1, s2 = minimum_jerk(u / part), minimum_jerk((u - (1 - part)) / part)
        positions = extent * (s1[:, None] * first + s2[:, None] * second)
        pitch = wrist * np.sin(np.pi * minimum_jerk(u))
    elif name == "circle":
        phase = 2 * np.pi * s
        positions[:, 0] = extent * np.sin(phase)
        positions[:, 2] = extent * (np.cos(phase) - 1.0)
        roll = variation * math.radians(4.0) * np.sin(phase)
    elif name == "shake":
        window = np.sin(np.pi * np.clip(u, 0, 1)) ** 2
        cycles = 3.0
        positions[:, 0] = extent * window * np.sin(2 * np.pi * cycles * np.clip(u, 0, 1))
        roll = variation * math.radians(6.0) * window * np.sin(2 * np.pi * cycles * u)
        pitch = np.zeros(n)
    rotations = rotation_z(yaw) @ rotation_y(roll + math.radians(tilt_deg)) @ rotation_x(pitch)
    press = n_before - int(round(lead * rate))
    release = n_before + n_move + int(round(lag * rate))
    metadata = {"gesture": name, "seed": int(seed), "speed": float(speed), "size": float(size),
                "tilt_deg": float(tilt_deg), "duration_s": round(duration, 6),
                "extent_m": round(extent, 6)}
    if performance is not None:
        positions = positions + tremor(n, rate, performance.tremor_g, performance.tremor_seed)
        metadata["performance"] = performance.to_json()
    return Trajectory(positions, rotations, press, release, float(rate), metadata)


def specific_force(positions, rotations, rate: float) -> np.ndarray:
    """What an ideal accelerometer reads, in g, shape (n, 3).

    The hand acceleration is the second difference of ``positions`` (n, 3)
    metres sampled at ``rate`` (edges repeated, so a trajectory at rest at both
    ends reads gravity only there); ``rotations`` (n, 3, 3) map the remote's
    frame to the world.
    """
    positions = np.asarray(positions, dtype=np.float64)
    padded = np.concatenate([positions[:1], positions, positions[-1:]])
    accel = (padded[2:] - 2 * padded[1:-1] + padded[:-2]) * rate ** 2
    accel[:, 2] += STANDARD_GRAVITY
    return np.einsum("nji,nj->ni", np.asarray(rotations), accel) / STANDARD_GRAVITY


@dataclass(frozen=True)
class SimulatedStream:
    """What the simulated remote sends: raw (n, 3) counts and buttons (n,) at ``rate``."""

    raw: np.ndarray
    buttons: np.ndarray
    calibration: Calibration
    rate: float
    metadata: dict


def simulate_stream(name: str, *, seed: int = 0, speed: float = 1.0, size: float = 1.0,
                    tilt_deg: float = 0.0, rate: float = 100.0, noise_g: float = DEFAULT_NOISE_G,
                    calibration: Calibration | None = None, variation: float = 1.0,
                    performance: "Performance | None" = None) -> SimulatedStream:
    """The report stream of one performance of ``name`` (see gesture_trajectory)."""
    trajectory = gesture_trajectory(name, seed=seed, speed=speed, size=size, tilt_deg=tilt_deg,
                                    rate=rate, variation=variation, performance=performance)
    return stream_from_trajectory(trajectory, seed=seed, noise_g=noise_g, calibration=calibration)


def stream_from_trajectory(trajectory: Trajectory, *, seed: int = 0,
                           noise_g: float = DEFAULT_NOISE_G,
                           calibration: Calibration | None = None) -> SimulatedStream:
    calibration = calibration or decode_calibration(REAL_CALIBRATION_BLOCK)
    force = specific_force(trajectory.positions, trajectory.rotations, trajectory.rate)
    # The noise generator is separate from the trajectory's so that noise_g=0
    # changes nothing else.
    noise = np.random.default_rng([int(seed), 7]).standard_normal(force.shape) * noise_g
    raw = calibration.g_to_counts(force + noise)
    buttons = np.zeros(raw.shape[0], dtype=np.int64)
    buttons[trajectory.press:trajectory.release] = BUTTON_B
    metadata = dict(trajectory.metadata, noise_g=float(noise_g))
    return SimulatedStream(raw, buttons, calibration, trajectory.rate, metadata)


def stream_to_recording(stream: SimulatedStream, label: str | None) -> Recording:
    n = stream.raw.shape[0]
    return Recording(t=np.arange(n) / stream.rate, accel=stream.calibration.counts_to_g(stream.raw),
                     buttons=stream.buttons, label=label, source="simulated",
                     device=SIMULATED_DEVICE, calibration=stream.calibration.to_json(),
                     rate=stream.rate, metadata=dict(stream.metadata))


def simulate_gesture(name: str, *, seed: int = 0, speed: float = 1.0, size: float = 1.0,
                     tilt_deg: float = 0.0, rate: float = 100.0,
                     noise_g: float = DEFAULT_NOISE_G, variation: float = 1.0,
                     performance: "Performance | None" = None) -> Recording:
    """One simulated performance of gesture ``name`` as a Recording.

    label = name, source "simulated", B held over the gesture, the remote at rest
    before the press and after the release, acceleration in g decoded from
    10-bit counts with the calibration of the notes' real EEPROM dump.
    """
    stream = simulate_stream(name, seed=seed, speed=speed, size=size, tilt_deg=tilt_deg,
                             rate=rate, noise_g=noise_g, variation=variation,
                             performance=performance)
    return stream_to_recording(stream, name)


# --------------------------------------------------------------------------
# One person repeating gestures across sessions and days
#
# Recognition from one sample has to hold for the same person on another day,
# so the simulated remote has a model of how one person varies. Every factor
# has a part that holds for a whole session (a day: the person is tired, sits
# differently, holds the remote at another angle) and a part that changes from
# one repetition to the next; the totals stay within the ranges below.
#
# ======================  ==========================================  ==============
# factor                  how it is drawn                             total range
# ======================  ==========================================  ==============
# tempo                   session log-uniform x repetition log-normal  0.6 - 1.6 x
# uneven tempo            2 sine terms of the time warp (uneven_tempo)  local 0.65-1.35
# size                    session x repetition, uniform                +-30 %
#                         (x tempo ** -1: faster is shorter, see
#                         TEMPO_SHORTENS)
# tilt (roll of remote)   session + repetition, uniform                +-20 degrees
# tremor                  8-12 Hz, person's level x repetition          0.01-0.04 g
# rest before / after     uniform per repetition                      0.2-0.8 s
# B press                 lead before the motion, uniform              -0.05 - 0.35 s
# B release               lag after the motion, uniform                -0.05 - 0.35 s
# style                   path bow and wrist turn: the person's own,   (fixed per
#                         per gesture, with a small repetition jitter   person)
# ======================  ==========================================  ==============
#
# Real data bounds it: the UCR Wii Remote recordings mix ten people, so their
# within-gesture spread of duration and size is larger than one person's
# (tests/capture compare the two).

TEMPO_RANGE = (0.6, 1.6)
SIZE_SPREAD = 0.3
TILT_RANGE_DEG = 20.0
TREMOR_HZ = (8.0, 12.0)
REST_RANGE_S = (0.2, 0.8)
PRESS_RANGE_S = (-0.05, 0.35)
UNEVEN_TEMPO = 0.35   # the warp's local rate stays within 1 -+ this
# The movement's extent scales with tempo ** -TEMPO_SHORTENS on top of the size
# factor, so its accelerations grow about as the tempo, not as its square.
TEMPO_SHORTENS = 1.0


def uneven_tempo(u, coefficients) -> np.ndarray:
    """A monotone warp of normalised motion time ``u`` (any shape; values in
    [0, 1] stay in [0, 1], the ends fixed):

        w(u) = u + sum_k a_k sin(k pi u) / (k pi),   w'(u) = 1 + sum_k a_k cos(k pi u),

    so the local tempo is within ``1 -+ sum |a_k|`` (kept below 1: monotone).
    Values outside [0, 1] (the rests) are left as they are.
    """
    u = np.asarray(u, dtype=np.float64)
    coefficients = np.asarray(coefficients, dtype=np.float64)
    if np.abs(coefficients).sum() >= 1.0:
        raise ValueError(f"uneven tempo coefficients must sum to less than 1 in absolute value, "
                         f"got {coefficients.tolist()}")
    inside = np.clip(u, 0.0, 1.0)
    k = np.arange(1, coefficients.size + 1)
    warped = inside + (coefficients * np.sin(np.pi * k * inside[..., None]) / (np.pi * k)).sum(-1)
    return np.where((u >= 0.0) & (u <= 1.0), warped, u)


def tremor(n: int, rate: float, level_g: float, seed) -> np.ndarray:
    """Physiological tremor as a hand displacement (n, 3) in metres: three
    sinusoids per axis between 8 and 12 Hz with random phases and amplitudes
    whose acceleration has a standard deviation of about ``level_g`` per axis."""
    if level_g <= 0:
        return np.zeros((n, 3))
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    frequencies = rng.uniform(*TREMOR_HZ, size=(3, 3))          # (axis, component)
    phases = rng.uniform(0, 2 * np.pi, size=(3, 3))
    weights = rng.uniform(0.5, 1.0, size=(3, 3))
    weights /= np.sqrt((weights ** 2).sum(axis=1, keepdims=True) / 2.0)  # sum of sines: std 1
    omega = 2 * np.pi * frequencies
    # a displacement A sin(w t) has an acceleration of amplitude A w^2
    amplitude = level_g * STANDARD_GRAVITY * weights / omega ** 2
    return np.einsum("ac,tac->ta", amplitude, np.sin(omega * t[:, None, None] + phases))


@dataclass(frozen=True)
class Performance:
    """Everything that makes one performance of a gesture differ from another
    of the same person (see the table above); made by :meth:`PersonModel.performance`."""

    speed: float
    size: float
    tilt_deg: float
    warp: tuple
    press_lead_s: float
    release_lag_s: float
    rest_before_s: float
    rest_after_s: float
    tremor_g: float
    tremor_seed: int
    curve: float
    wrist_deg: float

    def to_json(self) -> dict:
        return {name: (list(value) if isinstance(value, tuple) else value)
                for name, value in self.__dict__.items()}


def _log_uniform(rng, low, high):
    return float(math.exp(rng.uniform(math.log(low), math.log(high))))


@dataclass(frozen=True)
class PersonModel:
    """One simulated person: ``person`` seeds their habits (usual tempo, size,
    tilt, tremor level, the bow and wrist turn of each gesture); sessions and
    repetitions vary around them within the ranges of the table above."""

    person: int = 0

    def habits(self) -> dict:
        rng = np.random.default_rng([int(self.person), 1])
        return {"tempo": _log_uniform(rng, 0.8, 1.25), "size": float(rng.uniform(0.85, 1.15)),
                "tilt_deg": float(rng.uniform(-8, 8)), "tremor_g": float(rng.uniform(0.01, 0.03))}

    def performance(self, gesture: str, session: int, repetition: int) -> Performance:
        _check(gesture)
        habits = self.habits()
        gesture_index = GESTURES.index(gesture)
        day = np.random.default_rng([int(self.person), 2, int(session)])
        style = np.random.default_rng([int(self.person), 3, gesture_index])
        rep = np.random.default_rng([int(self.person), 4, int(session), gesture_index,
                                     int(repetition)])
        speed = habits["tempo"] * _log_uniform(day, 0.8, 1.25) * math.exp(0.08 * rep.standard_normal())
        size = habits["size"] * day.uniform(0.88, 1.12) * rep.uniform(0.92, 1.08)
        tilt = habits["tilt_deg"] + day.uniform(-9, 9) + rep.uniform(-3, 3)
        warp = rep.uniform(-1, 1, size=2)
        warp = warp / max(np.abs(warp).sum(), 1e-9) * rep.uniform(0.0, UNEVEN_TEMPO)
        low, high = PRESS_RANGE_S
        return Performance(
            speed=float(np.clip(speed, *TEMPO_RANGE)),
            size=float(np.clip(size, 1 - SIZE_SPREAD, 1 + SIZE_SPREAD)),
            tilt_deg=float(np.clip(tilt, -TILT_RANGE_DEG, TILT_RANGE_DEG)),
            warp=tuple(float(a) for a in warp),
            press_lead_s=float(rep.uniform(low, high)), release_lag_s=float(rep.uniform(low, high)),
            rest_before_s=float(rep.uniform(*REST_RANGE_S)),
            rest_after_s=float(rep.uniform(*REST_RANGE_S)),
            tremor_g=float(habits["tremor_g"] * rep.uniform(0.7, 1.3)),
            tremor_seed=int(rep.integers(2 ** 31)),
            curve=float(0.06 * np.clip(style.standard_normal(), -2, 2) + 0.01 * rep.standard_normal()),
            wrist_deg=float(3.0 * np.clip(style.standard_normal(), -2, 2) + 0.5 * rep.standard_normal()))

    def record(self, gesture: str, session: int, repetition: int, *, noise_g: float = 0.005,
               rate: float = 100.0) -> Recording:
        """The Recording of one performance (the sensor noise on top of the tremor)."""
        seed = int(np.random.default_rng([int(self.person), 5, int(session),
                                          GESTURES.index(_check(gesture)),
                                          int(repetition)]).integers(2 ** 31))
        recording = simulate_gesture(gesture, seed=seed, rate=rate, noise_g=noise_g,
                                     performance=self.performance(gesture, session, repetition))
        metadata = dict(recording.metadata, person=int(self.person), session=int(session),
                        repetition=int(repetition))
        return Recording(t=recording.t, accel=recording.accel, buttons=recording.buttons,
                         label=gesture, source=recording.source, device=recording.device,
                         calibration=recording.calibration, rate=recording.rate,
                         metadata=metadata)


def person_sessions(person: int, gestures=GESTURES, sessions: int = 7,
                    repetitions: int = 10) -> dict:
    """``{gesture: [(session, repetition, Recording), ...]}`` of one simulated person,
    in the order they were performed (session by session)."""
    model = PersonModel(person)
    return {gesture: [(session, repetition, model.record(gesture, session, repetition))
                      for session in range(1, sessions + 1)
                      for repetition in range(1, repetitions + 1)]
            for gesture in gestures}
