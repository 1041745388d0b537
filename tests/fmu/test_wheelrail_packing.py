"""WheelRail.fmu packs only what runs (docs/interfaces.md, "Building").

No preprocessing module is in the archive, and the FMU runs in a process where
scipy and matplotlib cannot be imported, with its default profile pair (the table
packed at build time) and with a user table (``table_file``) written by the
preprocessing: the two give the same outputs when the user table is the same pair.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np

from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table

#: fmpy in a fresh interpreter that refuses scipy and matplotlib (docstring there)
HOST = Path(__file__).resolve().parents[1] / "host" / "no_scipy_host.py"


def test_the_archive_holds_no_preprocessing_module(fmu_path):
    with zipfile.ZipFile(fmu_path("WheelRail")) as z:
        names = z.namelist()
    package = next(n.split("/")[1] for n in names if n.endswith("/wheelrail/__init__.py"))
    modules = {n.rsplit("/", 1)[1] for n in names
               if n.startswith(f"resources/{package}/wheelrail/") and n.endswith(".py")}
    assert not [n for n in names if "preprocessing" in n]
    # the offline modules (profiles, their files and built-ins, geometry, prebuild, plots,
    # yaw) under any name
    assert not modules & {"profiles.py", "profile_files.py", "builtin_profiles.py",
                          "geometry.py", "prebuild.py", "plots.py", "yaw.py",
                          "wheelrail_profiles.py", "wheelrail_geometry.py",
                          "wheelrail_prebuild.py", "wheelrail_plots.py", "wheelrail_yaw.py"}
    assert {"slave.py", "geometry_table.py", "hertz.py",
            "kalker.py"} <= modules
    # the default tables are packed: a host gets the built-in pairs without preprocessing
    for pair in ("new_aar", "heumann"):
        assert f"resources/{package}/wheelrail/data/{pair}.csv" in names
        assert f"resources/{package}/wheelrail/data/{pair}.json" in names


def test_runs_without_scipy_with_the_default_and_with_a_user_table(fmu_path, tmp_path):
    table = tmp_path / "user_new_aar.csv"
    builtin_table("new_aar").write_csv(table)  # preprocessing, in this process (scipy)
    env = dict(os.environ, RAILCOSIM_JIT="0", RAILCOSIM_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, str(HOST), str(fmu_path("WheelRail")), str(table)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = json.loads(proc.stdout.strip().splitlines()[-1])
    loaded = runs.pop("modules")
    assert not [m for m in loaded if m.split(".")[0] in ("scipy", "matplotlib")]
    assert not [m for m in loaded if "preprocessing" in m]
    default, user = runs["default"], runs["user_table"]
    assert default.keys() == user.keys()
    for name in default:
        np.testing.assert_array_equal(user[name], default[name], err_msg=name)
    # the packed table carries its two-point onset (metadata JSON): wheelset 4 flanges
    assert default["mode[4]"][-1] == 1 and default["mode[1]"][-1] == 0
    assert default["N_L2[4]"][-1] > 0.0
