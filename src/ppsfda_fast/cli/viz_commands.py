"""The ``plot``, ``track`` and ``map`` commands of ``ppsfda`` (registered in ``cli.py``).

As everywhere in the command line, a bad file or value prints one line on stderr,
naming the field, and exits with code 2.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import click
import numpy as np

from ppsfda_fast.api.track import Track, track, write_track_json
from ppsfda_fast.api.workmap import count_map, parse_range, save_npz
from ppsfda_fast.cli.support import (
    check_outputs,
    mechanism_with_inputs,
    progress_bar,
    refusals,
    write_output,
    write_outputs,
)
from ppsfda_fast.engine.choice import ENGINES
from ppsfda_fast.errors import InputError, cut, printable, shown
from ppsfda_fast.model.mechanism import Mechanism
from ppsfda_fast.model.readers import read_inputs
from ppsfda_fast.viz.maps import can_render, render_map
from ppsfda_fast.viz.plot import PLOT_INSTALL, plot_modes


@click.command("plot")
@click.argument("mechanism", metavar="FILE")
@click.option("-o", "--out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="The PNG to write.")
@click.option("--l", "l", nargs=3, type=float, default=None, metavar="L1 L2 L3", help="Inputs l_i (l actuated).")
@click.option("--t", "t", nargs=3, type=float, default=None, metavar="T1 T2 T3", help="Inputs t_i (t actuated).")
def plot_command(mechanism: str, out: Path, l: Sequence[float] | None, t: Sequence[float] | None) -> None:
    """Every real assembly mode of FILE (a TOML file or a built-in example) as a grid
    of 3D views: base triangle, each limb's two prismatic joints, moving platform."""
    with refusals():
        mech = mechanism_with_inputs(mechanism, l, t)
        picture = write_output(out, "-o", lambda path: plot_modes(mech, path), sources={"FILE": mechanism})
    click.echo(f"wrote {cut(str(out))}: {picture.panels} mode(s), {picture.width}x{picture.height} px")


def _write_track(tr: Track, mech: Mechanism, path: Path) -> None:
    """The track's JSON document into ``path`` (the hidden sibling of ``--out``), streamed
    (:func:`ppsfda_fast.api.track.write_track_json`: bounded memory)."""
    with path.open("w", encoding="utf-8") as file:
        write_track_json(tr, mech, file)


@click.command("track")
@click.argument("mechanism", metavar="FILE")
@click.option(
    "--inputs",
    "inputs_path",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="CSV of the inputs per step; header l1,l2,l3 (or t1,t2,t3).",
)
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True, help="The JSON to write.")
@click.option(
    "--start-index",
    type=int,
    default=None,
    metavar="K",
    help="Start from real mode K of the first step (from 0, as solve --json's solutions).",
)
@click.option(
    "--start-pose",
    nargs=9,
    type=float,
    default=None,
    metavar="B1x B1y B1z B2x ... B3z",
    help="Start from the mode nearest this pose.",
)
@click.option(
    "--engine",
    type=click.Choice(ENGINES),
    default="auto",
    show_default=True,
    help="Where the certified steps run: compiled (the C library) or numpy (Python); the same results.",
)
def track_command(
    mechanism: str,
    inputs_path: Path,
    out: Path,
    start_index: int | None,
    start_pose: Sequence[float] | None,
    engine: str,
) -> None:
    """Follow one assembly mode of FILE along the inputs in --inputs, every step proved
    the continuation of the step before (Krawczyk's test along the segment of inputs
    between them); a fold, or a step that cannot be proved, ends the track."""
    with refusals():
        if start_index is not None and start_pose is not None:
            raise InputError("--start-index, --start-pose: give one of them, not both")
        mech = mechanism_with_inputs(mechanism)
        inputs = read_inputs(inputs_path, mech.actuated)
        sources: dict[str, Path | str] = {"--inputs": inputs_path, "FILE": mechanism}
        check_outputs([(out, "--out")], sources)  # before the work, not after it
        pose = None if start_pose is None else np.reshape(start_pose, (3, 3))
        if pose is not None and not np.isfinite(pose).all():
            raise InputError(
                f"--start-pose: every value must be finite, got {', '.join(f'{v:g}' for v in pose.ravel())}"
            )
        with progress_bar(len(inputs), "tracking") as progress:
            tr = track(mech, inputs, start_index=start_index, start_pose=pose, progress=progress, engine=engine)
        write_output(out, "--out", lambda path: _write_track(tr, mech, path), sources=sources)
    done = len(inputs) if tr.lost_at is None else tr.lost_at
    click.echo(
        f"{cut(mech.name)}: followed the real mode of index {tr.start_slot} at step 0 "
        f"(mode {tr.start_slot + 1} of the solve table) over {done} of {len(inputs)} step(s), "
        f"{int(tr.certified.sum())} certified"
    )
    for k, event in tr.events.items():
        click.echo(f"  step {k}: {printable(event)}")
    click.echo(f"wrote {cut(str(out))}")


def _grid(mech: Mechanism, given: dict[str, str | None]) -> tuple[tuple[int, int], list[np.ndarray], float]:
    """The two ranged inputs (0-based limbs), their values, and the third, fixed input."""
    for name, value in given.items():
        if value is not None and name[0] != mech.actuated:
            raise InputError(f"--{name}: the actuated joints of {cut(mech.name)} are {mech.actuated}")
    names = [f"{mech.actuated}{i}" for i in (1, 2, 3)]
    ranged = [k for k, name in enumerate(names) if ":" in (given[name] or "")]
    if len(ranged) != 2:
        raise InputError(
            f"{', '.join('--' + n for n in names)}: give a range A:B:N for exactly two of them " f"(got {len(ranged)})"
        )
    third = ({0, 1, 2} - set(ranged)).pop()
    flag, value = f"--{names[third]}", given[names[third]]
    if value is None:
        if mech.inputs is None:
            raise InputError(f"{flag}: not given, and {cut(mech.name)} has no inputs")
        fixed = float(mech.inputs[third])
    else:
        try:
            fixed = float(value)
        except ValueError:
            raise InputError(f"{flag}: expected a number, got {shown(value)}") from None
        if not np.isfinite(fixed):
            raise InputError(f"{flag}: must be finite, got {shown(value)}")
    return (ranged[0], ranged[1]), [parse_range(str(given[names[k]]), f"--{names[k]}") for k in ranged], fixed


@click.command("map")
@click.argument("mechanism", metavar="FILE")
@click.option(
    "-o",
    "--out",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="The PNG to write; the numbers go to the same name with .npz.",
)
@click.option("--l1", metavar="A:B:N|V", default=None, help="Range (N values from A to B) or fixed value of l1.")
@click.option("--l2", metavar="A:B:N|V", default=None, help="... of l2.")
@click.option("--l3", metavar="A:B:N|V", default=None, help="... of l3.")
@click.option("--t1", metavar="A:B:N|V", default=None, help="... of t1 (t actuated).")
@click.option("--t2", metavar="A:B:N|V", default=None, help="... of t2.")
@click.option("--t3", metavar="A:B:N|V", default=None, help="... of t3.")
def map_command(mechanism: str, out: Path, **given: str | None) -> None:
    """The number of real assembly modes of FILE over a grid of two inputs (the third
    fixed, by default at the file's value): a heat map with the singularity curves."""
    with refusals():
        if out.suffix.lower() == ".npz":
            raise InputError(f"-o: {cut(str(out))} is where the picture goes; the numbers go beside it as .npz")
        mech = mechanism_with_inputs(mechanism)
        axes, (x, y), fixed = _grid(mech, given)
        npz = out.with_suffix(".npz")
        check_outputs([(out, "-o"), (npz, "-o")], {"FILE": mechanism})
        with progress_bar(len(x) * len(y), "mapping") as progress:
            wm = count_map(mech, axes, x, y, fixed, progress=progress)
        picture = can_render()
        writers: list[tuple[Path, str, Callable[[Path], object]]] = [(npz, "-o", lambda path: save_npz(wm, path))]
        if picture:
            writers.insert(0, (out, "-o", lambda path: render_map(wm, path)))
        write_outputs(writers, sources={"FILE": mechanism})
    values, counts = np.unique(wm.counts, return_counts=True)
    spread = ", ".join(f"{c} point(s) with {v}" for v, c in zip(values, counts))
    click.echo(f"{cut(mech.name)}: {wm.counts.size} grid points, {wm.fixed_name} = {fixed:g}: {spread} real mode(s)")
    if picture:
        click.echo(f"wrote {cut(str(out))} and {cut(str(npz))}")
    else:
        click.echo(f"wrote {cut(str(npz))}")
        click.echo(f"note: {cut(str(out))} not drawn: the picture needs matplotlib ({PLOT_INSTALL})", err=True)
