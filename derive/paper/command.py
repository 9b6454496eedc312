"""``ppsfda appendix-diff``: the paper's appendix (Eq. 37) against the derived octic.

The command is a plugin of the ``ppsfda`` command line (the entry-point group
``ppsfda.commands`` in pyproject.toml): the runtime never names ``ppsfda_derive``.  This module
needs only click; the comparison, :mod:`ppsfda_derive.paper.appendix`, needs SymPy and galgebra
(dependencies of ppsfda-derive), so it is imported when the command runs, and without them
the command says so in one line.
"""

from __future__ import annotations

import click

from ppsfda_fast.cli.support import DERIVE_INSTALL
from ppsfda_fast.errors import InputError


@click.command(
    "appendix-diff",
    add_help_option=False,
    short_help="Diff the paper's appendix (a0..a8 of Eq. 37) against the derived octic.",
    context_settings={"ignore_unknown_options": True, "allow_extra_args": True},
)
@click.pass_context
def appendix_diff_command(ctx: click.Context) -> None:
    """Diff the paper's appendix (a0..a8 of Eq. 37) against the derived octic
    (options: --json, --transcription PATH; see --help)."""
    try:
        from ppsfda_derive.paper.appendix import appendix_diff
    except ImportError as exc:
        raise InputError(f"appendix-diff: needs the dependencies of ppsfda-derive ({DERIVE_INSTALL}): {exc}") from None
    appendix_diff.main(args=list(ctx.args), prog_name=ctx.command_path)
