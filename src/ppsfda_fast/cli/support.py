"""What every ``ppsfda`` command shares: one-line refusals, inputs from flags,
output files, progress bars.

A bad file or value prints one line on stderr, ``error: <field>: <problem>``, and
exits with code 2; nothing is written.
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from ppsfda_fast.api.output import Replacement, _check_target
from ppsfda_fast.errors import InputError, PpsfdaError, cut, printable
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism
from ppsfda_fast.signals import Interrupted, interrupted_line, interrupts_as_exceptions

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint


def fail(message: str) -> None:
    """Print ``error: message`` on stderr, on one line whatever the message holds (a
    file's key or name may hold a newline; a control character is escaped, as by
    :func:`ppsfda_fast.errors.cut`, which every echoed value has been through), and exit
    with code 2."""
    one_line = " ".join(message.replace("\r", "\n").split("\n"))
    click.echo(f"error: {printable(one_line)}", err=True)
    sys.exit(2)


#: the entry-point group of the commands other packages add to ``ppsfda``
PLUGIN_GROUP = "ppsfda.commands"
#: the commands that the distribution ppsfda-derive (the derivation and the tools) adds to
#: that group: named here, never imported, so that where it is not installed they say how
#: to get it (and ``ppsfda --help`` does not list them)
DERIVE_COMMANDS = ("appendix-diff", "bench", "sweep")
#: how to install ppsfda-derive
DERIVE_INSTALL = "pip install ppsfda-derive, or from the repository: pip install ./packaging/ppsfda-derive"


class OneLineErrors(click.Group):
    """A command group whose usage errors (a value click itself refuses, an unknown
    option) are one ``error:`` line and exit code 2, like every other refusal.

    Besides its own commands it has the plugins of the entry-point group
    :data:`PLUGIN_GROUP` (pyproject.toml): each is imported only when it is named or the
    commands are listed, so ``ppsfda solve`` loads neither matplotlib nor the tools, and
    the runtime names no upper layer."""

    @functools.cached_property
    def plugins(self) -> dict[str, EntryPoint]:
        from importlib import metadata  # 20 ms: only when a plugin is named or the commands listed

        return {ep.name: ep for ep in metadata.entry_points(group=PLUGIN_GROUP)}

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*super().list_commands(ctx), *self.plugins})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        command = super().get_command(ctx, cmd_name)
        if command is None and cmd_name in self.plugins:
            entry = self.plugins[cmd_name]
            try:
                command = entry.load()
            except ImportError as exc:  # registered by a package that is broken or half removed
                fail(f"{cmd_name}: the command's module cannot be imported ({entry.value}: {exc})")
        if command is None and cmd_name in DERIVE_COMMANDS:
            fail(f"{cmd_name}: needs ppsfda-derive, which is not installed ({DERIVE_INSTALL})")
        return command

    def __call__(self, *args, **kwargs):
        """The process's entry point (the console script, ``python -m ppsfda_fast``): once
        the command is done, a stop signal cannot interrupt the exit (see :meth:`main`)."""
        return self.main(*args, **kwargs, process=True)

    def main(self, *args, process: bool = False, **kwargs):  # noqa: D102 (click's signature)
        kwargs["standalone_mode"] = False
        try:
            with interrupts_as_exceptions(restore_after=not process):
                return super().main(*args, **kwargs)
        except Interrupted as exc:  # one line, no leading blank line; the writers left nothing behind
            click.echo(interrupted_line(exc.signum), err=True)
            sys.exit(128 + exc.signum)
        except click.exceptions.NoArgsIsHelpError as exc:  # bare `ppsfda`: the help, as click prints it
            click.echo(exc.ctx.get_help())
            sys.exit(0)
        except click.BadParameter as exc:  # a value click refuses: name the option or argument
            param = exc.param
            field = (
                "argument"
                if param is None
                else param.opts[0]
                if isinstance(param, click.Option)
                else param.human_readable_name
            )
            message = (
                exc.message if exc.message and not isinstance(exc, click.MissingParameter) else exc.format_message()
            )
            fail(f"{field}: {cut(message)}")
        except click.BadOptionUsage as exc:
            fail(f"{exc.option_name}: {exc.message}")
        except click.NoSuchOption as exc:
            fail(f"{exc.option_name}: no such option")
        except click.UsageError as exc:
            fail(cut(exc.format_message()))
        except click.Abort:
            fail("aborted")
        except PpsfdaError as exc:  # a refusal raised outside refusals()
            fail(str(exc))
        except OSError as exc:
            if not _echoed_to_stdout(exc):
                raise
            fail(f"stdout: cannot write ({exc.strerror or exc.__class__.__name__})")


def _echoed_to_stdout(exc: OSError) -> bool:
    """Whether ``exc`` was raised by ``click.echo`` writing to stdout (a full disk,
    ``> /dev/full``).  If so, stdout is pointed at ``os.devnull``, so that what is left in
    its buffer cannot fail a second time at the exit."""
    frame = exc.__traceback__
    while frame is not None:
        code, names = frame.tb_frame.f_code, frame.tb_frame.f_locals
        if code is click.utils.echo.__code__ and not names.get("err"):
            break
        frame = frame.tb_next
    else:
        return False
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError):  # no file descriptor (a test's captured stdout)
        pass
    return True


#: rows (steps or grid points) from which a progress bar is drawn, on a terminal only
LONG_JOB = 20_000
_BAR_UNITS = 1000


@contextmanager
def refusals() -> Iterator[None]:
    """Turn bad input into the command line's one-line error and exit code 2."""
    try:
        yield
    except (PpsfdaError, ImportError) as exc:
        fail(str(exc))


@contextmanager
def progress_bar(rows: int, label: str) -> Iterator[Callable[[float], None] | None]:
    """A callback taking the fraction done, drawing a bar on stderr for long jobs on a terminal."""
    if rows < LONG_JOB or not sys.stderr.isatty():
        yield None
        return
    with click.progressbar(length=_BAR_UNITS, label=label, file=sys.stderr) as bar:
        yield lambda fraction: bar.update(int(fraction * _BAR_UNITS) - bar.pos)


def mechanism_with_inputs(source: str, l: Sequence[float] | None = None, t: Sequence[float] | None = None) -> Mechanism:
    """The mechanism in ``source``, with ``--l`` or ``--t`` overriding its inputs."""
    mech = load_mechanism(source)
    for flag, values in (("l", l), ("t", t)):
        if values is not None:
            if mech.actuated != flag:
                raise InputError(f"--{flag}: the actuated joints of {mech.name!r} are {mech.actuated}")
            mech = mech.with_inputs(list(values))
    return mech


T = TypeVar("T")


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _refuse_target(out: Path, flag: str, sources: Mapping[str, Path | str]) -> None:
    """Refuse an output whose replacement would overwrite or remove one of ``sources``: the
    same file (by any name), a folder (a Zarr store) holding it, or a file inside it."""
    try:
        real = out.resolve()
    except (OSError, RuntimeError):
        return  # checked by _check_target, which names what is wrong
    for name, source in sources.items():
        path = Path(source)
        try:
            if not path.exists():
                continue
            inside, there = path.resolve(), _same_file(out, path)
        except (OSError, RuntimeError):
            continue
        if there or inside == real:
            raise InputError(
                f"{flag}: {cut(str(out))} is the {name} file; it is not overwritten (choose another output)"
            )
        if real in inside.parents:
            raise InputError(
                f"{flag}: {cut(str(out))} holds the {name} file {cut(str(path))}; replacing it would remove that "
                "file (choose another output)"
            )
        if inside in real.parents:
            raise InputError(f"{flag}: {cut(str(out))} is inside the {name} {cut(str(path))} (choose another output)")


def check_outputs(targets: Sequence[tuple[Path, str]], sources: Mapping[str, Path | str] | None = None) -> None:
    """Refuse, before any work, an output ``(out, flag)`` that would overwrite or remove one of
    ``sources`` (flag -> path), or that could not be written or must not be replaced (a
    directory, a device, a FIFO, a name too long, a missing or read-only folder:
    :func:`ppsfda_fast.api.output._check_target`)."""
    for out, flag in targets:
        _check_target(out, "file", flag)
        _refuse_target(out, flag, sources or {})


def _cannot_write(out: Path, flag: str, exc: OSError) -> InputError:
    reason = cut(exc.strerror or str(exc))
    return InputError(f"{flag}: cannot write {cut(str(out))} ({exc.__class__.__name__}: {reason})")


def write_outputs(
    items: Sequence[tuple[Path, str, Callable[[Path], Any]]], sources: Mapping[str, Path | str] | None = None
) -> list[Any]:
    """Each ``writer(path)`` of ``(out, flag, writer)``, all or nothing: every output is
    checked first (:func:`check_outputs`), then each writer writes a hidden sibling (same
    suffix, :class:`ppsfda_fast.api.output.Replacement`), and the siblings are renamed to
    the outputs only when every one is complete.  On any exception or interrupt the
    siblings are removed; nothing partial is left."""
    check_outputs([(out, flag) for out, flag, _ in items], sources)
    replacements: list[Replacement] = []
    try:
        results = []
        for out, flag, writer in items:
            try:
                replacements.append(Replacement(out, flag=flag))
                results.append(writer(replacements[-1].partial))
            except OSError as exc:
                raise _cannot_write(out, flag, exc) from None
        for replacement in replacements:  # every check first: a refusal renames none
            replacement.ready()
        for replacement in replacements:
            replacement.commit()
        return results
    finally:
        for replacement in replacements:
            replacement.discard()


def write_output(
    out: Path,
    flag: str,
    writer: Callable[[Path], T],
    sources: Mapping[str, Path | str] | None = None,
    atomic: bool = True,
) -> T:
    """One output (:func:`write_outputs`).  ``atomic=False``: ``writer`` writes ``out``
    itself (the batch writers, atomic on their own); the checks are the same."""
    if atomic:
        return write_outputs([(out, flag, writer)], sources)[0]
    _refuse_target(out, flag, sources or {})
    try:
        return writer(out)
    except OSError as exc:
        raise _cannot_write(out, flag, exc) from None
