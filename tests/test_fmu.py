"""The single-track FMU (models/single_track), its build, and the FmuModel runner.

References: the closed-form steady state of the linear single-track model, scipy.signal.lsim of
its state space (exact for linearly interpolated inputs at constant speed) and solve_ivp
(varying speed). Tolerances follow from the integrator: classic RK4 with 1 ms steps.
"""

from __future__ import annotations

import importlib.util
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from hypothesis import given, settings
from hypothesis import strategies as st

from vdspec.errors import Location, ModelError
from vdspec.models import ModelRunner, display_path, open_model
from vdspec.models.fmu import FmuModel
from vdspec.models.fmu_build import build_fmu
from vdspec.models.fmu_build import main as build_main
from vdspec.spec.model import ModelSpec, ModelVariable

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "models" / "single_track"
LOC = Location("requirements/test.yaml", 12, 3)

_spec = importlib.util.spec_from_file_location("single_track_ref",
                                               Path(__file__).parent / "models" / "single_track_ref.py")
ref = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ref)


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory) -> Path:
    return build_fmu(SOURCE, tmp_path_factory.mktemp("fmu") / "single_track.fmu")


def mv(signal, variable, scale=1.0, unit=""):
    return ModelVariable(signal, variable, unit, scale, LOC)


def make_spec(path: Path, **overrides) -> ModelSpec:
    fields = dict(
        kind="fmu",
        path=path,
        function=None,
        fmu_source=None,
        inputs=(mv("steering_wheel_angle", "swa"), mv("speed", "vx")),
        outputs=(mv("yaw_rate", "r"), mv("lateral_acceleration", "ay"), mv("side_slip_angle", "beta")),
        parameters={},
        step_size=None,
        loc=LOC,
    )
    fields.update(overrides)
    return ModelSpec(**fields)


@pytest.fixture(scope="module")
def cs(fmu_path):
    with FmuModel(make_spec(fmu_path), interface="co-simulation") as model:
        yield model


@pytest.fixture(scope="module")
def me(fmu_path):
    with FmuModel(make_spec(fmu_path), interface="model-exchange") as model:
        yield model


def step_inputs(vx=20.0, swa=math.radians(40), t_end=3.0, dt=0.01, t_step=0.5, ramp=0.1):
    t = np.round(np.arange(0.0, t_end + dt / 2, dt), 12)
    u = swa * np.clip((t - t_step) / ramp, 0.0, 1.0)
    return t, {"steering_wheel_angle": u, "speed": np.full_like(t, vx)}


# ------------------------------------------------------------------------------------------
# the FMU and its build


def test_fmu_has_both_interfaces_and_validates(fmu_path):
    md = read_model_description(str(fmu_path), validate=True, validate_model_structure=True)
    assert md.fmiVersion == "2.0"
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "single_track"
    assert md.coSimulation.canInterpolateInputs
    by = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["swa", "vx"]
    assert [v.name for v in md.modelVariables if v.causality == "output"] == ["r", "ay", "beta"]
    params = [v.name for v in md.modelVariables if v.causality == "parameter"]
    assert params[:7] == ["m", "Iz", "lf", "lr", "cf", "cr", "steering_ratio"]
    assert all(by[p].variability in ("fixed", "tunable") for p in params)
    assert [d.variable.name for d in md.derivatives] == ["der(beta)", "der(r)"]
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu_path)) == []
    with zipfile.ZipFile(fmu_path) as zf:
        names = set(zf.namelist())
    assert {"modelDescription.xml", f"binaries/{fmpy.platform}/single_track.so", "sources/single_track.c"} <= names


def test_guid_in_the_c_source_matches_the_model_description():
    md = read_model_description(str(SOURCE / "modelDescription.xml"))
    assert f'#define MODEL_GUID "{md.guid}"' in (SOURCE / "sources" / "single_track.c").read_text()


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
def test_plain_fmpy_simulates_the_fmu(fmu_path, fmi_type):
    """Interoperability: FMPy's own master (CVode for ME) gives the analytic steady state."""
    swa = 0.5
    signals = np.array([(0.0, 0.0, 20.0), (0.2, swa, 20.0), (4.0, swa, 20.0)],
                       dtype=[("time", float), ("swa", float), ("vx", float)])
    res = fmpy.simulate_fmu(str(fmu_path), fmi_type=fmi_type, input=signals, stop_time=4.0, output_interval=0.01)
    p = ref.params()
    r_ss = ref.steady_yaw_gain(20.0, p) * swa / p["steering_ratio"]
    assert res["r"][-1] == pytest.approx(r_ss, rel=1e-5)


def copy_source(tmp_path: Path) -> Path:
    src = tmp_path / "src"
    shutil.copytree(SOURCE, src)
    return src


def test_build_is_idempotent_and_rebuilds_when_stale(tmp_path):
    src = copy_source(tmp_path)
    out = tmp_path / "out" / "st.fmu"
    assert build_fmu(src, out) == out
    first = out.stat().st_mtime_ns
    os.utime(out, ns=(first, first))
    build_fmu(src, out)
    assert out.stat().st_mtime_ns == first  # up to date: skipped
    build_fmu(src, out, force=True)
    assert out.stat().st_mtime_ns != first
    # a source newer than the FMU triggers a rebuild
    newer = out.stat().st_mtime_ns + 10**9
    os.utime(src / "sources" / "single_track.c", ns=(newer, newer))
    build_fmu(src, out)
    assert out.stat().st_mtime_ns > newer - 10**9
    assert not list(out.parent.glob("*.tmp"))


def test_compile_error_is_a_model_error_with_compiler_output(tmp_path):
    src = copy_source(tmp_path)
    c_file = src / "sources" / "single_track.c"
    c_file.write_text(c_file.read_text() + "\nthis is not C;\n")
    with pytest.raises(ModelError) as err:
        build_fmu(src, tmp_path / "st.fmu")
    text = str(err.value)
    assert "compiling the FMU failed" in text
    assert "single_track.c" in text and "error" in text
    assert "apt-get install gcc" in text
    assert not (tmp_path / "st.fmu").exists()


def test_missing_compiler_is_a_model_error_with_hint(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler-vdspec")
    with pytest.raises(ModelError) as err:
        build_fmu(copy_source(tmp_path), tmp_path / "st.fmu")
    assert "no-such-compiler-vdspec" in err.value.message
    assert "apt-get install gcc" in err.value.hint


def test_source_folder_without_model_description(tmp_path):
    with pytest.raises(ModelError, match="no modelDescription.xml"):
        build_fmu(tmp_path, tmp_path / "x.fmu")


def test_build_cli(fmu_path, capsys):
    assert build_main([str(SOURCE), str(fmu_path)]) == 0
    assert "up to date" in capsys.readouterr().out
    proc = subprocess.run(
        [sys.executable, "-m", "vdspec.models.fmu_build", str(SOURCE), str(fmu_path)],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert "up to date" in proc.stdout
    assert build_main([str(ROOT / "no-such-dir"), str(fmu_path)]) == 2
    assert "does not exist" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------
# against the analytic truth


@pytest.mark.parametrize("vx", [10.0, 20.0, 30.0])
@pytest.mark.parametrize("runner", ["cs", "me"])
def test_steady_state_gains_match_closed_form(request, runner, vx):
    model = request.getfixturevalue(runner)
    swa = math.radians(20)
    t, inputs = step_inputs(vx=vx, swa=swa, t_end=8.0 if vx > 25 else 4.0)
    out = model.simulate(t, inputs)
    p = ref.params()
    K = ref.understeer_gradient(p)
    assert K > 0  # the default compact car understeers
    L = p["lf"] + p["lr"]
    delta = swa / p["steering_ratio"]
    r_ss = vx / (L * (1 + K * vx**2)) * delta
    assert out["yaw_rate"][-1] == pytest.approx(r_ss, rel=1e-6)
    assert out["lateral_acceleration"][-1] == pytest.approx(vx * r_ss, rel=1e-6)
    # steady side slip of the linear model: beta = delta*lr/L ... minus the speed term
    beta_ss = (p["lr"] - p["m"] * p["lf"] * vx**2 / (p["cr"] * L)) / (L * (1 + K * vx**2)) * delta
    assert out["side_slip_angle"][-1] == pytest.approx(beta_ss, rel=1e-5)


def test_cs_me_and_lsim_agree_within_the_solver_error(fmu_path, cs, me):
    t, inputs = step_inputs(vx=20.0)
    truth = ref.lsim_reference(t, inputs["steering_wheel_angle"], 20.0, ref.params())
    with FmuModel(make_spec(fmu_path), interface="model-exchange", solver="rk4") as me_rk4:
        results = {"cs": cs.simulate(t, inputs), "me": me.simulate(t, inputs), "me_rk4": me_rk4.simulate(t, inputs)}
    # RK4 with h = 1 ms (CS substeps, ME "rk4") on time constants of ~0.1 s: error ~ (h/tau)^4 << 1e-7;
    # CVode (ME default, BDF) with rtol = atol = 1e-8: global error ~ 1e3 * rtol
    tolerance = {"cs": 1e-7, "me_rk4": 1e-7, "me": 2e-5}
    for sig, var in (("yaw_rate", "r"), ("lateral_acceleration", "ay"), ("side_slip_angle", "beta")):
        scale = np.max(np.abs(truth[var]))
        for name, out in results.items():
            np.testing.assert_allclose(out[sig], truth[var], rtol=0, atol=tolerance[name] * scale, err_msg=name)
        # same integrator, same input interpolation: CS and ME-RK4 agree to round-off
        np.testing.assert_allclose(results["cs"][sig], results["me_rk4"][sig], rtol=0, atol=1e-10 * scale)


def test_model_exchange_converges_with_fourth_order(fmu_path):
    t, inputs = step_inputs(vx=20.0, t_end=1.5, dt=0.02, ramp=0.2)
    truth = ref.lsim_reference(t, inputs["steering_wheel_angle"], 20.0, ref.params())["r"]
    errors = {}
    for h in (0.02, 0.01):
        with FmuModel(make_spec(fmu_path), interface="model-exchange", solver="rk4", max_step=h) as model:
            errors[h] = np.max(np.abs(model.simulate(t, inputs)["yaw_rate"] - truth))
    assert errors[0.02] < 1e-3 * np.max(np.abs(truth))
    assert errors[0.02] / errors[0.01] > 10  # 2^4 = 16 for a fourth-order method


def test_varying_speed_matches_solve_ivp(cs, me):
    t = np.round(np.arange(0.0, 4.0 + 1e-9, 0.01), 12)
    swa = math.radians(30) * np.sin(2 * np.pi * 0.5 * t)
    vx = 15.0 + 2.5 * t
    inputs = {"steering_wheel_angle": swa, "speed": vx}
    truth = ref.ivp_reference(t, swa, vx, ref.params())
    for model, tol in ((cs, 1e-6), (me, 2e-5)):
        out = model.simulate(t, inputs)
        for sig, var in (("yaw_rate", "r"), ("lateral_acceleration", "ay")):
            np.testing.assert_allclose(out[sig], truth[var], rtol=0, atol=tol * np.max(np.abs(truth[var])))


@settings(max_examples=15, deadline=None)
@given(amplitude=st.floats(-2.0, 2.0).filter(lambda a: abs(a) > 1e-3), vx=st.floats(2.0, 45.0),
       t_step=st.floats(0.0, 0.5))
def test_response_is_linear_in_the_steering_input(cs, amplitude, vx, t_step):
    """At constant speed the model is linear: scaling the steering scales every output."""
    t, unit = step_inputs(vx=vx, swa=1.0, t_end=1.5, t_step=t_step)
    base = cs.simulate(t, unit)
    scaled = cs.simulate(t, dict(unit, steering_wheel_angle=amplitude * unit["steering_wheel_angle"]))
    for sig in base:
        np.testing.assert_allclose(scaled[sig], amplitude * base[sig], rtol=1e-9,
                                   atol=1e-12 * np.max(np.abs(base[sig])))


@pytest.mark.parametrize("step_size", [0.0025, 0.03])
def test_step_size_finer_or_coarser_than_the_data(fmu_path, step_size):
    t, inputs = step_inputs(vx=20.0, t_end=2.0)
    truth = ref.lsim_reference(t, inputs["steering_wheel_angle"], 20.0, ref.params())["r"]
    with FmuModel(make_spec(fmu_path, step_size=step_size)) as model:
        r = model.simulate(t, inputs)["yaw_rate"]
    assert r.shape == t.shape
    # finer: exact grid; coarser: secant inputs and linearly interpolated outputs, O(h^2)
    tol = 1e-7 if step_size < 0.01 else 2e-2
    assert np.max(np.abs(r - truth)) < tol * np.max(np.abs(truth))


def test_non_uniform_time_grid(cs):
    t = np.concatenate([np.arange(0.0, 1.0, 0.01), np.arange(1.0, 3.0 + 1e-9, 0.05)])
    swa = np.where(t >= 0.5, 0.5, 0.0)
    vx = np.full_like(t, 20.0)
    out = cs.simulate(t, {"steering_wheel_angle": swa, "speed": vx})
    truth = ref.ivp_reference(t, swa, vx, ref.params())["r"]
    np.testing.assert_allclose(out["yaw_rate"], truth, atol=1e-7 * np.max(np.abs(truth)))


def test_low_speed_is_at_rest_not_nan(cs, me):
    t = np.round(np.arange(0.0, 3.0 + 1e-9, 0.01), 12)
    swa = np.full_like(t, 0.5)
    for model in (cs, me):
        out = model.simulate(t, {"steering_wheel_angle": swa, "speed": np.full_like(t, 0.0)})
        assert np.all(out["yaw_rate"] == 0) and np.all(out["lateral_acceleration"] == 0)
        # pulling away: below v_min = 1 m/s nothing moves, above it the car turns
        vx = np.clip(2.0 * t, 0.0, 5.0)
        out = model.simulate(t, {"steering_wheel_angle": swa, "speed": vx})
        assert np.all(np.isfinite(out["yaw_rate"]))
        assert np.all(out["yaw_rate"][vx < 1.0] == 0)
        assert out["yaw_rate"][-1] > 0


# ------------------------------------------------------------------------------------------
# the runner: reset, parameters, units, lifetime


def test_reset_between_runs_gives_identical_results(cs, me):
    t, inputs = step_inputs()
    other_t, other = step_inputs(vx=30.0, swa=-0.3, t_end=1.0)
    for model in (cs, me):
        first = model.simulate(t, inputs)
        model.simulate(other_t, other)
        again = model.simulate(t, inputs)
        for sig in first:
            assert np.array_equal(first[sig], again[sig])


def test_parameters_are_applied_every_run(fmu_path):
    t, inputs = step_inputs(vx=20.0, t_end=4.0)
    with FmuModel(make_spec(fmu_path, parameters={"steering_ratio": 8.0, "m": 1500})) as model:
        r8 = model.simulate(t, inputs)["yaw_rate"][-1]
        r8_again = model.simulate(t, inputs)["yaw_rate"][-1]
    p = ref.params(steering_ratio=8.0, m=1500.0)
    expected = ref.steady_yaw_gain(20.0, p) * inputs["steering_wheel_angle"][-1] / 8.0
    assert r8 == pytest.approx(expected, rel=1e-6) and r8 == r8_again


def test_unit_scale_of_inputs_and_outputs(fmu_path, cs):
    """model value = SI / scale on the way in, SI = model value * scale on the way out."""
    t, inputs = step_inputs()
    base = cs.simulate(t, inputs)
    deg = math.pi / 180
    # pretend the model takes swa in deg; a steering ratio in deg/rad keeps the same car
    spec = make_spec(
        fmu_path,
        inputs=(mv("steering_wheel_angle", "swa", scale=deg, unit="deg"), mv("speed", "vx")),
        outputs=(mv("yaw_rate", "r", scale=2.0),),
        parameters={"steering_ratio": 16.0 / deg},
    )
    with FmuModel(spec) as model:
        out = model.simulate(t, inputs)
    assert set(out) == {"yaw_rate"}
    np.testing.assert_allclose(out["yaw_rate"], 2.0 * base["yaw_rate"], rtol=1e-12, atol=1e-15)


def test_close_removes_the_extracted_fmu(fmu_path):
    model = FmuModel(make_spec(fmu_path))
    assert isinstance(model, ModelRunner)
    tmpdir = Path(model._tmpdir)
    assert (tmpdir / "binaries").is_dir()
    model.close()
    model.close()
    assert not tmpdir.exists()
    with pytest.raises(ModelError, match="closed"):
        model.simulate(*step_inputs())


def test_open_model_builds_a_missing_fmu_from_source(tmp_path):
    spec = make_spec(tmp_path / "build" / "st.fmu", fmu_source=SOURCE)
    with open_model(spec) as model:
        assert isinstance(model, FmuModel) and model.interface == "CoSimulation"
        out = model.simulate(*step_inputs(t_end=0.6))
    assert (tmp_path / "build" / "st.fmu").is_file()
    assert out["yaw_rate"][-1] > 0


def test_open_model_missing_fmu_without_source(tmp_path):
    with pytest.raises(ModelError) as err:
        open_model(make_spec(tmp_path / "nope.fmu"))
    assert "does not exist" in err.value.message and "fmu_build" in err.value.hint
    assert err.value.location == LOC


# ------------------------------------------------------------------------------------------
# errors: names, parameters, failures during a run -- never printed noise


def test_wrong_output_name_lists_the_outputs(fmu_path, capfd):
    spec = make_spec(fmu_path, outputs=(mv("yaw_rate", "yawrate"),))
    with pytest.raises(ModelError) as err:
        FmuModel(spec)
    assert err.value.message == (
        f"model.outputs.yaw_rate: the FMU {display_path(fmu_path)} has no variable 'yawrate'; "
        "its outputs are: r, ay, beta"
    )
    assert err.value.location == LOC
    assert capfd.readouterr() == ("", "")


def test_wrong_input_name_lists_the_inputs_and_suggests(fmu_path):
    spec = make_spec(fmu_path, inputs=(mv("steering_wheel_angle", "swa"), mv("speed", "v_x")))
    with pytest.raises(ModelError) as err:
        FmuModel(spec)
    assert "model.inputs.speed" in err.value.message and "no variable 'v_x'" in err.value.message
    assert err.value.message.endswith("its inputs are: swa, vx")
    assert "'vx'" in err.value.hint


def test_wrong_parameter_name_lists_the_parameters(fmu_path):
    with pytest.raises(ModelError) as err:
        FmuModel(make_spec(fmu_path, parameters={"mass": 1200.0}))
    assert err.value.message.startswith("model.parameters.mass: the FMU")
    assert "its parameters are: m, Iz, lf, lr, cf, cr, steering_ratio" in err.value.message


@pytest.mark.parametrize("name, what", [("r", "an output"), ("swa", "an input"), ("der(r)", "a local")])
def test_parameter_that_is_not_a_parameter(fmu_path, name, what):
    with pytest.raises(ModelError) as err:
        FmuModel(make_spec(fmu_path, parameters={name: 1.0}))
    assert f"'{name}' in the FMU {display_path(fmu_path)} is {what}, not a parameter" in err.value.message


def test_input_that_is_an_output(fmu_path):
    with pytest.raises(ModelError, match="'ay' in the FMU .* is an output, not an input"):
        FmuModel(make_spec(fmu_path, inputs=(mv("steering_wheel_angle", "swa"), mv("speed", "ay"))))


def test_undriven_input_is_an_error_unless_allowed(fmu_path):
    spec = make_spec(fmu_path, inputs=(mv("steering_wheel_angle", "swa"),))
    with pytest.raises(ModelError, match="inputs that the spec does not drive: vx"):
        FmuModel(spec)
    t, inputs = step_inputs(vx=20.0)  # vx keeps its start value, 20 m/s
    with FmuModel(spec, allow_unconnected_inputs=True) as model:
        assert model.unconnected_inputs == ("vx",)
        out = model.simulate(t, {"steering_wheel_angle": inputs["steering_wheel_angle"]})
    truth = ref.lsim_reference(t, inputs["steering_wheel_angle"], 20.0, ref.params())["r"]
    np.testing.assert_allclose(out["yaw_rate"], truth, atol=1e-6)


def test_missing_input_signal(cs):
    t, inputs = step_inputs()
    with pytest.raises(ModelError, match="needs the input signal 'speed'"):
        cs.simulate(t, {"steering_wheel_angle": inputs["steering_wheel_angle"]})


def test_invalid_parameter_value_fails_at_initialization(fmu_path, capfd):
    with FmuModel(make_spec(fmu_path, parameters={"m": -1.0})) as model:
        with pytest.raises(ModelError) as err:
            model.simulate(*step_inputs())
    assert "failed at t = 0 s: fmi2ExitInitializationMode returned fmi2Error" in err.value.message
    assert "parameter m = -1 must be > 0" in err.value.message
    assert "model.parameters" in err.value.hint
    assert capfd.readouterr() == ("", "")


@pytest.mark.parametrize("interface, solver", [("co-simulation", None), ("model-exchange", "rk4"),
                                               ("model-exchange", "cvode")])
def test_error_during_the_run_names_the_time_and_the_instance_recovers(fmu_path, interface, solver, capfd):
    t, inputs = step_inputs()  # the steering ramp starts at 0.5 s
    options = {"solver": solver} if solver else {}
    with FmuModel(make_spec(fmu_path, parameters={"cf": 1e308}), interface=interface, **options) as model:
        with pytest.raises(ModelError) as err:
            model.simulate(t, inputs)  # cf * slip angle overflows as soon as the wheel turns
        message = err.value.message
        if interface == "co-simulation":
            assert "failed at t = 0.5 s: fmi2DoStep returned fmi2Error" in message
            assert "state became non-finite" in message  # the FMU's own log message
        elif solver == "rk4":
            assert message.startswith("model.outputs.yaw_rate: the FMU")
            assert "for 'r' at t = 0.51 s" in message
        else:  # CVode's Jacobian already blows up at t = 0: the stiffness is ~cf/(m vx) = 1e303
            assert "failed at t = 0 s: the CVode solver failed: At t = " in message
        assert err.value.hint
        # the next run starts clean (reset after the error)
        if solver == "cvode":  # fails for any input: the same failure again, nothing left over
            with pytest.raises(ModelError) as again:
                model.simulate(t, inputs)
            assert again.value.message == message
        else:
            out = model.simulate(t, dict(inputs, steering_wheel_angle=np.zeros_like(t)))
            assert np.all(out["yaw_rate"] == 0)
    assert capfd.readouterr() == ("", "")


def test_log_messages_go_to_the_model_that_logged(fmu_path):
    """FMPy's native logger proxy is process-wide; each runner still gets its own messages."""
    t, inputs = step_inputs(t_end=1.0)
    with FmuModel(make_spec(fmu_path, parameters={"m": -1.0})) as first, \
            FmuModel(make_spec(fmu_path, parameters={"Iz": -2.0})) as second:
        with pytest.raises(ModelError, match="parameter m = -1 must be > 0"):
            first.simulate(t, inputs)
        with pytest.raises(ModelError, match="parameter Iz = -2 must be > 0"):
            second.simulate(t, inputs)
        with pytest.raises(ModelError) as err:
            first.simulate(t, inputs)
        assert "Iz" not in err.value.message


def test_not_an_fmu(tmp_path):
    junk = tmp_path / "junk.fmu"
    junk.write_text("not a zip")
    with pytest.raises(ModelError, match="cannot read the FMU"):
        FmuModel(make_spec(junk))


def test_interface_from_the_spec(fmu_path):
    with FmuModel(make_spec(fmu_path, interface="model-exchange")) as model:
        assert model.interface == "ModelExchange"
    with FmuModel(make_spec(fmu_path, interface="model-exchange"), interface="co-simulation") as model:
        assert model.interface == "CoSimulation"


def test_unknown_interface(fmu_path):
    with pytest.raises(ModelError, match="unknown FMU interface"):
        FmuModel(make_spec(fmu_path), interface="hybrid")


# ------------------------------------------------------------------------------------------
# check_model_description: the name checks of FmuModel, shared with `vdspec check`


def test_check_model_description_gives_the_runner_messages(fmu_path):
    from vdspec.models.fmu import check_model_description

    spec = make_spec(fmu_path, outputs=(mv("yaw_rate", "yawrate"),))
    md = read_model_description(str(fmu_path))
    (problem,) = check_model_description(md, spec)
    with pytest.raises(ModelError) as err:
        FmuModel(spec)
    assert problem.key == "model.outputs.yaw_rate"
    assert (problem.message, problem.location, problem.hint) == (err.value.message, err.value.location,
                                                                 err.value.hint)


def test_check_model_description_reports_every_problem(fmu_path):
    from vdspec.models.fmu import check_model_description

    spec = make_spec(fmu_path, inputs=(mv("steering_wheel_angle", "swa"),),
                     outputs=(mv("yaw_rate", "r"), mv("lateral_acceleration", "der(r)"), mv("speed", "x")),
                     parameters={"mass": 1.0, "r": 2.0, "m": 1450.0})
    # the source folder's description: what vdspec check reads when fmu_source is given
    md = read_model_description(str(SOURCE / "modelDescription.xml"))
    problems = check_model_description(md, spec, "st.fmu")
    assert [p.key for p in problems] == ["model.inputs", "model.outputs.speed", "model.parameters.mass",
                                         "model.parameters.r"]
    assert problems[0].message == ("model.inputs: the FMU st.fmu has inputs that the spec does not drive: vx; "
                                   "its inputs are: swa, vx")
    assert problems[1].message == ("model.outputs.speed: the FMU st.fmu has no variable 'x'; "
                                   "its outputs are: r, ay, beta")
    assert problems[3].message.startswith("model.parameters.r: 'r' in the FMU st.fmu is an output, not a parameter")
    assert all(p.location == LOC for p in problems)
    assert check_model_description(md, spec, "st.fmu", allow_unconnected_inputs=True)[0].key == "model.outputs.speed"


def test_check_model_description_interface(fmu_path):
    from vdspec.models.fmu import check_model_description

    md = read_model_description(str(fmu_path))
    assert check_model_description(md, make_spec(fmu_path), interface="model-exchange") == []
    (problem,) = check_model_description(md, make_spec(fmu_path), interface="hybrid")
    assert (problem.key, problem.message) == ("model.interface", "unknown FMU interface 'hybrid'")
