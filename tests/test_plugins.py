"""Maneuver plug-ins (vdspec.plugins, docs/plugins.md): the bundled ones are found through the
entry-point group like any other, declare what the catalog says, and the core names no type; a
third-party plug-in installed from a folder is used by a spec; a broken one is named."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
import synthetic  # noqa: E402

from vdspec.catalog import load_catalog  # noqa: E402
from vdspec.plugins import ManeuverPlugin, registered  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BUNDLED = {"iso7401-step", "iso7401-sine-sweep", "iso7401-random-steer", "iso3888-1-double-lane-change",
           "iso4138-steady-state-circular", "fmvss126-sine-with-dwell"}


def _leaves(tree: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in tree.items():
        out += _leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [f"{prefix}{k}"]
    return out


def test_the_bundled_types_are_registered_through_the_entry_point_group():
    from importlib.metadata import entry_points

    names = {ep.name for ep in entry_points(group="vdspec.maneuvers") if ep.dist.name == "vdspec"}
    assert names == BUNDLED
    plugins = registered()
    assert BUNDLED <= set(plugins)
    catalog = load_catalog()
    for t in BUNDLED:
        assert isinstance(plugins[t], ManeuverPlugin) and plugins[t].type == t
        assert catalog[t].implemented and catalog[t].status == "implemented"
    assert not catalog["iso7975-braking-in-a-turn"].implemented  # planned: no plug-in


@pytest.mark.parametrize("maneuver_type", sorted(BUNDLED))
def test_a_plugin_declares_every_setting_of_its_catalog_entry_and_implements_its_metrics(maneuver_type):
    plugin, entry = registered()[maneuver_type], load_catalog()[maneuver_type]
    declared = [s.name for s in plugin.settings]
    assert sorted(declared) == sorted(_leaves(dict(entry.defaults_text)))
    assert len(set(declared)) == len(declared) and all(s.doc for s in plugin.settings)
    for s in plugin.settings:  # a choice's default is one of its choices
        if s.choices:
            value = entry.defaults
            for key in s.name.split("."):
                value = value[key]
            assert value in s.choices, s.name
    assert set(plugin.metrics()) <= set(entry.metrics)
    assert plugin.docs is not None and plugin.docs.is_file()


def test_the_core_names_no_maneuver_type():
    """Outside vdspec/maneuvers/ no source names a catalog type or a bundled plug-in package."""
    names = set(load_catalog()) | {"step_steer", "sine_sweep", "random_steer", "lane_change",
                                   "steady_state_circular", "sine_with_dwell"}
    pattern = re.compile("|".join(re.escape(n) for n in sorted(names)))
    hits = []
    for path in sorted((ROOT / "vdspec").rglob("*")):
        if path.suffix not in (".py", ".j2", ".css", ".js") or "maneuvers" in path.relative_to(ROOT / "vdspec").parts:
            continue
        for no, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{no}: {line.strip()}")
    assert hits == []


SPEC = """\
vdspec: 1
project: {name: Hold test, purpose: A third-party maneuver in a spec}
real_events:
  - {id: RE-1, title: Steady cornering}
requirements:
  - {id: REQ-1, title: Steady gains, derived_from: [RE-1]}
model:
  python: model.py:simulate
  inputs:
    steering_wheel_angle: swa
    speed: {variable: vx, unit: m/s}
  outputs: {yaw_rate: r, lateral_acceleration: ay}
  parameters: @PARAMS@
maneuvers:
  - id: HOLD-70
    type: acme-steady-hold
    runs: runs/run*.csv
    channels:
      time: {column: t, unit: s}
      steering_wheel_angle: {column: SWA, unit: deg}
      yaw_rate: {column: YawRate, unit: deg/s}
      lateral_acceleration: {column: Ay, unit: m/s^2}
      speed: {column: vx, unit: km/h}
    analysis: {hold: [4 s, 7.5 s]}
    criteria:
      - id: C-HOLD
        verifies: [REQ-1]
        metric: hold_gain
        signals: [yaw_rate, lateral_acceleration]
        allowance: 5 %
"""


def _install_example_plugin(target: Path) -> None:
    """pip-install examples/plugin-steady-hold into ``target`` (a folder on PYTHONPATH)."""
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                           "--no-build-isolation", "--target", str(target),
                           str(ROOT / "examples" / "plugin-steady-hold")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def _vdspec(args: list[str], cwd: Path, site: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([sys.executable, "-m", "vdspec.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def plugin_site(tmp_path_factory) -> Path:
    site = tmp_path_factory.mktemp("site")
    _install_example_plugin(site)
    return site


def _hold_project(folder: Path, params: dict) -> Path:
    synthetic.write_runs(folder / "runs", n_runs=5)
    (folder / "model.py").write_text(synthetic.MODEL_PY)
    flow = "{" + ", ".join(f"{k}: {v!r}" for k, v in params.items()) + "}"
    spec = folder / "spec.yaml"
    spec.write_text(SPEC.replace("@PARAMS@", flow))
    return spec


def test_a_third_party_plugin_installed_from_a_folder_is_used_by_a_spec(plugin_site, tmp_path):
    assert (plugin_site / "acme_hold" / "acme-steady-hold.yaml").is_file()  # package data installed
    good = _hold_project(tmp_path / "good", synthetic.TRUE)
    proc = _vdspec(["check", "spec.yaml"], good.parent, plugin_site)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = _vdspec(["run", "spec.yaml", "--json", "r.json", "--html", "r.html"], good.parent, plugin_site)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    doc = json.loads((good.parent / "r.json").read_text())
    (m,) = doc["maneuvers"]
    assert m["type"] == "acme-steady-hold" and m["standard"].startswith("ACME")
    assert {c["verdict"] for c in m["checks"]} == {"PASS"} and len(m["checks"]) == 4
    gain = m["average"]["experiment"]["yaw_rate"]["hold_gain"]
    assert gain == pytest.approx(synthetic.TRUE["K"], rel=0.03)  # the static gain K of the vehicle
    assert "acme-steady-hold" in (good.parent / "r.html").read_text()

    bad = _hold_project(tmp_path / "bad", {**synthetic.TRUE, "K": 0.36})  # 20 % too much gain
    proc = _vdspec(["run", "spec.yaml", "--json", "r.json", "--html", "r.html"], bad.parent, plugin_site)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    doc = json.loads((bad.parent / "r.json").read_text())
    assert {c["verdict"] for c in doc["maneuvers"][0]["checks"]} == {"FAIL"}


def test_a_third_party_plugins_settings_and_metrics_are_checked(plugin_site, tmp_path):
    spec = _hold_project(tmp_path, synthetic.TRUE)
    spec.write_text(spec.read_text().replace("analysis: {hold: [4 s, 7.5 s]}", "analysis: {hold: [6 s, 5 s], holf: 1}")
                    .replace("metric: hold_gain", "metric: hold_gian"))
    proc = _vdspec(["check", "spec.yaml"], tmp_path, plugin_site)
    assert proc.returncode == 2 and "Traceback" not in proc.stdout + proc.stderr
    out = proc.stdout
    assert "spec.yaml:24:" in out and "unknown analysis setting 'holf'" in out and "did you mean 'hold'" in out
    assert "the hold window [6 s, 5 s] must be [start, end]" in out
    assert "metric 'hold_gian' is not available" in out and "hold_gain" in out


def _fake_distribution(site: Path, name: str, entry_points: str) -> None:
    """An installed distribution as importlib.metadata sees it: a dist-info folder."""
    info = site / f"{name}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(textwrap.dedent(entry_points))


@pytest.mark.parametrize("module, entry, message", [
    ("raise ImportError('no module named acme_core')", "acme-broken = broken_mod:plugin",
     "cannot be imported: ImportError: no module named acme_core"),
    ("plugin = 42", "acme-broken = broken_mod:plugin", "is not a vdspec.plugins.ManeuverPlugin"),
    ("from vdspec.plugins import ManeuverPlugin\nclass P(ManeuverPlugin):\n    type = 'acme-other'\nplugin = P()",
     "acme-broken = broken_mod:plugin", "implements type 'acme-other'"),
    ("from vdspec.plugins import ManeuverPlugin\nclass P(ManeuverPlugin):\n    type = 'iso7401-step'\nplugin = P()",
     "iso7401-step = broken_mod:plugin", "'iso7401-step' is implemented by two installed packages"),
])
def test_a_broken_plugin_is_named_with_its_package_and_nothing_runs(tmp_path, module, entry, message):
    site = tmp_path / "site"
    site.mkdir()
    (site / "broken_mod.py").write_text(module + "\n")
    _fake_distribution(site, "acme-broken", f"[vdspec.maneuvers]\n{entry}\n")
    spec = synthetic.make_project(tmp_path / "p")
    proc = _vdspec(["check", str(spec)], tmp_path, site)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 2 and "Traceback" not in out, out
    assert message in out and "acme-broken" in out and "pip uninstall acme-broken" in out, out
    assert out.count("error:") == 1, out


def test_the_maneuver_reference_page_is_current():
    from vdspec.reference import maneuvers_markdown

    assert (ROOT / "docs" / "maneuvers.md").read_text(encoding="utf-8") == maneuvers_markdown(), \
        "regenerate it: .venv/bin/vdspec maneuvers --markdown > docs/maneuvers.md"


def test_vdspec_maneuvers_lists_the_catalog_with_its_plugins(capsys):
    from vdspec.cli import main

    assert main(["maneuvers"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(load_catalog())
    step = next(line for line in lines if " iso7401-step " in line)
    assert step.startswith("implemented") and "[vdspec.maneuvers.step_steer]" in step
    assert next(line for line in lines if " slalom " in line).startswith("planned")


BUGGY = '''
from pathlib import Path
from acme_hold import SteadyHold

class Buggy(SteadyHold):
    type = "acme-buggy"
    catalog_file = Path(__file__).with_name("acme-buggy.yaml")

    def analyse(self, spec, maneuver, simulator):
        return {}["runs"]   # a bug: KeyError

plugin = Buggy()
'''


def test_a_bug_in_a_plugins_analysis_errors_its_maneuver_and_exits_2(plugin_site, tmp_path):
    """An unexpected exception in a plug-in's analyse(): that maneuver's checks ERROR with the
    exception and where it happened; the report and JSON are written; exit 2 (not 1: no verdict)."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "buggy_mod.py").write_text(BUGGY)
    entry = (plugin_site / "acme_hold" / "acme-steady-hold.yaml").read_text()
    (site / "acme-buggy.yaml").write_text(entry.replace("type: acme-steady-hold", "type: acme-buggy"))
    _fake_distribution(site, "acme-buggy", "[vdspec.maneuvers]\nacme-buggy = buggy_mod:plugin\n")
    spec = _hold_project(tmp_path / "p", synthetic.TRUE)
    spec.write_text(spec.read_text().replace("type: acme-steady-hold", "type: acme-buggy"))
    env_site = Path(f"{site}{os.pathsep}{plugin_site}")
    proc = _vdspec(["run", "spec.yaml", "--json", "r.json", "--html", "r.html"], spec.parent, env_site)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 3 and "Traceback" not in out, out  # not evaluated
    doc = json.loads((spec.parent / "r.json").read_text())
    (m,) = doc["maneuvers"]
    assert m["error"].startswith("internal error in the analysis of maneuver type acme-buggy (plug-in buggy_mod): "
                                 "KeyError: 'runs' at ") and "buggy_mod.py" in m["error"]
    assert "bug in the plug-in" in m["error"] and {c["verdict"] for c in m["checks"]} == {"ERROR"}
    assert (spec.parent / "r.html").is_file()


@pytest.mark.parametrize("declare, message", [
    ("Setting('sample_time', 'grid'), Setting('hold', 'window'), Setting('order', 'filter order')",
     "declares order without a default in the catalog entry"),
    ("Setting('sample_time', 'grid')", "does not declare hold of the entry's defaults"),
])
def test_a_plugins_settings_must_match_its_catalog_defaults(plugin_site, tmp_path, declare, message):
    site = tmp_path / "site"
    site.mkdir()
    (site / "mismatch_mod.py").write_text(
        "from vdspec.plugins import Setting\nfrom acme_hold import SteadyHold\n"
        f"class P(SteadyHold):\n    settings = ({declare},)\nplugin = P()\n")
    _fake_distribution(site, "acme-mismatch", "[vdspec.maneuvers]\nacme-steady-hold = mismatch_mod:plugin\n")
    shutil.copytree(plugin_site / "acme_hold", site / "acme_hold")  # its module, not its distribution
    spec = _hold_project(tmp_path / "p", synthetic.TRUE)
    proc = _vdspec(["check", "spec.yaml"], spec.parent, site)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 2 and message in out and "Traceback" not in out, out
    assert "acme-steady-hold.yaml" in out  # located at the catalog entry
