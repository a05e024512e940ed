"""usvs: 2-D ultrasound probe visual servoing with image moments, from Python.

After Mebarki, Krupa, Chaumette, "2-D Ultrasound Probe Complete Guidance by Visual Servoing
Using Image Moments", IEEE T-RO 26(2), 2010. Units are SI; a pose is six numbers
(tx ty tz rx ry rz: metres and the rotation vector theta*u in radians) of the probe frame in the
object frame, or a 4x4 matrix; a twist is the probe's body twist (vx vy vz wx wy wz) in the probe
frame, m/s and rad/s. Features are ordered (xg, yg, alpha, sqrt_a, phi1, phi2), FEATURE_NAMES; a
scene with servo.orientation "eccentricity_vector" (the anatomy scene) holds ecc_cos and ecc_sin
in alpha's and phi1's places (Scene.feature_names).

    import usvs
    mesh = usvs.load_mesh("meshes/kidney.stl")
    cut = usvs.slice(mesh, [0, 0, 0, 0, 0, 0])       # area, moments, features, L (6x6), contours
    image = usvs.bmode_image(mesh, [0, -0.05, 0, 0, 0, 0])  # uint8 (400, 267), as usvs slice --bmode
    scene = usvs.load_scene("asymmetric", overrides={"servo.gain": 0.5})
    result = usvs.run_episode(scene, seed=1)         # summary keys + result["trace"] columns
    rows = usvs.bench("paper", trials=2, jobs=2)     # one dict per trial
    env = usvs.Env("asymmetric", overrides={"arm.mode": "kinematic"})
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.expert_action())
    envs = usvs.VecEnv("asymmetric", num_envs=64, threads=2, overrides={"arm.mode": "kinematic"})
    obs, infos = envs.reset(seed=0)                  # obs: (64, 12)
    obs, rewards, terminated, truncated, infos = envs.step(envs.expert_actions())

Bad input raises usvs.InputError (a ValueError) or FileNotFoundError whose message names the
file, the field, the value and what was expected; the exception has those four as attributes.
"""

import json as _json
import os as _os
import tempfile as _tempfile

import numpy as _np

from ._usvs import (  # noqa: F401
    InputError,
    Mesh,
    Scene,
    __version__,
    feature_names,
    load_mesh,
    mesh_from_arrays,
    scene_names,
    shape,
    shape_names,
    slice,
)
from . import _usvs

FEATURE_NAMES = tuple(feature_names())

__all__ = [
    "Box", "Dict", "Env", "FEATURE_NAMES", "VecEnv", "InputError", "Mesh", "Scene", "bench", "bmode_image", "load_mesh",
    "load_scene", "mesh_from_arrays", "run_episode", "scene_names", "shape", "shape_names", "slice",
]


def _override_list(overrides):
    """{"servo.gain": 0.5} or ["servo.gain=0.5"] -> ["servo.gain=0.5"] (values as JSON, as --set)."""
    if overrides is None:
        return []
    if isinstance(overrides, dict):
        out = []
        for key, value in overrides.items():
            if isinstance(value, str):
                text = value
            else:
                if isinstance(value, _np.ndarray):
                    value = value.tolist()
                text = _json.dumps(value)
            out.append(f"{key}={text}")
        return out
    if isinstance(overrides, str):
        return [overrides]
    return [str(o) for o in overrides]


def bmode_image(mesh, pose, seed=0, frame=0, bmode=None):
    """The simulated B-mode image of `mesh` at probe pose `pose`, as `usvs slice --bmode` writes it:
    uint8 grey levels (rows, cols) of the default probe (80 x 120 mm at 0.3 mm), row 0 at the
    transducer. seed: the scatterer field fixed in the object; frame: the electronic noise's draw.
    bmode: a dict of a scene's sensing.bmode fields (sim/imaging/bmode.h; the defaults are the
    gelatin object in water), e.g. {"array": "convex"} or {"compound_angles": 5}."""
    try:
        text = _json.dumps(bmode or {}, allow_nan=False, default=lambda x: x.item() if hasattr(x, "item") else str(x))
    except ValueError as e:
        raise ValueError(f"bmode_image: bmode = {bmode!r}: expected finite numbers ({e})") from None
    return _usvs._bmode_image(mesh, pose, int(seed), int(frame), text)


def load_scene(name_or_path, overrides=None):
    """A bundled scene by name (usvs.scene_names()) or a scene file, with --set style overrides.

    overrides: a dict {dotted.key: value} (values are written as JSON: numbers, lists, booleans;
    a str is taken as written) or a list of "key=value" strings.
    """
    if isinstance(name_or_path, Scene):
        if overrides:
            raise ValueError("load_scene: overrides apply to a scene name or file, not to a loaded Scene")
        return name_or_path
    return _usvs._load_scene(_os.fspath(name_or_path), _override_list(overrides))


def run_episode(scene, seed=0, trace=True, overrides=None):
    """Runs one episode of the scene's protocol (as `usvs run`).

    Returns the summary dict of summary.json (converged, outcome, status, reason, iterations,
    position_error_mm, ..., scene) with result["trace"] a dict of numpy columns, one row per
    iteration: iteration, phase, time, s, s_desired, error, v_command, v_achieved, pose (N x 6),
    joints (N x dof), position_error_mm, rotation_error_deg, min_singular_value, condition_number,
    normal_error_median_deg, normal_error_p95_deg.
    """
    scene = load_scene(scene, overrides) if not isinstance(scene, Scene) or overrides else scene
    return _usvs._run_episode(scene, int(seed), bool(trace))


def bench(suite, trials=None, jobs=1, out=None):
    """Runs a benchmark suite (bench/suites/NAME.json or a file) as `usvs bench` does.

    trials: per configuration (None: the suite's); jobs: worker threads; out: the run directory
    (results.csv, summary.json, suite.json; overwritten), a temporary one when None.
    Returns the rows of results.csv as dicts, in job order.
    """
    trials = 0 if trials is None else int(trials)
    if trials < 0:
        raise ValueError(f"bench: trials = {trials}: expected a count >= 1 (or None for the suite's)")
    if int(jobs) < 1:
        raise ValueError(f"bench: jobs = {jobs}: expected a thread count >= 1")
    if out is not None:
        return _usvs._bench(_os.fspath(suite), trials, int(jobs), _os.fspath(out))
    with _tempfile.TemporaryDirectory(prefix="usvs-bench-") as directory:
        return _usvs._bench(_os.fspath(suite), trials, int(jobs), directory)


class Box:
    """A Gymnasium-style box space: shape, dtype, low, high (no gymnasium needed)."""

    def __init__(self, low, high, shape, dtype):
        self.shape = tuple(shape)
        self.dtype = _np.dtype(dtype)
        self.low = _np.broadcast_to(_np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = _np.broadcast_to(_np.asarray(high, dtype=self.dtype), self.shape).copy()

    def contains(self, x):
        x = _np.asarray(x)
        return x.shape == self.shape and bool(_np.all(x >= self.low)) and bool(_np.all(x <= self.high))

    def sample(self, rng=None):
        """Uniform in the bounds (finite bounds only)."""
        rng = _np.random.default_rng() if rng is None else rng
        if _np.issubdtype(self.dtype, _np.integer):
            return rng.integers(self.low, self.high, endpoint=True, size=self.shape).astype(self.dtype)
        return rng.uniform(self.low, self.high, size=self.shape).astype(self.dtype)

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Dict:
    """A Gymnasium-style dict space of named sub-spaces."""

    def __init__(self, spaces):
        self.spaces = dict(spaces)

    def __getitem__(self, key):
        return self.spaces[key]

    def contains(self, x):
        return isinstance(x, dict) and x.keys() == self.spaces.keys() and all(
            s.contains(x[k]) for k, s in self.spaces.items())

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"


class Env(_usvs._Env):
    """The Gymnasium interface to a scene (no gymnasium package needed).

    reset(seed=None, options=None) -> (obs, info); step(action) -> (obs, reward, terminated,
    truncated, info). One episode is the scene's protocol: reset() captures s* at the target and
    reaches the start (teleport, or the move-away that trains the model-free estimator); each
    step applies the action for one servo period (1 / servo_rate_hz of simulated time) and images.

    Observation: float64 array of 12: the features s (6, in the scene's Scene.feature_names order;
    0 where undefined) then the error s - s* (6; alpha modulo pi; 0 for the features that do not drive
    the scene). With image="binary": a dict {"features": that array, "image": uint8 (rows, cols),
    255 inside the section, row 0 at the transducer, pixel size scene probe.pixel_size}. With
    image="bmode" (a scene with sensing.source "bmode", e.g. soft-tissue-bmode): the same dict
    with the B-mode image the polar snake read (uint8 grey levels, the same grid).
    Action: the probe body twist (m/s, rad/s) within +-max_translation_speed, +-max_rotation_speed,
    clipped to those bounds; with normalized_action=True a vector in [-1, 1]^6 scaled by them.
    Reward: -|e_n|_2, with e_n the error normalised as the scene's convergence test (xg, yg,
    sqrt_a over sqrt(a*); alpha in rad; phi1, phi2 over max(|phi*|, 1)), plus success_bonus when
    the features converged (the scene's stop test) and minus failure_penalty when the episode
    failed (target lost, out of view, split section, undefined feature, diverged, joint limit...).
    terminated: converged or failed; truncated: max_steps steps (default the scene's
    stop.max_iterations - 1). info: step, time, settled_error, converged, status, reason, and
    in a B-mode scene snake: {status, energy, iterations, lost_rays, frame} of the last image's
    snake (after a failure, the last image sensed: the observation keeps the image before it).
    expert_action() is the paper's law (eq. 55-56) at the current image; interaction_matrix, the
    measured L; probe_pose, target_pose, position_error_mm, rotation_error_deg, the truth.
    episode_summary(), once the episode ended, is the dict usvs run writes to summary.json
    (outcome, status, pose errors, observability), so an agent is scored as the laws are.
    The C++ step runs with the GIL released; the episode is seeded (reset(seed=...)).
    """

    metadata = {"render_modes": []}

    def __init__(self, scene, overrides=None, image=None, normalized_action=False,
                 max_translation_speed=0.1, max_rotation_speed=1.0, success_bonus=10.0,
                 failure_penalty=10.0, max_steps=None, seed=0):
        scene = load_scene(scene, overrides)
        _check_speeds("Env", max_translation_speed, max_rotation_speed, max_steps, image)
        super().__init__(scene, image or "none", bool(normalized_action), float(max_translation_speed),
                         float(max_rotation_speed), float(success_bonus), float(failure_penalty),
                         -1 if max_steps is None else int(max_steps), int(seed))
        bound = 1.0 if normalized_action else self.scale
        self.action_space = Box(-bound, bound, (6,), _np.float64)
        features = Box(-_np.inf, _np.inf, (12,), _np.float64)
        if image is not None:
            self.observation_space = Dict({"features": features, "image": Box(0, 255, self.image_shape, _np.uint8)})
        else:
            self.observation_space = features
        self.reward_range = (-_np.inf, float(success_bonus))

    def reset(self, seed=None, options=None):
        """Starts an episode; options={"start_offset": [tx, ty, tz, rx, ry, rz]} teleports to
        target * exp(offset) instead of the scene's start. The first reset without a seed uses
        the constructor's; later ones continue a seeded sequence (splitmix64)."""
        options = options or {}
        unknown = set(options) - {"start_offset"}
        if unknown:
            raise ValueError(f"Env.reset: options {sorted(unknown)}: expected only 'start_offset'")
        return self._reset(None if seed is None else int(seed), options.get("start_offset"))

    def close(self):
        pass


def _check_speeds(owner, max_translation_speed, max_rotation_speed, max_steps, image):
    if image not in (None, "binary", "bmode"):
        raise ValueError(f"{owner}: image = {image!r}: expected None, 'binary' or 'bmode'")
    for name, value in (("max_translation_speed", max_translation_speed),
                        ("max_rotation_speed", max_rotation_speed)):
        if not (_np.isfinite(value) and value > 0):
            raise ValueError(f"{owner}: {name} = {value}: expected a finite speed > 0")
    if max_steps is not None and int(max_steps) < 1:
        raise ValueError(f"{owner}: max_steps = {max_steps}: expected a step count >= 1 (or None)")


class VecEnv(_usvs._VecEnv):
    """num_envs episodes of one scene stepped together in C++ worker threads (numpy in and out).

    The envs share the scene's world (one mesh, face tree and arm model); each has its own
    episodes, seeded as usvs.Env's: env i starts from seed seed + i (or seeds[i]) and continues
    its sequence with splitmix64. Results do not depend on `threads`.

    reset(seed=None, seeds=None) -> (obs, infos); step(actions) -> (obs, rewards, terminated,
    truncated, infos), actions of shape (num_envs, 6) in the units of usvs.Env's action. obs:
    float64 (num_envs, 12), each row as usvs.Env's observation; with image="binary" or "bmode" a
    dict {"features": that array, "image": uint8 (num_envs, rows, cols)}. rewards, terminated,
    truncated: arrays of num_envs. infos: arrays of step, episode_seed, converged, settled_error,
    and the list of statuses (None while running).
    Autoreset is Gymnasium 1.x's next-step mode: the step that ends an env's episode returns its
    last observation with terminated or truncated; that env's next step ignores its action,
    starts its next episode and returns the first observation with reward 0 and both flags
    false. An episode that ends before its first servo image is skipped for the next seed.
    expert_actions() is every env's scene law (eq. 55-56) at its current image.
    """

    metadata = {"render_modes": [], "autoreset_mode": "NextStep"}

    def __init__(self, scene, num_envs, overrides=None, threads=None, image=None, normalized_action=False,
                 max_translation_speed=0.1, max_rotation_speed=1.0, success_bonus=10.0,
                 failure_penalty=10.0, max_steps=None, seed=0):
        if int(num_envs) < 1:
            raise ValueError(f"VecEnv: num_envs = {num_envs}: expected >= 1")
        _check_speeds("VecEnv", max_translation_speed, max_rotation_speed, max_steps, image)
        threads = (_os.cpu_count() or 1) if threads is None else int(threads)
        if threads < 1:
            raise ValueError(f"VecEnv: threads = {threads}: expected >= 1")
        scene = load_scene(scene, overrides)
        super().__init__(scene, int(num_envs), threads, image or "none", bool(normalized_action),
                         float(max_translation_speed), float(max_rotation_speed), float(success_bonus),
                         float(failure_penalty), -1 if max_steps is None else int(max_steps))
        self._seed = int(seed)
        scale = _np.array([max_translation_speed] * 3 + [max_rotation_speed] * 3, dtype=_np.float64)
        bound = _np.ones(6) if normalized_action else scale
        self.single_action_space = Box(-bound, bound, (6,), _np.float64)
        self.action_space = Box(_np.tile(-bound, (self.num_envs, 1)), _np.tile(bound, (self.num_envs, 1)),
                                (self.num_envs, 6), _np.float64)
        features = Box(-_np.inf, _np.inf, (12,), _np.float64)
        if image is not None:
            self.single_observation_space = Dict(
                {"features": features, "image": Box(0, 255, self.image_shape, _np.uint8)})
        else:
            self.single_observation_space = features

    def reset(self, seed=None, seeds=None, options=None):
        """Starts every env: env i from seeds[i], or from seed + i (the constructor's seed when None)."""
        if options:
            raise ValueError(f"VecEnv.reset: options {sorted(options)}: none are taken")
        if seeds is None:
            base = self._seed if seed is None else int(seed)
            seeds = [base + i for i in range(self.num_envs)]
        elif len(seeds) != self.num_envs:
            raise ValueError(f"VecEnv.reset: {len(seeds)} seeds: expected num_envs = {self.num_envs}")
        return self._reset([int(s) for s in seeds])

    def close(self):
        pass
