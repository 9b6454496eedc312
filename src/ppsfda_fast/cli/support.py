"""What every ``ppsfda`` command shares: one-line refusals, inputs from flags,
output files, progress bars.

A bad file or value prints one line on stderr, ``error: <field>: <problem>``, and
exits with code 2; nothing is written.
"""

from __future__ import annotations

import functools
import os
import secrets
import signal
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

from ppsfda_fast.errors import InputError, PpsfdaError
from ppsfda_fast.model.mechanism import Mechanism, load_mechanism

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint


def fail(message: str) -> None:
    """Print ``error: message`` on stderr, on one line whatever the message holds
    (a file's key or name may hold a newline), and exit with code 2."""
    one_line = " ".join(message.replace("\r", "\n").split("\n"))
    click.echo(f"error: {one_line}", err=True)
    sys.exit(2)


#: the entry-point group of the commands other packages add to ``ppsfda``
PLUGIN_GROUP = "ppsfda.commands"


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
            command = self.plugins[cmd_name].load()
        return command

    def main(self, *args, **kwargs):  # noqa: D102 (click's signature)
        kwargs["standalone_mode"] = False
        try:
            with interrupts_as_exceptions():
                return super().main(*args, **kwargs)
        except Interrupted as exc:  # one line, no leading blank line; the writers left nothing behind
            click.echo(f"error: interrupted by {exc.name}; nothing was written", err=True)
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
            fail(f"{field}: {message}")
        except click.BadOptionUsage as exc:
            fail(f"{exc.option_name}: {exc.message}")
        except click.NoSuchOption as exc:
            fail(f"{exc.option_name}: no such option")
        except click.UsageError as exc:
            fail(exc.format_message())
        except click.Abort:
            fail("aborted")
        except PpsfdaError as exc:  # a refusal raised outside refusals()
            fail(str(exc))


class Interrupted(BaseException):
    """SIGINT, SIGTERM or SIGHUP during a command.  A BaseException that click does not
    catch (click turns KeyboardInterrupt into an Abort after printing a blank line); the
    writers remove their partial files on any exception, so nothing is left behind."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
        self.name = signal.Signals(signum).name


#: the signals a command is stopped by, where the platform has them
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


@contextmanager
def interrupts_as_exceptions() -> Iterator[None]:
    """Within the block, :data:`STOP_SIGNALS` raise :class:`Interrupted` (in the main thread;
    elsewhere the handlers cannot be set and the defaults stay)."""

    def stop(signum: int, frame: object) -> None:
        raise Interrupted(signum)

    previous = {}
    try:
        for s in STOP_SIGNALS:
            previous[s] = signal.signal(s, stop)
    except ValueError:  # not the main thread
        pass
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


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
    for name, source in sources.items():
        if Path(source).is_file() and (_same_file(out, Path(source)) or out.resolve() == Path(source).resolve()):
            raise InputError(f"{flag}: {out} is the {name} file; it is not overwritten (choose another output)")


def check_outputs(targets: Sequence[tuple[Path, str]], sources: Mapping[str, Path | str] | None = None) -> None:
    """Refuse, before any work, an output ``(out, flag)`` that is one of ``sources`` or a
    directory, or whose folder does not exist."""
    for out, flag in targets:
        _refuse_target(out, flag, sources or {})
        if out.is_dir():
            raise InputError(f"{flag}: {out} is a directory")
        if not out.resolve().parent.is_dir():
            raise InputError(f"{flag}: cannot write {out} (its folder does not exist)")


def write_outputs(
    items: Sequence[tuple[Path, str, Callable[[Path], Any]]], sources: Mapping[str, Path | str] | None = None
) -> list[Any]:
    """Each ``writer(path)`` of ``(out, flag, writer)``, all or nothing: every output is
    checked first (not one of the command's ``sources``, flag -> path, so an input file is
    never overwritten; not a directory), then each writer writes a hidden sibling (same
    suffix), and the siblings are renamed to the outputs only when every one is complete.
    On any exception or interrupt the siblings are removed; nothing partial is left."""
    check_outputs([(out, flag) for out, flag, _ in items], sources)
    partials: list[Path] = []
    try:
        results = []
        for out, flag, writer in items:
            partial = out.with_name(f".{out.stem}.{secrets.token_hex(4)}.partial{out.suffix}")
            partials.append(partial)
            try:
                results.append(writer(partial))
            except OSError as exc:
                raise InputError(
                    f"{flag}: cannot write {out} ({exc.__class__.__name__}: {exc.strerror or exc})"
                ) from None
        for partial, (out, _, _) in zip(partials, items):
            os.replace(partial, out)
        return results
    finally:
        for partial in partials:
            if partial.exists():
                partial.unlink()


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
        raise InputError(f"{flag}: cannot write {out} ({exc.__class__.__name__}: {exc.strerror or exc})") from None
