"""Command line: ``designcalc VERB CASE.toml --out DIR``.

Exit codes: 0 success; 2 bad input (one line on stderr naming the field or the file, the value and
what is allowed, no traceback); 1 an unexpected internal error: a bug, reported in one line that
says so (``DESIGNCALC_DEBUG=1`` shows the traceback); 130 interrupted.

The verbs are thin: each parses its options, calls the application layer (:mod:`designcalc.app`)
and prints; each lives in its own module of this package and registers itself on :data:`app`.
"""

from __future__ import annotations

import sys

import typer

from ..app.progress import Progress
from ..errors import DesignCalcError

def _value_display(self, ctx) -> str | None:
    """The help column for a parameter's value, as click prints it: the metavar when one is given,
    nothing for a flag, ``[a|b]`` for a choice, else the type's name in capitals (``PATH``,
    ``INTEGER``; ``...`` when repeated). Replaces typer's ``<bool>``/``<list[Path]>`` labels
    (issue 16)."""
    if self.metavar is not None:
        return None if isinstance(self, typer.core.TyperArgument) else self.metavar
    if getattr(self, "is_flag", False):
        return None
    label = str(self.display_type(ctx)).strip("<>")
    if label == "bool":
        return None
    repeated = label.startswith("list[") or self.nargs != 1
    if label.startswith("list[") and label.endswith("]"):
        label = label[5:-1]
    if "|" not in label:
        label = {"str": "TEXT", "int": "INTEGER", "float": "NUMBER"}.get(label, label.upper())
    else:
        label = f"[{label}]"
    return f"{label} ..." if repeated else label


typer.core.TyperOption.display_type_rich = _value_display
typer.core.TyperArgument.display_type_rich = _value_display


def _plain_help(format_help):
    """``format_help`` of a typer command or group with its help texts read as plain text, not as
    rich markup: ``[deg]`` or ``[rig]`` in a help text is a unit or a case table and is printed as
    written (rich would take it for a style tag and drop it; issue 26). rich's help layout is kept;
    ``typer.rich_utils`` is imported only when help is printed."""

    def plain_format_help(self, ctx, formatter):
        from rich.markup import escape
        from typer import rich_utils

        make = rich_utils._make_rich_text
        if not getattr(make, "plain_help", False):
            def make_plain(*, text: str, style: str = "", markup_mode):
                return make(text=escape(text) if markup_mode == "rich" else text, style=style,
                            markup_mode=markup_mode)

            make_plain.plain_help = True
            rich_utils._make_rich_text = make_plain
        return format_help(self, ctx, formatter)

    return plain_format_help


typer.core.TyperCommand.format_help = _plain_help(typer.core.TyperCommand.format_help)
typer.core.TyperGroup.format_help = _plain_help(typer.core.TyperGroup.format_help)

app = typer.Typer(
    name="designcalc",
    help="Design calculator for the transient torsional dynamics of clutch dampers and drivelines.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback(invoke_without_command=True)
def _root(
    ctx: typer.Context,
    version: bool = typer.Option(False, "--version", help="Print the version and exit.", is_eager=True),
) -> None:
    if version:
        from .._version import __version__

        typer.echo(f"designcalc {__version__}")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


def fail(message: str) -> None:
    """Print a one-line error and exit with code 2."""
    typer.echo(f"designcalc: error: {message}", err=True)
    raise SystemExit(2)


class ProgressBar(Progress):
    """The progress of a verb's long work on stderr (:class:`designcalc.app.progress.Progress`): a
    tqdm bar on a terminal; off a terminal a plain line every few seconds (``designcalc: diagnose:
    3/12 fits (25 %), 41 s``). Call it as ``bar(done, total, label)``; ``close()`` ends it."""

    def __init__(self, what: str, unit: str, stream=None):
        super().__init__(what, unit, stream)


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``designcalc`` console script; returns the exit code."""
    import os

    from ..files.outputs import refusal_leaves_out_as_found
    from .usage import click_exceptions, usage_error_line

    _register_verbs()
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        # not standalone: the parser's errors come here as exceptions, to be printed in one line
        with refusal_leaves_out_as_found():  # a refused run removes the --out it created
            code = app(args=args, prog_name="designcalc", standalone_mode=False)
    except getattr(click_exceptions, "NoArgsIsHelpError", ()) as exc:  # a bare group: its help, as click does
        typer.echo(exc.ctx.get_help())
        return 2
    except click_exceptions.UsageError as exc:
        line = usage_error_line(exc, args, typer.main.get_command(app))
        typer.echo(f"designcalc: error: {_one_line(line)}", err=True)
        return 2
    except typer.Abort:  # end of input at a prompt
        typer.echo("designcalc: interrupted", err=True)
        return 130
    except DesignCalcError as exc:
        typer.echo(f"designcalc: error: {_one_line(exc)}", err=True)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except KeyboardInterrupt:
        typer.echo("designcalc: interrupted", err=True)
        return 130
    except MemoryError:
        typer.echo("designcalc: error: out of memory: the case needs more memory than this machine has; "
                   "shorten the record or coarsen its sampling", err=True)
        return 2
    except Exception as exc:  # a bug: one line that says so, the traceback on request
        if os.environ.get("DESIGNCALC_DEBUG"):
            raise
        where = ""
        tb = exc.__traceback__
        while tb is not None:
            if "designcalc" in tb.tb_frame.f_code.co_filename:
                where = f" at {tb.tb_frame.f_code.co_name} ({os.path.basename(tb.tb_frame.f_code.co_filename)}:{tb.tb_lineno})"
            tb = tb.tb_next
        typer.echo(f"designcalc: internal error (a bug in designcalc, please report it with the case file): "
                   f"{type(exc).__name__}: {_one_line(exc)[:300]}{where}; rerun with DESIGNCALC_DEBUG=1 for "
                   "the traceback", err=True)
        return 1
    return code if isinstance(code, int) else 0  # an Exit's code (--help, --version: 0)


def _register_verbs() -> None:
    """Import the verb modules; each registers its command on :data:`app`."""
    from . import simulate  # noqa: F401
    from . import size  # noqa: F401
    from . import modal  # noqa: F401
    from . import runup  # noqa: F401
    from . import report  # noqa: F401
    from . import sweep  # noqa: F401
    from . import uncertainty  # noqa: F401
    from . import diagnose  # noqa: F401
    from . import fit  # noqa: F401
    from . import damper  # noqa: F401
    from . import cases  # noqa: F401
    from . import new  # noqa: F401


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
