"""A Python host without the preprocessing libraries: fmpy runs an FMU where scipy and
matplotlib cannot be imported.

    python no_scipy_host.py FMU [TABLE_FILE]

Simulates the FMU for 10 steps of 0.5 ms with its defaults, a few wheelset
inputs moved toward the left flange (WheelRail's names; other FMUs get their
defaults only), and, with TABLE_FILE, a second time with ``table_file`` set.
Prints one JSON line: ``{"default": {column: values}, "user_table": ...,
"modules": [every module loaded]}``. Used by tests/fmu/test_wheelrail_packing.py
and benchmarks/fmu_footprint.py (docs/interfaces.md, "What an FMU packs").
"""

from __future__ import annotations

import json
import sys

REFUSED = ("scipy", "matplotlib")
WHEELSETS = {"y_ws[2]": 0.004, "y_ws[3]": 0.0081, "y_ws[4]": 0.0084, "psi_ws[4]": 0.006,
             "vy_ws[4]": 8e-3}


class _Refuse:
    """A meta-path finder that refuses :data:`REFUSED`, as an environment without them."""

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in REFUSED:
            raise ModuleNotFoundError(f"No module named {name!r} (refused)", name=name)
        return None


def main(fmu: str, table_file: str | None) -> int:
    sys.meta_path.insert(0, _Refuse())
    from fmpy import read_model_description, simulate_fmu

    names = {v.name for v in read_model_description(fmu).modelVariables}
    start = {k: v for k, v in WHEELSETS.items() if k in names}
    runs: dict[str, object] = {}
    cases = [("default", {})] + ([("user_table", {"table_file": table_file})]
                                 if table_file else [])
    for name, extra in cases:
        res = simulate_fmu(fmu, start_time=0.0, stop_time=5e-3, step_size=5e-4,
                           output_interval=5e-4, start_values={**start, **extra})
        runs[name] = {n: res[n].tolist() for n in res.dtype.names}
    runs["modules"] = sorted(sys.modules)
    print(json.dumps(runs))
    return 0


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        raise SystemExit(2)
    raise SystemExit(main(sys.argv[1], sys.argv[2] if len(sys.argv) == 3 else None))
