"""`vdspec init DIR --maneuver TYPE` (vdspec/project.py): a project that checks and runs, for
every implemented type; and the same from a wheel installed into a new venv outside the repo."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import jsonschema
import pytest
import yaml

from vdspec.cli import main
from vdspec.plugins import registered
from vdspec.schema import document_schema

ROOT = Path(__file__).resolve().parents[1]
TYPES = sorted(t for t, p in registered().items() if p.example() is not None)


def test_every_bundled_type_has_an_example_project():
    assert set(TYPES) >= {"iso7401-step", "iso7401-sine-sweep", "iso7401-random-steer",
                          "iso3888-1-double-lane-change"}


@pytest.mark.parametrize("maneuver_type", TYPES)
def test_init_writes_a_project_that_checks_and_runs(tmp_path, capsys, monkeypatch, maneuver_type):
    folder = tmp_path / "proj"
    assert main(["init", str(folder), "--maneuver", maneuver_type]) == 0
    spec = folder / "requirements" / f"{maneuver_type}.yaml"
    assert f"cd {folder} && vdspec check requirements/{maneuver_type}.yaml && vdspec run" in capsys.readouterr().out
    text = spec.read_text()
    assert "REPLACE" in text and (folder / "models" / "model.py").read_text().count("REPLACE") >= 1
    jsonschema.validate(yaml.safe_load(text), document_schema())  # the schema it names accepts it
    assert (folder / "schema" / "vdspec.schema.json").is_file()
    monkeypatch.chdir(folder)
    assert main(["check", str(spec)]) == 0
    status = main(["run", str(spec), "--json", "r.json", "--html", "r.html", "--executor", "serial"])
    doc = json.loads((folder / "r.json").read_text())
    assert status in (0, 1, 4) and doc["summary"]["errors"] == 0, \
        [c["message"] for m in doc["maneuvers"] for c in m["checks"] if c["verdict"] == "ERROR"]
    assert doc["summary"]["checks"] >= 2
    (run,) = {len(m["runs"]) for m in doc["maneuvers"]}
    assert run == registered()[maneuver_type].example().runs


def test_init_is_deterministic_and_does_not_overwrite(tmp_path, capsys):
    assert main(["init", str(tmp_path / "a"), "--maneuver", "iso7401-step"]) == 0
    assert main(["init", str(tmp_path / "b"), "--maneuver", "iso7401-step"]) == 0
    for name in ("requirements/iso7401-step.yaml", "data/iso7401-step/run03.csv", "models/model.py"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    capsys.readouterr()
    assert main(["init", str(tmp_path / "a"), "--maneuver", "iso7401-step"]) == 2
    err = capsys.readouterr().err
    assert "exists; vdspec init does not overwrite a project" in err and "Traceback" not in err


@pytest.mark.parametrize("maneuver_type, message", [
    ("iso7975-braking-in-a-turn", "has no example project (it is planned: no plug-in implements it)"),
    ("iso7401-stp", "unknown maneuver type 'iso7401-stp'"),
])
def test_init_of_a_type_without_a_plugin_says_which_have_one(tmp_path, capsys, maneuver_type, message):
    assert main(["init", str(tmp_path / "p"), "--maneuver", maneuver_type]) == 2
    err = capsys.readouterr().err
    assert message in err and "iso7401-step" in err and "Traceback" not in err
    assert not (tmp_path / "p").exists()


def test_the_wheel_installed_into_a_new_venv_runs_init_and_run_outside_the_repo(tmp_path):
    """The wheel carries the plug-ins (entry points), their templates and pages, the catalog
    and the schema code. The new venv gets vdspec only from the wheel; its dependencies come
    from this venv's site-packages through a .pth line (no index needed; .pth files in that
    folder, such as the editable install's, are not processed)."""
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(wheels), str(ROOT)], check=True, capture_output=True, timeout=300)
    (wheel,) = wheels.glob("vdspec-*.whl")
    import zipfile

    names = zipfile.ZipFile(wheel).namelist()
    assert "vdspec/py.typed" in names and "vdspec/_catalog/iso7401-step.yaml" in names
    assert "vdspec/maneuvers/lane_change/report.html.j2" in names
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([python, "-m", "pip", "install", "--quiet", "--no-deps", str(wheel)], check=True,
                   capture_output=True, timeout=300)
    work = tmp_path / "outside"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def run(*args):
        return subprocess.run([str(venv / "bin" / "vdspec"), *args], cwd=work, env=env, capture_output=True,
                              text=True, timeout=600)

    where = subprocess.run([python, "-c", "import vdspec; print(vdspec.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout.strip()
    assert where.startswith(str(site)), where  # the wheel's copy, not the repository
    proc = run("maneuvers")
    assert proc.returncode == 0 and proc.stdout.count("implemented") >= 4, proc.stdout + proc.stderr
    for t in ("iso7401-step", "iso3888-1-double-lane-change"):
        proc = run("init", t, "--maneuver", t)
        assert proc.returncode == 0, proc.stderr
        spec = f"{t}/requirements/{t}.yaml"
        proc = run("check", spec)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        proc = run("run", spec, "--json", f"{t}.json", "--html", f"{t}.html")
        assert proc.returncode in (0, 1, 4), proc.stdout + proc.stderr
        assert json.loads((work / f"{t}.json").read_text())["summary"]["errors"] == 0
        html = (work / f"{t}.html").read_text()
        assert t in html and "<svg" in html
    assert "Double lane change" in html and "Conditional validity range" in html  # the plug-in's own section
    proc = run("schema")
    assert proc.returncode == 0 and json.loads(proc.stdout)["title"].startswith("vdspec")
