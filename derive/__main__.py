"""``python -m ppsfda_derive``: regenerate ``generated/`` (what ``make derive`` runs)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from ppsfda_fast.cli.support import DERIVE_INSTALL, fail

try:
    from ppsfda_derive.emit.render import diff_tree, write_tree
    from ppsfda_derive.emit.targets import generated_files
except ImportError as exc:  # installed without its dependencies (SymPy, galgebra, jinja2): one line
    fail(f"ppsfda_derive: needs the dependencies of ppsfda-derive ({DERIVE_INSTALL}): {exc}")


@click.command()
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("generated"),
    show_default=True,
    help="Folder to write the generated files into.",
)
@click.option("--check", is_flag=True, help="Write nothing; exit 1 with a unified diff if OUT has drifted.")
def main(out_dir: Path, check: bool) -> None:
    """Derive the octic by the paper's CGA construction and emit NumPy and C."""
    start = time.perf_counter()
    files = generated_files()
    elapsed = time.perf_counter() - start
    if check:
        diff = diff_tree(files, out_dir)
        if diff:
            click.echo(diff, nl=False)
            sys.exit(1)
        click.echo(f"{out_dir}: up to date ({elapsed:.1f} s to derive)")
        return
    write_tree(files, out_dir)
    click.echo(f"wrote {len(files)} files to {out_dir} ({elapsed:.1f} s to derive)")


if __name__ == "__main__":
    main()
