#!/usr/bin/env python3
"""Check hsim's JSON Schemas with a validator that is not hsim's (docs/scenario-format.md,
"Editor help").

usage: check_schema.py HSIM

- `HSIM schema scenario|sweep` prints exactly the files shipped in docs/schemas/;
- every shipped scenario (scenarios/, scenarios/thesis/) and sweep (sweeps/) starts with a
  `#:schema` directive naming its schema by a path that resolves to it, and validates against
  it with Python jsonschema (on the TOML as Python's tomllib parses it);
- the schema and the loader agree on a set of invalid files: each is rejected by the schema
  (checked, so that the case means something) and by hsim's loader (exit code 2).
"""

import glob
import os
import subprocess
import sys
import tempfile
import tomllib

from jsonschema import Draft202012Validator

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCHEMAS = os.path.join(ROOT, "docs", "schemas")

BASE_SCENARIO = """name = "schema_case"
t_final = 1.0

[vehicle]
kind = "point_mass"
start = [-0.5, 0.5]

[controller]
kind = "hybrid_esc"
k = 0.002

[signal]
kind = "quadratic"
target = [3.0, 0.0]

[[obstacles]]
center = [1.0, 0.0]
radius = 0.1
"""

SPACE_SCENARIO = """name = "schema_case_space"
t_final = 1.0

[vehicle]
start = [-0.5, 0.5, 0.5]

[signal]
kind = "quadratic"
target = [3.0, 0.0, 0.0]

[[obstacles]]
center = [1.0, 0.0, 0.0]
radius = 0.1
"""

# The scenario in space with a sphere that moves and one on an orbit, valid.
SPACE_MOVING = SPACE_SCENARIO + """motion = { kind = "linear", velocity = [0.0, 0.002, 0.0], at = 0.5 }

[[obstacles]]
radius = 0.1
motion = { kind = "orbit", center = [2.0, 0.0, 0.3], radius = 0.4, rate = 0.01 }
"""

# (what is wrong, text appended to or replacing part of the base scenario)
BAD_SCENARIOS = [
    ("unknown top-level key", BASE_SCENARIO + "\ncolour = 1\n"),
    ("unknown key in [vehicle]", BASE_SCENARIO.replace('kind = "point_mass"', 'kind = "point_mass"\nspeed = 1.0')),
    ("t_final as a string", BASE_SCENARIO.replace("t_final = 1.0", 't_final = "long"')),
    ("t_final missing", BASE_SCENARIO.replace("t_final = 1.0\n", "")),
    ("unknown vehicle kind", BASE_SCENARIO.replace('"point_mass"', '"tank"')),
    ("unknown controller kind", BASE_SCENARIO.replace('"hybrid_esc"', '"pid"')),
    ("a key of no law", BASE_SCENARIO.replace("k = 0.002", "omegaa = 3.0")),
    ("q0 = 3", BASE_SCENARIO.replace("k = 0.002", "q0 = 3")),
    ("a start with three numbers", BASE_SCENARIO.replace("start = [-0.5, 0.5]", "start = [-0.5, 0.5, 0.0]")),
    ("a start that is not numbers", BASE_SCENARIO.replace("start = [-0.5, 0.5]", 'start = ["a", "b"]')),
    ("unknown signal kind", BASE_SCENARIO.replace('kind = "quadratic"', 'kind = "cubic"')),
    ("an obstacle without a centre", BASE_SCENARIO.replace("center = [1.0, 0.0]\n", "")),
    ("an unknown obstacle key", BASE_SCENARIO + "speed = 1.0\n"),
    ("an unknown motion", BASE_SCENARIO + 'motion = { kind = "spin" }\n'),
    ("an orbit that is given a centre too", BASE_SCENARIO
     + 'motion = { kind = "orbit", center = [1.0, 1.0], radius = 0.5, rate = 0.1 }\n'),
    ("a path without a speed", BASE_SCENARIO.replace("center = [1.0, 0.0]\n", "")
     + 'motion = { kind = "path", waypoints = [[1.0, 1.0], [1.0, -1.0]] }\n'),
    ("a path of one waypoint", BASE_SCENARIO.replace("center = [1.0, 0.0]\n", "")
     + 'motion = { kind = "path", waypoints = [[1.0, 1.0]], speed = 0.1 }\n'),
    ("a linear motion with an orbit's key", BASE_SCENARIO
     + 'motion = { kind = "linear", velocity = [0.0, 1.0], rate = 0.1 }\n'),
    ("unknown integrator method", BASE_SCENARIO + '\n[integrator]\nmethod = "euler"\n'),
    ("sampling without a rate", BASE_SCENARIO + '\n[sampling]\nj_noise = 0.1\n'),
    ("a dither table without its noise", BASE_SCENARIO + '\n[dither]\nseed = 3\n'),
    ("an unknown dither key", BASE_SCENARIO + '\n[dither]\nphase_noise = 1.0\nkind = "ou"\n'),
    ("an unknown sampling key", BASE_SCENARIO + '\n[sampling]\nrate = 20.0\njitter = 0.1\n'),
    ("a noise level as a string", BASE_SCENARIO + '\n[sampling]\nrate = 20.0\nj_noise = "low"\n'),
    ("an unknown robot preset", BASE_SCENARIO.replace("start = [-0.5, 0.5]", 'start = [-0.5, 0.5]\npreset = "roomba"')),
    ("unknown jump priority", BASE_SCENARIO + '\n[integrator]\npriority = "both"\n'),
    ("unknown log compression", BASE_SCENARIO + '\n[log]\ncompression = "gzip"\n'),
    ("log rate as a string", BASE_SCENARIO + '\n[log]\nrate = "fast"\n'),
    ("unknown perturbation shape", BASE_SCENARIO + '\n[perturbation]\nshape = "circle"\n'),
    ("unknown perturbation entry", BASE_SCENARIO + '\n[perturbation]\nentry = "sideways"\n'),
    ("unknown sensor mode", BASE_SCENARIO + '\n[sensor]\nmode = "sonar"\n'),
    ("unknown barrier distance", BASE_SCENARIO + '\n[barrier]\ndistance = "manhattan"\n'),
    ("unknown hysteresis key", BASE_SCENARIO + "\n[hysteresis]\nnu = 1.0\n"),
    ("unknown outcome key", BASE_SCENARIO + "\n[outcome]\nradius = 1.0\n"),
    ("in space, a sphere without a radius", SPACE_SCENARIO.replace("radius = 0.1\n", "")),
    ("in space, a key of the plane's perturbation", SPACE_SCENARIO + '\n[perturbation]\nenters = "output"\n'),
    ("in space, an orbit that is given a centre too", SPACE_SCENARIO
     + 'motion = { kind = "orbit", center = [1.0, 1.0, 0.0], radius = 0.5, rate = 0.1 }\n'),
    ("in space, an orbit without its centre", SPACE_SCENARIO.replace("center = [1.0, 0.0, 0.0]\n", "")
     + 'motion = { kind = "orbit", radius = 0.5, rate = 0.1 }\n'),
    ("in space, a path", SPACE_SCENARIO.replace("center = [1.0, 0.0, 0.0]\n", "")
     + 'motion = { kind = "path", waypoints = [[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]], speed = 0.1 }\n'),
    ("in space, a linear motion with an orbit's key", SPACE_SCENARIO
     + 'motion = { kind = "linear", velocity = [0.0, 1.0, 0.0], rate = 0.1 }\n'),
    ("in space, a velocity of two numbers", SPACE_SCENARIO
     + 'motion = { kind = "linear", velocity = [0.0, 1.0] }\n'),
    ("in space, a start without a source", SPACE_SCENARIO.replace("[signal]\nkind = \"quadratic\"\ntarget = [3.0, 0.0, 0.0]\n", "")),
]

BAD_SWEEPS = [
    ("unknown key", 'base = "{base}"\ncolour = 1\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\n'),
    ("base missing", '[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\n'),
    ("unknown mcap mode", 'base = "{base}"\nmcap = "some"\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\n'),
    ("axis values not a list", 'base = "{base}"\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = 0.0\n'),
    ("unknown axis key", 'base = "{base}"\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\nstep = 1\n'),
    ("limit without high", 'base = "{base}"\n[limit]\nkey = "perturbation.epsilon"\nlow = 0.0\ntolerance = 0.01\n'),
    ("max_runs as a string", 'base = "{base}"\nmax_runs = "many"\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\n'),
    ("mcap_ensemble not a path", 'base = "{base}"\nmcap_ensemble = 3\n[[axis]]\nkey = "perturbation.epsilon"\nvalues = [0.0]\n'),
]


def load(name):
    with open(os.path.join(SCHEMAS, f"{name}.schema.json")) as f:
        import json
        return json.load(f)


def check_shipped(hsim, errors):
    for name in ("scenario", "sweep"):
        printed = subprocess.run([hsim, "schema", name], check=True, capture_output=True, text=True).stdout
        with open(os.path.join(SCHEMAS, f"{name}.schema.json")) as f:
            if f.read() != printed:
                errors.append(f"docs/schemas/{name}.schema.json differs from `hsim schema {name}`")
    validators = {n: Draft202012Validator(load(n)) for n in ("scenario", "sweep")}
    files = [(f, "scenario") for f in glob.glob(os.path.join(ROOT, "scenarios", "**", "*.toml"), recursive=True)]
    files += [(f, "sweep") for f in glob.glob(os.path.join(ROOT, "sweeps", "*.toml"))]
    for path, name in sorted(files):
        rel = os.path.relpath(path, ROOT)
        first = open(path).readline().strip()
        if not first.startswith("#:schema "):
            errors.append(f"{rel}: no #:schema directive on its first line")
        else:
            target = os.path.normpath(os.path.join(os.path.dirname(path), first.split(None, 1)[1]))
            if target != os.path.join(SCHEMAS, f"{name}.schema.json"):
                errors.append(f"{rel}: #:schema names {target}, not the {name} schema")
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        for e in validators[name].iter_errors(doc):
            errors.append(f"{rel}: {'/'.join(map(str, e.absolute_path))}: {e.message}")
    return len(files)


def check_agreement(hsim, errors):
    validators = {n: Draft202012Validator(load(n)) for n in ("scenario", "sweep")}
    tmp = tempfile.mkdtemp(prefix="hsim-schema-")
    base = os.path.join(tmp, "base.toml")
    with open(base, "w") as f:
        f.write(BASE_SCENARIO)
    for which, text in (("base", BASE_SCENARIO), ("space", SPACE_SCENARIO), ("moving space", SPACE_MOVING)):
        if list(validators["scenario"].iter_errors(tomllib.loads(text))):
            errors.append(f"the {which} scenario of the cases does not validate")
    cases = [(w, "scenario", t) for w, t in BAD_SCENARIOS]
    cases += [(w, "sweep", t.format(base=base)) for w, t in BAD_SWEEPS]
    for i, (what, name, text) in enumerate(cases):
        if validators[name].is_valid(tomllib.loads(text)):
            errors.append(f"{name} case '{what}': the schema accepts it")
        path = os.path.join(tmp, f"case{i}.toml")
        with open(path, "w") as f:
            f.write(text)
        if name == "scenario":
            cmd = [hsim, "run", "--no-log", path]
        else:
            cmd = [hsim, "sweep", "--dry-run", path]
        code = subprocess.run(cmd, capture_output=True).returncode
        if code != 2:
            errors.append(f"{name} case '{what}': the schema rejects it, the loader exits {code}")
    return len(cases)


def main():
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    hsim = os.path.abspath(sys.argv[1])
    errors = []
    n = check_shipped(hsim, errors)
    m = check_agreement(hsim, errors)
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        raise SystemExit(1)
    print(f"{n} shipped files valid against their schemas; {m} invalid files rejected by schema and loader alike")


if __name__ == "__main__":
    main()
