"""The ``ppsfda`` command line: thin over the Python API.

Errors in a mechanism file or a command-line value print one line on stderr,
naming the field, and exit with code 2.
"""

# ruff: noqa: E402 (the handlers of the stop signals come before every other import)
from __future__ import annotations

from ppsfda_fast import signals

_LOADING = signals.quit_while_loading()  # a Ctrl-C while NumPy and click load: one line, not a traceback

import json
from collections.abc import Sequence
from pathlib import Path

import click

import ppsfda_fast
from ppsfda_fast.api.batch import CHUNK, EXTRA_FIELDS
from ppsfda_fast.api.output import DEFAULT_FIELDS, output_kind, parse_fields, write_batch
from ppsfda_fast.api.solve import solve
from ppsfda_fast.cli.solve_report import solution_table, solution_to_json
from ppsfda_fast.cli.support import OneLineErrors, mechanism_with_inputs, progress_bar, refusals, write_output
from ppsfda_fast.engine import compiled, fallback
from ppsfda_fast.engine.cga_path import METHODS
from ppsfda_fast.engine.choice import ENGINES
from ppsfda_fast.errors import InputError, cut
from ppsfda_fast.examples import BUILTIN_EXAMPLES, BUILTIN_FILES, builtin_text
from ppsfda_fast.model.readers import read_inputs


def _version(ctx: click.Context, _param: click.Parameter, value: bool) -> None:
    """``--version``: the version, then the instruction set the compiled engine runs here
    (a ``PPSFDA_ISA`` that does not run is refused in one line)."""
    if not value or ctx.resilient_parsing:
        return
    engine = compiled.isa() if compiled.AVAILABLE else fallback.STATE
    click.echo(f"ppsfda {ppsfda_fast.__version__}\ncompiled engine: {engine}")
    ctx.exit()


@click.group(cls=OneLineErrors)
@click.option(
    "--version", is_flag=True, expose_value=False, is_eager=True, callback=_version, help="Show the version and exit."
)
def main() -> None:
    """Forward displacement analysis of 3-PPS parallel mechanisms (Huang, Ma, Su 2019)."""


@main.command("solve")
@click.argument("mechanism", metavar="FILE")
@click.option(
    "--l", "l", nargs=3, type=float, default=None, metavar="L1 L2 L3", help="Inputs l_i (when l is actuated)."
)
@click.option(
    "--t",
    "t",
    nargs=3,
    type=float,
    default=None,
    metavar="T1 T2 T3",
    help='Inputs t_i (when the file says actuated = "t").',
)
@click.option(
    "--method",
    type=click.Choice(METHODS),
    default="auto",
    show_default=True,
    help="cga: the paper's octic (paper base only); universal: the invariant octic.",
)
@click.option("--certify", is_flag=True, help="Isolate the real roots exactly (python-flint), always.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (roots, solutions).")
def solve_command(
    mechanism: str, l: Sequence[float] | None, t: Sequence[float] | None, method: str, certify: bool, as_json: bool
) -> None:
    """Every assembly mode of the mechanism in FILE (a TOML file, or a built-in
    example: example1, example2)."""
    with refusals():
        mech = mechanism_with_inputs(mechanism, l, t)
        solution = solve(mech, method=method, certify=certify)
    if as_json:
        click.echo(json.dumps(solution_to_json(solution, mechanism), indent=2, allow_nan=False))
    else:
        click.echo(solution_table(mech.name, solution))


@main.command("batch")
@click.argument("mechanism", metavar="FILE")
@click.option(
    "--inputs",
    "inputs_path",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="A .npy or .csv of N rows of inputs (three l, or three t when t is actuated).",
)
@click.option(
    "--out", type=click.Path(path_type=Path), required=True, help="The .npz or .zarr (a directory store) to write."
)
@click.option("--method", type=click.Choice(METHODS), default="auto", show_default=True)
@click.option(
    "--engine",
    type=click.Choice(ENGINES),
    default="auto",
    show_default=True,
    help="compiled: the C extension; numpy: the vectorised NumPy path.",
)
@click.option(
    "--fields",
    default=None,
    metavar="NAME,NAME,...",
    help=f"The fields to write (default: {', '.join(DEFAULT_FIELDS)}; also: {', '.join(EXTRA_FIELDS)}).",
)
@click.option(
    "--threads",
    type=click.IntRange(1),
    default=None,
    help="The compiled engine's threads (default: every core; with --scheduler, 1 per task).",
)
@click.option(
    "--chunk",
    type=click.IntRange(1),
    default=CHUNK,
    show_default=True,
    help="Rows solved together: the memory bound, the Zarr chunk, a dask task.",
)
@click.option("--compress", is_flag=True, help="Deflate the .npz members (a .zarr is always compressed).")
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS|local",
    help="Solve on the dask cluster at ADDRESS (or a new local one); writes a .zarr (the [dask] extra).",
)
def batch_command(
    mechanism: str,
    inputs_path: Path,
    out: Path,
    method: str,
    engine: str,
    fields: str | None,
    threads: int | None,
    chunk: int,
    compress: bool,
    scheduler: str | None,
) -> None:
    """Solve FILE for every row of inputs; write roots (N, 8), n_real (N,), t, l (N, 8, 3),
    B (N, 8, 3, 3), residual (N, 8), degenerate (N,) (or the --fields chosen) to OUT.npz or
    OUT.zarr, real modes first and NaN where a slot has no real mode.  Works in chunks:
    memory stays bounded.  The values written are the same whatever --threads, --chunk,
    --scheduler and the format."""
    with refusals():
        kind = output_kind(out)
        names = parse_fields(fields)
        if compress and kind != "npz":
            raise InputError("--compress: only for .npz outputs (a .zarr is always compressed)")
        mech = mechanism_with_inputs(mechanism)
        if scheduler is not None:
            from ppsfda_fast.api import distributed  # noqa: PLC0415 (dask loads only here)

            if kind != "zarr":
                raise InputError("--scheduler: the workers write a Zarr store; give --out NAME.zarr")
            distributed.require()
            inputs = (
                distributed.inputs_from_npy(inputs_path, chunk, mech)
                if inputs_path.suffix == ".npy"
                else read_inputs(inputs_path, mech.actuated)
            )
            rows = write_output(  # the cluster is reached or started once the output is checked and made
                out,
                "--out",
                lambda path: distributed.write_zarr_dask(
                    mech, inputs, path, scheduler, method, engine, chunk, threads, names
                ),
                sources={"--inputs": inputs_path, "FILE": mechanism},
                atomic=False,
            )
        else:
            inputs = read_inputs(inputs_path, mech.actuated)
            rows = len(inputs)
            with progress_bar(rows, "solving") as progress:
                callback = None if progress is None else (lambda done: progress(done / rows))
                write_output(
                    out,
                    "--out",
                    lambda path: write_batch(
                        mech, inputs, path, method, engine, chunk, callback, threads, names, compress
                    ),
                    sources={"--inputs": inputs_path, "FILE": mechanism},
                    atomic=False,
                )
    click.echo(f"wrote {cut(str(out))}: {rows} rows")


@main.command("examples")
@click.argument("name", required=False, metavar="[NAME]")
def examples_command(name: str | None) -> None:
    """List the built-in examples, or print NAME's file as packaged (a mechanism's TOML,
    or a trajectory CSV for ``track``), to copy and edit: ``ppsfda examples example1 > my.toml``."""
    if name is None:
        for example in (*BUILTIN_EXAMPLES, *BUILTIN_FILES):
            click.echo(example)
        return
    with refusals():
        click.echo(builtin_text(name), nl=False)


if not signals.COMMAND_LINE:  # loaded: each command installs its own (OneLineErrors.main); the command
    signals.restore(_LOADING)  # line's process keeps quitting in one line until it does
