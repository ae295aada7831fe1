"""Fuzzing the PettingZoo face and the batched core: random shapes, dtypes, agent names, option keys, NaN/inf,
out-of-range values and steps after the end, and the core's keyword arguments. Every input is either valid (then
the observations stay finite) or refused with a one-line ``ValueError``; nothing invalid is accepted silently."""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import pz_envs

DIM, N, T = 2, 3, 4  # formation: planar, 3 robots; short episodes so that fuzzing reaches the end

scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.floats(-1e6, 1e6),  # out of the action range: valid, clipped
    st.integers(-10, 10),
    st.complex_numbers(max_magnitude=5),
    st.text(max_size=3),
    st.none(),
)
shapes = st.one_of(st.just((DIM,)), st.lists(st.integers(0, 4), max_size=3).map(tuple))
values = st.builds(lambda shape, fill: np.full(shape, fill, dtype=object), shapes, scalars)
dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.complex128, object, np.bool_])


def as_array(value, dtype):
    try:
        return value.astype(dtype)
    except (TypeError, ValueError, OverflowError):
        return value


def real_finite(a) -> bool:
    """The oracle: only bools, ints and finite floats (in any array dtype, object arrays included)."""
    arr = np.asarray(a)
    if arr.dtype == object:
        if not all(isinstance(v, (bool, int, float, np.bool_, np.integer, np.floating)) for v in arr.ravel()):
            return False
    elif arr.dtype.kind not in "biuf":
        return False
    return bool(np.isfinite(arr.astype(np.float64)).all())


def valid_action(a) -> bool:
    return real_finite(a) and np.shape(a) == (DIM,)


def valid_displacement(d) -> bool:
    if not real_finite(d):
        return False
    arr = np.asarray(d, dtype=np.float64)
    return arr.ndim == 1 and (arr.size == DIM or (arr.size == 3 and arr[2] == 0)) and bool((abs(arr) <= 1e6).all())


def outcome(call, expect_ok: bool, what: str):
    """``call()``'s result when the input is valid; ``None`` when it is invalid and was refused in one line.
    A valid input refused or an invalid one accepted fails the test."""
    try:
        result = call()
    except ValueError as err:
        assert not expect_ok, f"valid {what} refused: {err}"
        assert str(err) and "\n" not in str(err), repr(err)
        return None
    assert expect_ok, f"invalid {what} accepted"
    return result


names = st.one_of(
    st.sampled_from([f"robot_{i}" for i in range(N)]),
    st.sampled_from(["robot_99", "robot_-1", ""]),
    st.text(max_size=4),
)


def _mutate(base: dict, edits) -> dict:
    out = dict(base)
    for kind, name, value in edits:
        if kind == "drop":
            out.pop(name, None)
        else:  # "set": a new or replaced entry, any name, any value
            out[name] = value
    return out


VALID = {f"robot_{i}": np.zeros(DIM) for i in range(N)}
edits = st.lists(st.tuples(st.sampled_from(["drop", "set"]), names, st.builds(as_array, values, dtypes)), max_size=2)
actions = st.one_of(
    st.builds(_mutate, st.just(VALID), edits),  # near-valid: one or two things wrong
    st.dictionaries(names, st.builds(as_array, values, dtypes), max_size=5),
)
options = st.one_of(
    st.none(),
    st.dictionaries(
        st.sampled_from(["displacement", "displacment", "seed", "x"]), st.builds(as_array, values, dtypes), max_size=2
    ),
)


@settings(max_examples=150)
@given(st.lists(st.tuples(st.booleans(), options, actions), min_size=1, max_size=8), st.integers(0, 2**16))
def test_parallel_face_never_accepts_invalid_input(script, seed):
    env = pz_envs.make("formation", episode_length=T)
    env.reset(seed=seed)
    for do_reset, opts, acts in script:
        if do_reset:
            known = {k: v for k, v in (opts or {}).items() if k == "displacement"}
            expect_ok = all(valid_displacement(v) for v in known.values())
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # made-up option keys warn (PettingZoo's API test uses one)
                out = outcome(lambda: env.reset(seed=seed, options=opts), expect_ok, f"reset options {opts}")
            if out is not None:
                assert all(np.isfinite(o).all() for o in out[0].values())
            continue
        expect_ok = bool(env.agents) and set(acts) == set(env.agents) and all(valid_action(a) for a in acts.values())
        out = outcome(lambda: env.step(acts), expect_ok, f"step {acts} with agents {env.agents}")
        if out is not None:
            obs, rewards = out[:2]
            assert all(np.isfinite(o).all() for o in obs.values()) and all(np.isfinite(r) for r in rewards.values())


batched_actions = st.one_of(
    st.builds(lambda fill, dtype: as_array(np.full((2, N, DIM), fill, dtype=object), dtype), scalars, dtypes),
    st.builds(as_array, values, dtypes),
    st.builds(lambda x: x, st.floats(-1e3, 1e3).map(lambda v: np.full((2, N, DIM), v))),
)


@settings(max_examples=150)
@given(
    st.lists(
        st.one_of(st.tuples(st.just("reset"), options), st.tuples(st.just("step"), batched_actions)),
        min_size=1,
        max_size=10,
    ),
    st.integers(0, 2**16),
)
def test_batched_core_never_accepts_invalid_input(script, seed):
    core = pz_envs.make_batched("formation", num_envs=2, episode_length=T)
    core.reset(seed=seed)
    t = 0
    for kind, arg in script:
        if kind == "reset":
            expect_ok = set(arg or {}) <= {"displacement"} and all(valid_displacement(v) for v in (arg or {}).values())
            out = outcome(lambda: core.reset(seed=seed, options=arg), expect_ok, f"reset {arg}")
            if out is None:
                continue
            obs, state = out
            t = 0
        else:
            expect_ok = t < T and real_finite(arg) and np.shape(arg) == (2, N, DIM)
            out = outcome(
                lambda: core.step(arg), expect_ok, f"step {np.asarray(arg, dtype=object).ravel()[:4]} at t={t}"
            )
            if out is None:
                continue
            obs, state, reward = out[:3]
            assert np.isfinite(reward).all()
            t += 1
        assert np.isfinite(obs).all() and np.isfinite(state).all()


# --- the API's keyword arguments ------------------------------------------------------------------------------

NAN, INF = float("nan"), float("inf")
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-3, 3),
    st.floats(-1.0, 1.0),
    st.sampled_from([NAN, INF, -INF, 2.5, "2", "yes", "velocity", "ring", [1, 2]]),
    st.text(max_size=2),
)
TOPOLOGY_NAMES = ("complete", "ring", "path", "star", "random")
KEYWORD_VALUES = {  # make_batched("formation") keyword -> values that are valid, besides the junk
    "num_envs": st.integers(1, 3),
    "n_robots": st.one_of(st.none(), st.integers(2, 5)),
    "topology": st.sampled_from(TOPOLOGY_NAMES),
    "seed": st.one_of(st.none(), st.integers(0, 2**70)),
    "episode_length": st.one_of(st.none(), st.integers(1, 50)),
    "control": st.sampled_from([None, "velocity", "force"]),
    "absolute_positions": st.booleans(),
    "nthread": st.one_of(st.none(), st.integers(1, 2)),
    "control_cost": st.one_of(st.none(), st.floats(0.0, 1.0), st.integers(0, 2)),
    "collision_cost": st.one_of(st.none(), st.floats(0.0, 1.0)),
    "length_scale": st.one_of(st.none(), st.floats(0.01, 2.0)),
    "robot_radius": st.floats(0.01, 0.1),
    "tolerance": st.floats(0.0, 0.5),
    "mass": st.floats(0.1, 5.0),
    "v_max": st.floats(0.1, 2.0),
    "f_max": st.floats(0.5, 10.0),
    "friction": st.floats(0.0, 1.0),
}
ZERO_OK = ("tolerance", "friction")  # the task keywords for which 0 is a valid value


def is_int(v) -> bool:
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def is_number(v) -> bool:
    return (is_int(v) or isinstance(v, (float, np.floating))) and bool(np.isfinite(v))


def valid_keyword(key: str, v) -> bool | None:
    """The oracle, written from the contract (pz_envs/README.md), not from the code: True, False, or None where
    the task may take or refuse the value (a zero mass, radius or speed: MuJoCo's call)."""
    optional = v is None
    rules = {
        "num_envs": is_int(v) and v >= 1,
        "n_robots": optional or (is_int(v) and v >= 2),
        "topology": isinstance(v, str) and v in TOPOLOGY_NAMES,
        "seed": optional or (is_int(v) and v >= 0),
        "episode_length": optional or (is_int(v) and v >= 1),
        "control": optional or v in ("velocity", "force"),
        "absolute_positions": isinstance(v, (bool, np.bool_)),
        "nthread": optional or (is_int(v) and v >= 1),
        "control_cost": optional or (is_number(v) and v >= 0),
        "collision_cost": optional or (is_number(v) and v >= 0),
        "length_scale": optional or (is_number(v) and v > 0),
    }
    if key in rules:
        return bool(rules[key])
    if key not in KEYWORD_VALUES or not is_number(v) or v < 0:
        return False
    return True if v > 0 or key in ZERO_OK else None


def _with_edit(valid: dict, edit) -> dict:
    return valid if edit is None else {**valid, edit[0]: edit[1]}


keyword_sets = st.builds(  # valid keywords, then at most one of them (or an unknown one) replaced by junk
    _with_edit,
    st.lists(st.sampled_from(list(KEYWORD_VALUES)), max_size=5, unique=True).flatmap(
        lambda keys: st.fixed_dictionaries({k: KEYWORD_VALUES[k] for k in keys})
    ),
    st.one_of(st.none(), st.tuples(st.sampled_from([*KEYWORD_VALUES, "bogus", "alpha"]), junk)),
)


@settings(max_examples=150)
@given(keyword_sets)
def test_batched_core_keywords_are_checked(kwargs):
    """Every keyword the batched core takes, with valid values and junk (bools for numbers, text for bools,
    floats for integers, NaN, negative sizes, unknown names): a valid set builds a core that resets to finite
    observations, any invalid value is refused in one line."""
    verdicts = [valid_keyword(k, v) for k, v in kwargs.items()]
    try:
        core = pz_envs.make_batched("formation", **kwargs)
    except ValueError as err:
        assert not all(v is True for v in verdicts), f"valid keywords {kwargs} refused: {err}"
        assert str(err) and "\n" not in str(err), repr(err)
        return
    assert False not in verdicts, f"invalid keywords {kwargs} accepted"
    obs, state = core.reset(seed=0)
    assert np.isfinite(obs).all() and np.isfinite(state).all()
