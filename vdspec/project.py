"""``vdspec init DIR --maneuver TYPE``: a small project that checks and runs out of the box.

It writes a requirements document for one maneuver type, a Python model stub (a linear
single-track model: replace it with yours), its parameters, and a few synthetic runs made with
the stub (the plug-in's ``example()`` gives the steering and speed of each run; the "measured"
outputs are the stub's with slightly different tyre stiffnesses plus sensor noise, so that the
verdicts are not a foregone conclusion). Every file says what to replace.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from vdspec.errors import VdspecError

MODEL_PY = '''\
"""The model under test: REPLACE this stub with your model (or point model: at your FMU).

vdspec calls simulate(t, inputs, parameters) once per run with the measured inputs on the
run's time grid, in SI units, named as in the document's model.inputs (swa: steering-wheel
angle in rad, vx: speed in m/s), and the parameters of model.parameters; it returns the outputs
named as in model.outputs (r: yaw rate in rad/s, ay: lateral acceleration in m/s^2), arrays
of the same length as t. docs/models.md has the whole contract.

The stub: a linear single-track ("bicycle") model, states side-slip angle beta and yaw rate r,
integrated sample by sample (fourth-order Runge-Kutta) so that the speed may vary.
"""

import numpy as np


def _derivative(x, delta, vx, p):
    beta, r = x
    m, iz, lf, lr, cf, cr = p["m"], p["Iz"], p["lf"], p["lr"], p["cf"], p["cr"]
    alpha_f = delta - beta - lf * r / vx
    alpha_r = -beta + lr * r / vx
    fy_f, fy_r = cf * alpha_f, cr * alpha_r
    return np.array([(fy_f + fy_r) / (m * vx) - r, (lf * fy_f - lr * fy_r) / iz])


def simulate(t, inputs, parameters):
    p = parameters
    delta = np.asarray(inputs["swa"], float) / p["steering_ratio"]   # road-wheel angle, rad
    vx = np.maximum(np.asarray(inputs["vx"], float), 1.0)           # m/s; no division by 0
    x = np.zeros(2)
    beta, r = np.zeros(t.size), np.zeros(t.size)
    for k in range(1, t.size):
        h = t[k] - t[k - 1]
        d, v = 0.5 * (delta[k - 1] + delta[k]), 0.5 * (vx[k - 1] + vx[k])
        k1 = _derivative(x, delta[k - 1], vx[k - 1], p)
        k2 = _derivative(x + 0.5 * h * k1, d, v, p)
        k3 = _derivative(x + 0.5 * h * k2, d, v, p)
        k4 = _derivative(x + h * k3, delta[k], vx[k], p)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        beta[k], r[k] = x
    fy_f = p["cf"] * (delta - beta - p["lf"] * r / vx)
    fy_r = p["cr"] * (-beta + p["lr"] * r / vx)
    return {"r": r, "ay": (fy_f + fy_r) / p["m"]}
'''

PARAMETERS = {"m": 1300.0, "Iz": 2000.0, "lf": 1.05, "lr": 1.55, "cf": 90000.0, "cr": 100000.0,
              "steering_ratio": 16.0}
#: the synthetic "vehicle" the runs are made with: the stub with other tyre stiffnesses
VEHICLE = {**PARAMETERS, "cf": 86000.0, "cr": 104000.0}
NOISE = {"SWA": 0.05, "YawRate": 0.1, "Ay": 0.04, "vx": 0.1}  # std in the file's units


def _load_stub():
    namespace: dict = {}
    exec(compile(MODEL_PY, "<vdspec init model stub>", "exec"), namespace)
    return namespace["simulate"]


def _runs(example, folder: Path, seed: int) -> list[str]:
    import numpy as np

    simulate = _load_stub()
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for i in range(example.runs):
        rng = np.random.default_rng([seed, i])
        t, swa, vx = example.inputs(rng, i)
        out = simulate(t, {"swa": swa, "vx": vx}, VEHICLE)
        columns = {"t": t, "SWA": np.rad2deg(swa), "YawRate": np.rad2deg(out["r"]), "Ay": out["ay"],
                   "vx": vx * 3.6}
        for name, std in NOISE.items():
            columns[name] = columns[name] + rng.normal(0.0, std, t.size)
        name = f"run{i + 1:02d}.csv"
        np.savetxt(folder / name, np.column_stack(list(columns.values())), delimiter=",",
                   header=",".join(columns), comments="", fmt="%.6g")
        names.append(name)
    return names


def _spec(maneuver_type: str, example, entry, data: str) -> str:
    reqs = "\n".join(f"  - id: {rid}\n    title: {title}\n    derived_from: [RE-1]"
                     for rid, title in example.requirements)
    analysis = (f"    analysis: {example.analysis}     # REPLACE: your vehicle's data and test settings "
                "(docs/maneuvers.md)\n" if example.analysis else "")
    criteria = textwrap.indent(textwrap.dedent(example.criteria).strip("\n"), "      ")
    return f"""\
# yaml-language-server: $schema=../schema/vdspec.schema.json
vdspec: 1
# Written by `vdspec init`: a project that checks and runs as it is. REPLACE what the comments
# say; docs/spec-schema.md describes every key, docs/maneuvers.md every maneuver type.
# The runs are synthetic, made with the model stub and other tyre stiffnesses (data/*/README.md):
# some checks FAIL on purpose, as they would for a model that is not yet right.
project:
  name: New project, {entry.title.lower()}        # REPLACE: your vehicle and model
  purpose: Predict the vehicle's lateral response in {entry.title.lower()} tests.   # REPLACE
real_events:                  # REPLACE: the real event the model must predict
  - id: RE-1
    title: {entry.title} of the vehicle on dry asphalt
requirements:                 # REPLACE: what the model must achieve for that event
{reqs}
model:
  python: ../models/model.py:simulate      # REPLACE: your model, or  fmu: ../build/your_model.fmu
  inputs: {{steering_wheel_angle: swa, speed: vx}}
  outputs: {{yaw_rate: r, lateral_acceleration: ay}}
  parameters: ../models/parameters.yaml
maneuvers:
  - id: M-1
    type: {maneuver_type}       # {entry.standard}
    title: {example.title}
    runs: {data}/run*.csv      # REPLACE: your measured runs (CSV, MAT; docs/data.md)
    channels:                  # REPLACE: the column names and units of your files
      time: {{column: t, unit: s}}
      steering_wheel_angle: {{column: SWA, unit: deg}}
      yaw_rate: {{column: YawRate, unit: deg/s}}
      lateral_acceleration: {{column: Ay, unit: m/s^2}}
      speed: {{column: vx, unit: km/h}}
{analysis}    criteria:                  # REPLACE: the metrics and allowances your requirements ask for
{criteria}
"""


def init_project(folder: str | Path, maneuver_type: str, seed: int = 2026) -> list[Path]:
    """Write the project into ``folder`` (which must not hold one already); returns the files."""
    import yaml

    from vdspec.catalog import catalog_entry, implemented_types, load_catalog
    from vdspec.plugins import plugin_for, require

    catalog = load_catalog()
    entry = catalog_entry(maneuver_type)  # SpecError naming the known types
    plugin = plugin_for(maneuver_type)
    example = plugin.example() if plugin is not None else None
    if example is None:
        have = [t for t in implemented_types(catalog) if require(t).example() is not None]
        raise VdspecError(f"maneuver type {maneuver_type!r} has no example project"
                          + ("" if plugin is not None else " (it is planned: no plug-in implements it)"),
                          hint=f"types with one: {', '.join(have)}")
    root = Path(folder)
    slug = maneuver_type
    spec_path = root / "requirements" / f"{slug}.yaml"
    existing = [p for p in (spec_path, root / "models" / "model.py") if p.exists()]
    if existing:
        raise VdspecError(f"{existing[0]} exists; vdspec init does not overwrite a project",
                          hint="choose a new folder")
    data = root / "data" / slug
    names = _runs(example, data, seed)
    (root / "models").mkdir(parents=True, exist_ok=True)
    (root / "models" / "model.py").write_text(MODEL_PY, encoding="utf-8")
    (root / "models" / "parameters.yaml").write_text(
        "# Parameters of models/model.py, SI units. REPLACE with your vehicle's.\n"
        + yaml.safe_dump(PARAMETERS, sort_keys=False), encoding="utf-8")
    (root / "data" / slug / "README.md").write_text(
        f"# Synthetic runs ({example.runs}), written by `vdspec init`\n\n"
        "Made with models/model.py and other tyre stiffnesses "
        f"(cf {VEHICLE['cf']:g} N/rad, cr {VEHICLE['cr']:g} N/rad), plus sensor noise. "
        "REPLACE them with your measured runs.\n", encoding="utf-8")
    spec_path.parent.mkdir(parents=True, exist_ok=True)
    spec_path.write_text(_spec(maneuver_type, example, entry, f"../data/{slug}"), encoding="utf-8")
    (root / "reports").mkdir(exist_ok=True)
    from vdspec.schema import schema_json

    (root / "schema").mkdir(exist_ok=True)
    (root / "schema" / "vdspec.schema.json").write_text(schema_json(), encoding="utf-8")
    return [spec_path, root / "models" / "model.py", root / "models" / "parameters.yaml",
            *[data / n for n in names]]
