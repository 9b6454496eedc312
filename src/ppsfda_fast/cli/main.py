"""The ``ppsfda`` command line: thin over the Python API.

Errors in a mechanism file or a command-line value print one line on stderr,
naming the field, and exit with code 2.
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from pathlib import Path

import click
import numpy as np

from ppsfda_fast.api.batch import as_inputs, write_npz
from ppsfda_fast.api.solve import Solution, solve
from ppsfda_fast.cli.support import OneLineErrors, mechanism_with_inputs, progress_bar, refusals, write_output
from ppsfda_fast.engine.cga_path import METHODS
from ppsfda_fast.engine.choice import ENGINES
from ppsfda_fast.errors import InputError
from ppsfda_fast.model.mechanism import BUILTIN_EXAMPLES


def solution_to_json(solution: Solution) -> dict:
    """The JSON contract of geometry.md: ``roots`` as ``[re, im]`` and ``solutions``."""
    return {
        "method": solution.method,
        "roots": [[float(r.real), float(r.imag)] if np.isfinite(r) else None for r in solution.roots],
        "roots_at_infinity": solution.at_infinity,
        "certified": solution.certified,
        "singular": solution.singular,
        "solutions": [
            {
                "t": p.t.tolist(),
                "l": p.l.tolist(),
                "B": p.B.tolist(),
                "rotation": p.rotation.tolist(),
                "position": p.position.tolist(),
                "residual": p.residual,
            }
            for p in solution.poses
        ],
        "notes": solution.notes,
    }


def _table(name: str, solution: Solution) -> str:
    lines = [f"{name}: {len(solution.poses)} real assembly mode(s) of 8 roots ({solution.method})", "", "roots t2:"]
    lines += [f"  {r.real:+.10g} {r.imag:+.3g}i" if np.isfinite(r) else "  infinity" for r in solution.roots]
    for k, p in enumerate(solution.poses, 1):
        lines += [
            "",
            f"mode {k}: t = ({', '.join(f'{v:.6f}' for v in p.t)})  l = ({', '.join(f'{v:.6f}' for v in p.l)})"
            f"  residual {p.residual:.2e}",
            *(f"  B{i + 1} = ({', '.join(f'{v:10.5f}' for v in b)})" for i, b in enumerate(p.B)),
        ]
    lines += [f"note: {n}" for n in solution.notes]
    return "\n".join(lines)


#: commands whose modules load only when they run (pictures need matplotlib, the tools
#: SciPy and SymPy): name -> (module, attribute)
LAZY_COMMANDS = {
    "plot": ("ppsfda_fast.cli.viz_commands", "plot_command"),
    "track": ("ppsfda_fast.cli.viz_commands", "track_command"),
    "map": ("ppsfda_fast.cli.viz_commands", "map_command"),
    "appendix-diff": ("ppsfda_fast.cli.appendix_command", "appendix_diff_command"),
    "bench": ("ppsfda_tools.bench", "bench_command"),
    "sweep": ("ppsfda_tools.sweep", "sweep_command"),
}


@click.group(cls=OneLineErrors, lazy_commands=LAZY_COMMANDS)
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
        click.echo(json.dumps(solution_to_json(solution), indent=2))
    else:
        click.echo(_table(mech.name, solution))


def read_inputs(path: Path) -> np.ndarray:
    """N rows of 3 inputs from a ``.npy`` or a ``.csv`` (an optional header row)."""
    try:
        if path.suffix == ".npy":
            values = np.load(path, mmap_mode="r", allow_pickle=False)
        elif path.suffix == ".csv":
            with path.open(encoding="utf-8") as handle:
                first = handle.readline().split(",")
            try:
                [float(v) for v in first]
                header = 0
            except ValueError:
                header = 1
            with warnings.catch_warnings():  # an empty file warns, then fails the shape check
                warnings.simplefilter("ignore")
                values = np.loadtxt(path, delimiter=",", skiprows=header, ndmin=2)
        else:
            raise InputError(f"--inputs: {path} is neither .npy nor .csv")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"--inputs: cannot read {path} ({exc.__class__.__name__}: {exc})") from None
    return as_inputs(values, "--inputs")


@main.command("batch")
@click.argument("mechanism", metavar="FILE")
@click.option(
    "--inputs",
    "inputs_path",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="A .npy or .csv of N rows of inputs (three l, or three t when t is actuated).",
)
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="The .npz to write.")
@click.option("--method", type=click.Choice(METHODS), default="auto", show_default=True)
@click.option(
    "--engine",
    type=click.Choice(ENGINES),
    default="auto",
    show_default=True,
    help="compiled: the C extension; numpy: the vectorised NumPy path.",
)
def batch_command(mechanism: str, inputs_path: Path, out: Path, method: str, engine: str) -> None:
    """Solve FILE for every row of inputs; write roots (N, 8), n_real (N,), t, l (N, 8, 3),
    B (N, 8, 3, 3), residual (N, 8), degenerate (N,) to OUT.npz, real modes first and NaN
    where a slot has no real mode.  Works in chunks: memory stays bounded."""
    with refusals():
        mech = mechanism_with_inputs(mechanism)
        inputs = read_inputs(inputs_path)
        with progress_bar(len(inputs), "solving") as progress:
            callback = None if progress is None else (lambda done: progress(done / len(inputs)))
            write_output(out, "--out", lambda path: write_npz(mech, inputs, path, method, engine, progress=callback))
    click.echo(f"wrote {out}: {len(inputs)} rows")


@main.command("examples")
def examples_command() -> None:
    """List the built-in examples."""
    for name in BUILTIN_EXAMPLES:
        click.echo(name)
