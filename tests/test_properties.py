"""Property-based bad input (hypothesis, derandomized: the same examples every run): any
value in any config field, and any array or JSON in any member of a saved utility, gives a
result or one `InvalidInputError` — never another exception type, never a hang, never a
changed input file."""

import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from bad_inputs import saved_arrays
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import diva
from diva.study.bicycle import BicycleConfig
from diva.study.hill_car import HillCarConfig
from diva.study.suite import SuiteConfig

# Deterministic and bounded: every example within 5 s (a hang fails it), the same
# examples on every run. DIVA_PROPERTY_EXAMPLES=N draws N fresh (random) examples per
# test instead, for a deeper search by hand.
_DEEP = int(os.environ.get("DIVA_PROPERTY_EXAMPLES", "0"))
BOUNDED = settings(derandomize=not _DEEP, deadline=5000, max_examples=_DEEP or 150,
                   suppress_health_check=[HealthCheck.too_slow,
                                          HealthCheck.function_scoped_fixture])

EDGES = st.sampled_from([-0.0, 0.0, 1e-300, -1e-300, 1e300, -1e300, math.nan, math.inf,
                         -math.inf, 2**62, -(2**62), 2**31, -1, 10**12])
VALUES = st.one_of(
    st.none(), st.booleans(), EDGES, st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.lists(st.one_of(st.integers(-3, 3), st.text(max_size=4)), max_size=5).map(tuple),
    st.just("all"), st.just("theta,omega"), st.just(("theta", "theta")))
CONFIGS = {"hill-car": HillCarConfig(), "bicycle": BicycleConfig(),
           "suite": SuiteConfig(domain="pendulum", task="swingup")}
FIELDS = [(name, field.name) for name, config in CONFIGS.items()
          for field in dataclasses.fields(config) if field.name not in ("env",)]


@BOUNDED
@given(field=st.sampled_from(FIELDS), value=VALUES)
def test_any_value_in_any_config_field_is_valid_or_one_error(field, value):
    study, name = field
    config = dataclasses.replace(CONFIGS[study], **{name: value})
    try:
        config.validate()
    except diva.InvalidInputError as error:
        assert "\n" not in str(error)


@settings(BOUNDED, max_examples=_DEEP or 40, deadline=20_000)
@given(field=st.sampled_from([f for f in FIELDS if f[0] == "hill-car"]), value=VALUES)
def test_any_value_on_the_command_line_parses_or_is_refused_with_one_line(field, value,
                                                                          cli_error):
    _, name = field
    if name == "seed":
        return
    flag = "--" + dataclasses.fields(HillCarConfig)[[f.name for f in dataclasses.fields(
        HillCarConfig)].index(name)].metadata.get("flag", name.replace("_", "-"))
    text = ",".join(map(str, value)) if isinstance(value, tuple) else str(value)
    # `--episodes 0` is refused by the parser; a value that passes runs: keep those tiny.
    code, err = cli_error(["hill-car", flag, text, "--episodes", "1", "--mss-length", "20",
                           "--json"])
    assert code in (0, 2), err
    assert "Traceback" not in err
    if code == 2:
        assert len([line for line in err.splitlines() if line.startswith("diva: error")]) == 1


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("saved")
    arrays = {kind: saved_arrays(ranker, folder / f"{kind}.npz") for kind, ranker in (
        ("exact", diva.RankSVM(gamma=1.0, n_pairs=50)),
        ("fast", diva.FastRankSVM(n_pairs=50, n_components=10)))}
    return {"folder": folder, "arrays": arrays}


JSON = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=6),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)
ARRAYS = hnp.arrays(dtype=st.sampled_from([np.float64, np.float32, np.int64, np.int8,
                                           np.bool_, np.dtype("<U3"), np.complex128]),
                    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4))


@BOUNDED
@given(kind=st.sampled_from(["exact", "fast"]), data=st.data())
def test_any_member_of_a_saved_utility_loads_or_is_one_error(saved, kind, data):
    arrays = dict(saved["arrays"][kind])
    member = data.draw(st.sampled_from(sorted(arrays)))
    if member == "params" and data.draw(st.booleans()):
        params = json.loads(str(arrays["params"]))
        key = data.draw(st.sampled_from([*sorted(params), "extra"]))
        arrays["params"] = np.array(json.dumps({**params, key: data.draw(JSON)}))
    else:
        arrays[member] = data.draw(ARRAYS)
    path = Path(saved["folder"]) / "drawn.npz"
    np.savez(path, **arrays)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    cls = diva.RankSVM if kind == "exact" else diva.FastRankSVM
    try:
        ranker = cls.load(path)
    except diva.InvalidInputError as error:
        assert "\n" not in str(error)
    else:  # loaded: it must score a finite state with a finite utility
        assert np.isfinite(ranker.decision_function(np.zeros((3, 2)))).all()
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
