"""``ppsfda appendix-diff``: the paper's appendix (Eq. 37) against the derived octic.

The comparison lives in the repository's ``derive/appendix.py`` and needs SymPy
(the ``[derive]`` extra), which the runtime does not: the command imports it only
when run, and from an editable install finds ``derive/`` in the checkout.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

import click

#: the checkout that an editable install runs from (src/ppsfda_fast/ -> repository root)
_CHECKOUT = Path(__file__).resolve().parents[2]


def _appendix_module() -> ModuleType:
    try:
        return importlib.import_module("derive.appendix")
    except ModuleNotFoundError as exc:
        if exc.name != "derive" or not (_CHECKOUT / "derive" / "appendix.py").is_file():
            raise
    sys.path.insert(0, str(_CHECKOUT))
    return importlib.import_module("derive.appendix")


@click.command("appendix-diff", add_help_option=False,
               short_help="Diff the paper's appendix (a0..a8 of Eq. 37) against the derived octic.",
               context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
@click.pass_context
def appendix_diff_command(ctx: click.Context) -> None:
    """Diff the paper's appendix (a0..a8 of Eq. 37) against the derived octic
    (options: --json, --transcription PATH; see --help)."""
    try:
        module = _appendix_module()
    except ImportError as exc:
        click.echo(f"error: appendix-diff needs the repository's derive/ and the [derive] extra "
                   f"(pip install -e '.[derive]' in a checkout): {exc}", err=True)
        sys.exit(2)
    module.appendix_diff.main(args=list(ctx.args), prog_name=ctx.command_path)
