"""Semantic checks: ids, links and V-model coverage, catalog, signals, runs and channels.

Every test asserts the message text and the file:line:col of the problem.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from vdspec.errors import Location, Problem, SpecError
from vdspec.spec import check_spec, load_spec

SPECS = Path(__file__).parent / "specs"
VALID = (SPECS / "valid.yaml").read_text()


def make_spec(tmp_path: Path, text: str) -> Path:
    shutil.copytree(SPECS / "data", tmp_path / "data")
    shutil.copytree(SPECS / "models", tmp_path / "models")
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    return path


def mutate(old: str, new: str, text: str = VALID) -> str:
    assert text.count(old) == 1, f"fixture text {old!r} must occur exactly once"
    return text.replace(old, new)


def where(text: str, needle: str, nth: int = 1) -> tuple[int, int]:
    pos = -1
    for _ in range(nth):
        pos = text.index(needle, pos + 1)
    return text.count("\n", 0, pos) + 1, pos - (text.rfind("\n", 0, pos) + 1) + 1


def errors(problems: list[Problem]) -> list[Problem]:
    return [p for p in problems if p.severity == "error"]


def one_error(path: Path) -> Problem:
    found = errors(check_spec(path))
    assert len(found) == 1, "\n".join(str(p) for p in found)
    return found[0]


def assert_at(problem: Problem, path: Path, text: str, needle: str, nth: int = 1, shift: int = 0):
    line, column = where(text, needle, nth)
    assert problem.location == Location(str(path), line, column + shift), str(problem)


def by_message(problems: list[Problem], fragment: str) -> Problem:
    matches = [p for p in problems if fragment in p.message]
    assert len(matches) == 1, "\n".join(str(p) for p in problems)
    return matches[0]


# --------------------------------------------------------------------------------------------
# ids and links


def test_dangling_verifies_link(tmp_path):
    text = mutate("verifies: [REQ-2]", "verifies: [REQ-22]")
    path = make_spec(tmp_path, text)
    problems = errors(check_spec(path))
    p = by_message(problems, "dangling link")
    assert_at(p, path, text, "REQ-22")
    assert p.message == "maneuvers[0].criteria[1].verifies[0]: dangling link: no requirement 'REQ-22'"
    assert p.hint == "did you mean 'REQ-2'? requirements: REQ-1, REQ-2, REQ-3, REQ-4, REQ-7"
    # REQ-2 lost its only criterion
    assert by_message(problems, "requirement REQ-2 is verified by no criterion")


def test_dangling_derived_from_link(tmp_path):
    text = mutate("    title: Rise time\n    derived_from: [RE-1]", "    title: Rise time\n    derived_from: [RE-2]")
    path = make_spec(tmp_path, text)
    problems = check_spec(path)
    p = by_message(errors(problems), "dangling link")
    assert_at(p, path, text, "RE-2")
    assert p.message == "requirements[1].derived_from[0]: dangling link: no real event 'RE-2'"
    assert p.hint == "did you mean 'RE-1'? real events: RE-1"


def test_verifies_a_real_event(tmp_path):
    text = mutate("verifies: [REQ-4]", "verifies: [RE-1]")
    path = make_spec(tmp_path, text)
    p = by_message(errors(check_spec(path)), "which is a real event")
    assert_at(p, path, text, "RE-1]", nth=1 + VALID.count("RE-1]"))
    assert p.message == ("maneuvers[0].criteria[3].verifies[0]: verifies names 'RE-1', which is a real "
                         "event, not a requirement")


def test_duplicate_id(tmp_path):
    text = mutate("id: REQ-3", "id: REQ-2").replace("verifies: [REQ-3]", "verifies: [REQ-2]")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "id: REQ-2", nth=2, shift=len("id: "))
    line, column = where(text, "id: REQ-2")
    first = Location(str(path), line, column + len("id: "))
    assert p.message == f"requirements[2].id: duplicate id 'REQ-2': already used by a requirement at {first}"
    assert p.hint == ("every real event, requirement, maneuver and criterion needs its own id, "
                      "e.g. REQ-3")


def test_duplicate_id_across_kinds(tmp_path):
    text = mutate("id: C-EDZ", "id: STEP-70")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "STEP-70", nth=2)
    assert "duplicate id 'STEP-70': already used by a maneuver at" in p.message


def test_invalid_id(tmp_path):
    text = mutate("id: C-GAIN", "id: C GAIN")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "C GAIN")
    assert p.message.startswith("maneuvers[0].criteria[0].id: 'C GAIN' is not a valid id")


def test_requirement_with_no_criterion(tmp_path):
    text = mutate("verifies: [REQ-4]", "verifies: [REQ-3]")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "REQ-4")
    assert p.message == ("requirements[3]: requirement REQ-4 is verified by no criterion; add a "
                         "criterion with verifies: [REQ-4] or declare waived: <reason>")
    assert "verifies: [REQ-4]" in p.hint and "waived:" in p.hint


def test_criterion_with_no_requirement(tmp_path):
    text = mutate("        verifies: [REQ-4]\n", "")
    text = mutate("    title: Yaw rate inside the experimental data zone\n",
                  "    title: Yaw rate inside the experimental data zone\n    waived: later\n", text)
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "C-EDZ")
    assert p.message == ("maneuvers[0].criteria[3]: criterion C-EDZ verifies no requirement; every "
                         "test must trace back to at least one requirement")
    assert p.hint == "add verifies: [REQ-1]"


def test_criterion_with_empty_verifies(tmp_path):
    text = mutate("verifies: [REQ-4]", "verifies: [REQ-4]\n")
    text = mutate("verifies: [REQ-3]", "verifies: []", text)
    text = mutate("    title: Overshoot\n", "    title: Overshoot\n    waived: later\n", text)
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert p.message.startswith("maneuvers[0].criteria[2]: criterion C-OVERSHOOT verifies no requirement")


def test_waived_requirement_is_accepted(tmp_path):
    # REQ-7 in the fixture is waived and verified by nothing: no problem at all
    assert check_spec(SPECS / "valid.yaml") == []
    # a waiver must give its reason
    text = mutate("waived: Roll dynamics are not modelled in this release.", "waived: yes")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "yes")
    assert p.message == "requirements[4].waived: expected the reason of the waiver as a text, got the boolean true"


def test_waived_and_verified_is_a_warning(tmp_path):
    text = mutate("verifies: [REQ-4]", "verifies: [REQ-4, REQ-7]")
    path = make_spec(tmp_path, text)
    (p,) = check_spec(path)
    assert p.severity == "warning"
    assert_at(p, path, text, "Roll dynamics are not modelled")
    assert p.message.startswith("requirements[4].waived: requirement REQ-7 is waived but verified by C-EDZ")


def test_requirement_without_real_event_is_a_warning(tmp_path):
    text = mutate("    title: Rise time\n    derived_from: [RE-1]\n", "    title: Rise time\n")
    path = make_spec(tmp_path, text)
    (p,) = check_spec(path)
    assert p.severity == "warning"
    assert_at(p, path, text, "REQ-2")
    assert p.message.startswith("requirements[1]: requirement REQ-2 derives from no real event")
    load_spec(path)  # a warning does not stop loading


def test_problems_sorted_by_location(tmp_path):
    text = mutate("verifies: [REQ-2]", "verifies: [REQ-22]")
    text = mutate("confidence: 0.95", "confidence: 2", text)
    path = make_spec(tmp_path, text)
    problems = check_spec(path)
    lines = [p.location.line for p in problems]
    assert lines == sorted(lines) and len(problems) == 3
    with pytest.raises(SpecError) as exc:
        load_spec(path)
    assert len(exc.value.problems) == 3


# --------------------------------------------------------------------------------------------
# catalog, metrics, signals


def test_planned_maneuver_type(tmp_path):
    text = mutate("type: iso7401-step", "type: iso7401-sine-sweep")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "iso7401-sine-sweep")
    assert p.message == ("maneuvers[0].type: maneuver type 'iso7401-sine-sweep' is in the catalog but "
                         "has no analysis yet")
    assert p.hint.startswith("implemented types: iso7401-step")


def test_unknown_maneuver_type(tmp_path):
    text = mutate("type: iso7401-step", "type: iso7401-stp")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "iso7401-stp")
    assert p.message == "maneuvers[0].type: unknown maneuver type 'iso7401-stp'"
    assert p.hint.startswith("did you mean 'iso7401-step'")
    assert "implemented types: iso7401-step; planned (in the catalog, no analysis yet): " in p.hint


def test_metric_not_available_for_the_type(tmp_path):
    text = mutate("metric: rise_time", "metric: rise_tme")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "rise_tme")
    assert p.message == ("maneuvers[0].criteria[1].metric: metric 'rise_tme' is not available for "
                         "maneuver type 'iso7401-step'")
    assert p.hint.startswith("did you mean 'rise_time'")
    assert "available metrics: steady_state_gain, response_time, rise_time" in p.hint


def test_unknown_metric_option(tmp_path):
    text = mutate("{low: 20 %, high: 80 %}", "{lo: 20 %, high: 80 %}")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "lo:")
    assert p.message == "maneuvers[0].criteria[1].options.lo: unknown option 'lo' of metric rise_time"
    assert p.hint == "did you mean 'low'? options of rise_time: low, high"


def test_rise_time_thresholds_ordered(tmp_path):
    text = mutate("{low: 20 %, high: 80 %}", "{low: 90 %, high: 80 %}")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "{low: 90 %")
    assert p.message == "maneuvers[0].criteria[1].options: options.low (0.9) must be below options.high (0.8)"


def test_unknown_analysis_setting(tmp_path):
    text = mutate("steady_state: {window: 500 ms", "steady_state: {windw: 500 ms")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "windw")
    assert p.message == "maneuvers[0].analysis.steady_state.windw: unknown analysis setting 'windw'"
    assert p.hint == "did you mean 'window'? settings of this maneuver type: window, increment, confidence"


def test_analysis_window_ordered(tmp_path):
    text = mutate("window: [-0.5 s, 3 s]", "window: [3 s, -0.5 s]")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "[3 s, -0.5 s]")
    assert p.message == ("maneuvers[0].analysis.window: the window must be [start, end] with start < "
                         "end, got [3 s, -0.5 s]")


def test_exclude_window_ordered(tmp_path):
    text = mutate("exclude: [-0.1 s, 0.8 s]", "exclude: [0.8 s, -0.1 s]")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "[0.8 s, -0.1 s]")
    assert p.message == ("maneuvers[0].criteria[3].exclude: the exclude window must be [start, end] "
                         "with start < end, got [0.8 s, -0.1 s]")
    assert p.hint == "e.g. exclude: [-0.1 s, 0.8 s]"


def test_exclude_only_for_edz(tmp_path):
    text = mutate("metric: overshoot_ratio\n", "metric: overshoot_ratio\n        exclude: [0 s, 1 s]\n")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "[0 s, 1 s]")
    assert p.message == "maneuvers[0].criteria[2].exclude: exclude applies only to metric edz"


def test_absolute_allowance_for_signals_of_different_dimensions(tmp_path):
    text = mutate("        allowance: 5 %", "        allowance: 0.1 1/s")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "0.1 1/s")
    assert p.message == ("maneuvers[0].criteria[0].allowance: an absolute allowance '0.1 1/s' cannot "
                         "apply to signals of different dimensions (yaw_rate: 1/time, "
                         "lateral_acceleration: length/(angle*time^2))")


def test_absolute_allowance_of_the_wrong_dimension(tmp_path):
    text = mutate("allowance: 0.5 deg/s", "allowance: 0.5 m/s^2")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "0.5 m/s^2")
    assert p.message == ("maneuvers[0].criteria[3].allowance: expected a unit of angle/time (e.g. deg/s, "
                         "rad/s), got 'm/s^2' (length/time^2) in '0.5 m/s^2'")


def test_unknown_comparison(tmp_path):
    text = mutate("compare: [average_of_metrics]", "compare: [average_of_metric]")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "average_of_metric]")
    assert p.message == "maneuvers[0].criteria[2].compare[0]: unknown comparison 'average_of_metric'"
    assert p.hint.startswith("did you mean 'average_of_metrics'?")


def test_unknown_signal_in_criterion(tmp_path):
    text = mutate("signals: [yaw_rate]\n        compare", "signals: [yaw_rte]\n        compare")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "yaw_rte")
    assert p.message == "maneuvers[0].criteria[2].signals[0]: unknown signal 'yaw_rte'"
    assert p.hint.startswith("did you mean 'yaw_rate'? signals: time, steering_wheel_angle")


def test_signal_not_mapped_and_not_a_model_output(tmp_path):
    text = mutate("signals: [yaw_rate]\n        compare", "signals: [side_slip_angle]\n        compare")
    path = make_spec(tmp_path, text)
    found = errors(check_spec(path))
    assert len(found) == 2
    unmapped = by_message(found, "is not mapped in the channels")
    assert_at(unmapped, path, text, "side_slip_angle")
    assert unmapped.message == ("maneuvers[0].criteria[2].signals[0]: signal 'side_slip_angle' is not "
                                "mapped in the channels of maneuver STEP-70")
    not_output = by_message(found, "is not an output of the model")
    assert_at(not_output, path, text, "side_slip_angle")


def test_model_input_must_be_measured(tmp_path):
    text = mutate("      speed: {column: vx, unit: km/h}\n", "")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "channels:")
    assert p.message == ("maneuvers[0].channels: the model input 'speed' is not mapped in the channels of "
                         "maneuver STEP-70; the measured input drives the simulation (trace-driven)")


def test_required_channel_of_the_type(tmp_path):
    text = mutate("      steering_wheel_angle: {column: SWA, unit: deg}\n", "")
    path = make_spec(tmp_path, text)
    found = errors(check_spec(path))
    p = by_message(found, "has no channel for 'steering_wheel_angle'")
    assert_at(p, path, text, "channels:")
    assert p.message == ("maneuvers[0].channels: maneuver STEP-70 has no channel for "
                         "'steering_wheel_angle', which maneuver type iso7401-step needs")


def test_unknown_channel_signal(tmp_path):
    text = mutate("speed: {column: vx, unit: km/h}\n    analysis", "sped: {column: vx, unit: km/h}\n    analysis")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "sped")
    assert p.message == "maneuvers[0].channels.sped: unknown signal 'sped'"
    assert p.hint.startswith("did you mean 'speed'?")


# --------------------------------------------------------------------------------------------
# runs and channels in the files


def test_fewer_than_two_runs(tmp_path):
    text = mutate("run*.csv", "run01.csv")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "data/step_70kph/run01.csv")
    assert p.message == ("maneuvers[0].runs: 'data/step_70kph/run01.csv' matched 1 run; a confidence "
                         "interval needs at least 2 repeated runs")


def _require_channel_names():
    readers = pytest.importorskip("vdspec.data.readers")
    if not hasattr(readers, "channel_names"):
        pytest.skip("vdspec.data.readers.channel_names does not exist yet")


def test_channel_not_in_the_run_files(tmp_path):
    _require_channel_names()
    text = mutate("{column: YawRate", "{column: YawRat")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "YawRat,")
    assert p.message == ("maneuvers[0].channels.yaw_rate.column: column 'YawRat' not found in 3 of 3 runs "
                         "(run01.csv, run02.csv, run03.csv)")
    assert p.hint == "did you mean 'YawRate'? columns in the file: t, SWA, YawRate, Ay, vx"


def test_channel_missing_in_one_run(tmp_path):
    _require_channel_names()
    path = make_spec(tmp_path, VALID)
    run = tmp_path / "data" / "step_70kph" / "run02.csv"
    run.write_text(run.read_text().replace("t,SWA,YawRate,Ay,vx", "t,SWA,Yaw,Ay,vx", 1))
    p = one_error(path)
    assert_at(p, path, VALID, "YawRate")
    assert p.message == "maneuvers[0].channels.yaw_rate.column: column 'YawRate' not found in run02.csv"


def test_own_time_column_not_in_the_files(tmp_path):
    _require_channel_names()
    text = mutate("{column: YawRate, unit: deg/s}", "{column: YawRate, unit: deg/s, time: t_yaw}")
    path = make_spec(tmp_path, text)
    p = one_error(path)
    assert_at(p, path, text, "t_yaw")
    assert p.message.startswith("maneuvers[0].channels.yaw_rate.time: time column 't_yaw' not found in 3 of 3 runs")


def test_unreadable_run_file(tmp_path):
    _require_channel_names()
    text = mutate("run*.csv", "run*")
    path = make_spec(tmp_path, text)
    (tmp_path / "data" / "step_70kph" / "run04.bin").write_bytes(b"\x00\x01 not a measurement")
    p = one_error(path)
    assert_at(p, path, text, "data/step_70kph/run*")
    assert p.message.startswith("maneuvers[0].runs: cannot read run run04.bin: ")


def test_every_problem_of_a_broken_document(tmp_path):
    """One document with many mistakes reports all of them, each at its own place."""
    text = VALID
    for old, new in [("type: iso7401-step", "type: iso7401-stp"),
                     ("verifies: [REQ-2]", "verifies: [REQ-9]"),
                     ("{column: YawRate, unit: deg/s}", "{column: YawRate, unit: deg}"),
                     ("run*.csv", "none*.csv")]:
        text = mutate(old, new, text)
    path = make_spec(tmp_path, text)
    messages = [p.message for p in errors(check_spec(path))]
    assert any("unknown maneuver type 'iso7401-stp'" in m for m in messages)
    assert any("no requirement 'REQ-9'" in m for m in messages)
    assert any("channels.yaw_rate.unit: expected a unit of angle/time" in m for m in messages)
    assert any("matches no file" in m for m in messages)
    assert any("requirement REQ-2 is verified by no criterion" in m for m in messages)
