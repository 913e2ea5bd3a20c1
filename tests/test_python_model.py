"""PythonModel: a Python function as the model under test (helpers in tests/models/)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vdspec.errors import Location, ModelError
from vdspec.models import ModelRunner, display_path, open_model
from vdspec.models.python_model import PythonModel
from vdspec.spec.model import ModelSpec, ModelVariable

HERE = Path(__file__).resolve().parent
MODELS = HERE / "models"
SIMPLE = MODELS / "simple_model.py"
CRASHING = MODELS / "crashing.py"
LOC = Location("requirements/test.yaml", 20, 3)


def mv(signal, variable, scale=1.0):
    return ModelVariable(signal, variable, "", scale, LOC)


def make_spec(path: Path = SIMPLE, function: str | None = "simulate", **overrides) -> ModelSpec:
    fields = dict(
        kind="python",
        path=path,
        function=function,
        fmu_source=None,
        inputs=(mv("steering_wheel_angle", "swa"), mv("speed", "vx")),
        outputs=(mv("yaw_rate", "r"), mv("lateral_acceleration", "ay")),
        parameters={},
        step_size=None,
        loc=LOC,
    )
    fields.update(overrides)
    return ModelSpec(**fields)


def grid(n=101, dt=0.01):
    t = np.arange(n) * dt
    return t, {"steering_wheel_angle": np.linspace(0.0, 0.5, n), "speed": np.full(n, 20.0), "yaw_rate": np.ones(n)}


def line_of(path: Path, marker: str) -> int:
    return next(i for i, text in enumerate(path.read_text().splitlines(), 1) if marker in text)


def test_happy_path_maps_names_units_and_parameters():
    deg = math.pi / 180
    spec = make_spec(
        inputs=(mv("steering_wheel_angle", "swa", scale=deg), mv("speed", "vx", scale=1 / 3.6)),
        outputs=(mv("yaw_rate", "r", scale=deg), mv("lateral_acceleration", "ay")),
        parameters={"gain": 0.25},
    )
    t, inputs = grid()
    with open_model(spec) as model:
        assert isinstance(model, PythonModel) and isinstance(model, ModelRunner)
        out = model.simulate(t, inputs)
        module = model._module
    call = module.CALLS[-1]
    # the function saw model variable names and model units (SI / scale) ...
    assert set(call["inputs"]) == {"swa", "vx"}
    np.testing.assert_allclose(call["inputs"]["swa"], inputs["steering_wheel_angle"] / deg)
    np.testing.assert_allclose(call["inputs"]["vx"], 72.0)
    assert call["parameters"] == {"gain": 0.25}
    # ... and vdspec got signal names in SI (model value * scale); extra keys are ignored
    assert set(out) == {"yaw_rate", "lateral_acceleration"}
    np.testing.assert_allclose(out["yaw_rate"], 0.25 * inputs["steering_wheel_angle"])
    np.testing.assert_allclose(out["lateral_acceleration"], 72.0 * 0.25 * inputs["steering_wheel_angle"] / deg)


def test_module_is_loaded_once():
    model = PythonModel(make_spec())
    t, inputs = grid()
    model.simulate(t, inputs)
    model.simulate(t, inputs)
    assert model._module.IMPORTS == 1
    assert PythonModel(make_spec())._module is not None  # a second runner imports it afresh, no clash


def test_the_single_track_reference_as_python_model():
    spec = make_spec(MODELS / "single_track_ref.py", outputs=(mv("yaw_rate", "r"),))
    t = np.arange(0.0, 4.0 + 1e-9, 0.01)
    swa = np.where(t >= 0.5, math.radians(20), 0.0)
    with open_model(spec) as model:
        r = model.simulate(t, {"steering_wheel_angle": swa, "speed": np.full_like(t, 20.0)})["yaw_rate"]
    L, K = 2.6, 1300 / 2.6**2 * (1.55 / 90000 - 1.05 / 100000)
    assert r[-1] == pytest.approx(20.0 / (L * (1 + K * 400)) * swa[-1] / 16, rel=1e-5)


def test_exception_in_the_function_names_file_line_and_type(capfd):
    model = PythonModel(make_spec(CRASHING))
    with pytest.raises(ModelError) as err:
        model.simulate(*grid())
    line = line_of(CRASHING, "CRASH-LINE")
    assert err.value.message == (
        f"the model function simulate in {display_path(CRASHING)} raised ZeroDivisionError: "
        f"float division by zero at line {line}"
    )
    assert err.value.location == Location(display_path(CRASHING), line)
    assert "Traceback" not in str(err.value)
    assert err.value.__suppress_context__
    assert capfd.readouterr() == ("", "")


def test_exception_raised_in_a_library_names_the_model_line_and_the_raising_frame():
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(CRASHING, "numpy_error")).simulate(*grid())
    msg = err.value.message
    assert "raised ValueError" in msg
    assert f"at line {line_of(CRASHING, 'NUMPY-LINE')} (raised in " in msg


def test_exception_in_a_helper_of_the_model_file():
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(CRASHING, "nested")).simulate(*grid())
    assert "raised KeyError: 'missing'" in err.value.message
    assert err.value.message.endswith(f"at line {line_of(CRASHING, 'HELPER-LINE')}")


def test_missing_output_key_lists_the_returned_keys():
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(function="missing_key")).simulate(*grid())
    assert err.value.message == (
        f"model.outputs.yaw_rate: the model function missing_key in {display_path(SIMPLE)} returned "
        "no 'r'; it returned: 'yawrate', 'ay'"
    )
    assert err.value.location == LOC


def test_wrong_length():
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(function="wrong_length")).simulate(*grid())
    assert "returned 'r' with shape (100,) (length 100); expected a 1-D array of length 101" in err.value.message


@pytest.mark.parametrize("function, text", [
    ("returns_nan", "returned NaN for 'r' at t = 0.5 s"),
    ("returns_inf", "returned a non-finite value (inf) for 'ay' at t = 0.03 s"),
])
def test_nan_and_inf_outputs(function, text):
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(function=function)).simulate(*grid())
    assert text in err.value.message


def test_not_a_mapping_and_not_numeric():
    with pytest.raises(ModelError,
                       match="returned list; expected a dict of arrays keyed by the output variables r, ay"):
        PythonModel(make_spec(function="returns_list")).simulate(*grid())
    with pytest.raises(ModelError, match="returned 'r' that is not numeric"):
        PythonModel(make_spec(function="returns_text")).simulate(*grid())


def test_missing_input_signal():
    t, inputs = grid()
    del inputs["speed"]
    with pytest.raises(ModelError, match="model.inputs.speed: .* needs the input signal 'speed'"):
        PythonModel(make_spec()).simulate(t, inputs)


def test_bad_time_grid():
    t, inputs = grid()
    t[5] = t[4]
    with pytest.raises(ModelError, match="strictly increasing"):
        PythonModel(make_spec()).simulate(t, inputs)


def test_missing_file(tmp_path):
    with pytest.raises(ModelError) as err:
        open_model(make_spec(tmp_path / "nope.py"))
    assert "does not exist" in err.value.message
    assert "path/to/model.py:function" in err.value.hint


def test_missing_function_lists_the_functions():
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(CRASHING, "simulat"))
    assert err.value.message == (
        f"model.python: the model file {display_path(CRASHING)} has no function 'simulat'; "
        "functions defined there: _helper, nested, numpy_error, simulate"
    )
    assert err.value.hint


def test_not_callable_and_wrong_signature():
    with pytest.raises(ModelError, match="'not_a_function' in .* is a int, not a function"):
        PythonModel(make_spec(function="not_a_function"))
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(function="two_arguments"))
    assert "cannot be called with three arguments" in err.value.message
    assert err.value.location.line == line_of(SIMPLE, "def two_arguments")


def test_syntax_error_and_import_error(tmp_path):
    bad = tmp_path / "bad_syntax.py"
    bad.write_text("def simulate(t, inputs, parameters):\n    return {\n")
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(bad))
    assert "has a syntax error at line" in err.value.message
    assert err.value.location.file == display_path(bad)

    failing = tmp_path / "failing_import.py"
    failing.write_text("import math\nx = math.sqrt(-1)\n")
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(failing))
    assert err.value.message.endswith("raised ValueError: math domain error at line 2")


def test_column_vector_output_must_be_one_dimensional(tmp_path):
    model = tmp_path / "column.py"
    model.write_text("import numpy as np\n\n\ndef simulate(t, inputs, parameters):\n"
                     "    return {'r': np.zeros((len(t), 1)), 'ay': np.zeros_like(t)}\n")
    t = np.linspace(0.0, 10.0, 1001)
    with pytest.raises(ModelError) as err:
        PythonModel(make_spec(model)).simulate(t, {"steering_wheel_angle": 0 * t, "speed": 0 * t + 20})
    assert err.value.message == (
        f"model.outputs.yaw_rate: the model function simulate in {display_path(model)} returned 'r' with "
        "shape (1001, 1); expected a 1-D array of length 1001, one value per time sample")
    assert err.value.location == LOC
    assert err.value.hint.startswith("flatten it, e.g. return {'r': r.ravel()}")


def test_signature_checked_from_the_source_without_importing(tmp_path):
    from vdspec.models.python_model import check_signature

    model = tmp_path / "two.py"
    model.write_text("raise SystemExit('must not be imported')\n\n\ndef simulate(t, inputs):\n    pass\n")
    err = check_signature(model, "simulate")
    assert err.message == (f"model.python: the model function simulate(t, inputs) in {display_path(model)} "
                           "cannot be called with three arguments (t, inputs, parameters)")
    assert err.location == Location(display_path(model), 4, 1)
    # the runner gives the same text
    with pytest.raises(ModelError) as run_err:
        PythonModel(make_spec(function="two_arguments"))
    assert run_err.value.message == (f"model.python: the model function two_arguments(t, inputs) in "
                                     f"{display_path(SIMPLE)} cannot be called with three arguments "
                                     "(t, inputs, parameters)")
    # what the source cannot tell is left to the runner
    model.write_text("import functools\n\n\n@functools.lru_cache\ndef simulate(t):\n    pass\n")
    assert check_signature(model, "simulate") is None
    model.write_text("def simulate(t):\n    pass\n\n\nsimulate = print\n")
    assert check_signature(model, "simulate") is None
    model.write_text("def simulate(*args):\n    pass\n")
    assert check_signature(model, "simulate") is None
