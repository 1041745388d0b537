"""``railcosim contact-table``: contact-geometry table of a wheel/rail profile pair.

The defaults are the paper's track (56.5 in gauge measured 0.625 in below the rail
top, 53.375 in back-to-back); a standard-gauge pair such as S1002 / UIC60 is
gauged 14 mm below the top (``--gauge-depth-mm 14``), which the message of a rail
whose gauge face is too short says. Exit codes: 0 written; 2 bad input.
"""

from __future__ import annotations

from pathlib import Path

import typer

from railcosim.fmus.common.units import IN

from ..errors import RailcosimError
from .app import app
from .common import fail
from .output_check import output_file

IN_MM = 25.4
#: The depth below the rail top where standard gauge is measured (EN 13848-1) [mm].
STANDARD_GAUGE_DEPTH_MM = 14.0


@app.command("contact-table")
def contact_table(
    wheel: str = typer.Option(..., metavar="PROFILE",
                              help="wheel profile: file (.prw, or two-column y z text) "
                              "or built-in name (new_aar, heumann)"),
    rail: str = typer.Option(..., metavar="PROFILE",
                             help="rail profile: file (.prr or text) or built-in (worn_rail)"),
    output: Path = typer.Option(..., "-o", "--output", metavar="FILE",
                                help="CSV table to write (its metadata goes to the same name "
                                "with .json)"),
    gauge_mm: float = typer.Option(56.5 * IN_MM, metavar="MM", help="track gauge [mm]"),
    gauge_depth_mm: float = typer.Option(0.625 * IN_MM, metavar="MM",
                                         help="depth below the rail top where the gauge "
                                         "is measured [mm] (the paper's 0.625 in; 14 for "
                                         "standard-gauge profiles such as UIC60)"),
    back_to_back_mm: float = typer.Option(53.375 * IN_MM, metavar="MM",
                                          help="wheel back-to-back distance [mm]"),
    radius_mm: float = typer.Option(None, metavar="MM",
                                    help="wheel radius at the wheel-profile origin [mm]; "
                                    "default: centred rolling radius 14 in"),
    flange_back_mm: float = typer.Option(None, metavar="MM",
                                         help="flange back face to wheel-profile origin [mm]; "
                                         "required for a wheel read from a file (never "
                                         "inferred); built-ins know their own"),
    rail_inclination: float = typer.Option(None, metavar="SLOPE",
                                           help="rail cant (e.g. 0.025 for 1:40); built-in "
                                           "rail: default 1/40; file: rotates it"),
    y_max_mm: float = typer.Option(16.0, metavar="MM", help="largest lateral shift "
                                   "tabulated [mm] (the tread conicity's fit uses |y| <= 2 mm "
                                   "of it)"),
    step_mm: float = typer.Option(0.1, metavar="MM", help="grid step of the lateral shift [mm]"),
    plot: Path = typer.Option(None, metavar="FILE",
                              help="PNG of the table and profiles (default: next to the CSV)"),
) -> None:
    """Tabulate rigid-profile contact geometry versus lateral wheelset shift (model.md §2.2)."""
    # deferred: numpy, scipy (the preprocessor), off every command's start-up (railcosim --help)
    from railcosim.fmus.wheelrail.geometry_table import TableError, meta_path

    # deferred: as above
    from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import worn_rail
    from railcosim.fmus.wheelrail.preprocessing.geometry import (  # deferred: as above
        GaugeDepthError,
        PairSetup,
        build_table,
        centred_pair,
    )
    from railcosim.fmus.wheelrail.preprocessing.plots import plot_table  # deferred: as above

    # deferred: as above
    from railcosim.fmus.wheelrail.preprocessing.profile_files import load_profile

    # deferred: as above
    from railcosim.fmus.wheelrail.preprocessing.profiles import ProfileError, rotated

    png_path = plot or output.with_suffix(".png")
    try:
        output_file(output, "--output")
        output_file(png_path, "--plot")
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    try:
        w = load_profile(wheel, "wheel")
        if rail == "worn_rail":
            r = worn_rail() if rail_inclination is None else worn_rail(
                inclination=rail_inclination)
        else:
            r = load_profile(rail, "rail")
            if rail_inclination:
                r = rotated(r, rail_inclination)
        kw = dict(gauge=gauge_mm * 1e-3, gauge_depth=gauge_depth_mm * 1e-3,
                  back_to_back=back_to_back_mm * 1e-3,
                  back_offset=None if flange_back_mm is None else flange_back_mm * 1e-3)
        if radius_mm is None:
            setup = centred_pair(w, r, **kw)
        else:
            setup = PairSetup(w, r, r0=radius_mm * 1e-3, **kw)
        table = build_table(setup, y_max=y_max_mm * 1e-3, step=step_mm * 1e-3)
    except GaugeDepthError as exc:
        hint = (f"; give --gauge-depth-mm at most {exc.reach * 1e3:.2f} (--gauge-depth-mm "
                f"{STANDARD_GAUGE_DEPTH_MM:g} for standard-gauge profiles such as UIC60; the "
                f"default is the paper's 0.625 in = {0.625 * IN_MM:g} mm)")
        raise fail(f"{exc}{hint}") from exc
    except (ProfileError, ValueError) as exc:
        raise fail(str(exc)) from exc
    try:
        table.write_csv(output)
    except (TableError, OSError) as exc:
        raise fail(str(exc)) from exc
    png = plot_table(table, setup, png_path)
    m = table.meta
    fc = m["flange_clearance_m"]["left"]
    typer.echo(f"wrote {output} ({len(table.y)} rows), {meta_path(output)} and {png}")
    typer.echo(f"placement: flange back {m['flange_back_offset_m'] * 1e3:.3f} mm from the wheel "
               f"profile origin ({m['flange_back_source']}), back-to-back "
               f"{m['back_to_back_m'] * 1e3:.3f} mm")
    fit_mm = min(2.0, m["y_max_m"] * 1e3)
    typer.echo(f"tread conicity {m['tread_conicity']:.4f} (least-squares fit over |y| <= "
               f"{fit_mm:g} mm of the table to --y-max-mm {m['y_max_m'] * 1e3:g}; the same for "
               "any --y-max-mm >= 2)")
    typer.echo("equivalent conicity "
               + ", ".join(f"{float(k) * 1e3:.0f} mm: {v:.4f}"
                           for k, v in m["equivalent_conicity"].items()))
    jumps = m["tread_jumps_m"]["left"]
    if jumps:
        typer.echo("tread jumps (left wheel) at " + ", ".join(f"{j * 1e3:.4f}" for j in jumps)
                   + f" mm (located to {m['jump_tol_m'] * 1e3:.0e} mm)")
    typer.echo("flange clearance " + (f"{fc * 1e3:.4f} mm = {fc / IN:.4f} in" if fc
                                      else "not reached")
               + ("; two-point contact at the flange" if m["onsets"]["left"]
                  else "; single-point contact everywhere"))
