"""Command line: ``designcalc VERB CASE.toml --out DIR``.

Exit codes: 0 success; 2 bad input (one line on stderr naming the field, the value and what is
allowed, no traceback); 1 an unexpected internal error (a bug: the traceback is shown).

Each verb lives in its own module of this package and registers itself on :data:`app`.
"""

from __future__ import annotations

import sys

import typer

from ..errors import DesignCalcError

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
        from .. import __version__

        typer.echo(f"designcalc {__version__}")
        raise typer.Exit(0)
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


def fail(message: str) -> None:
    """Print a one-line error and exit with code 2."""
    typer.echo(f"designcalc: error: {message}", err=True)
    raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``designcalc`` console script; returns the exit code."""
    _register_verbs()
    try:
        app(args=argv, prog_name="designcalc")  # standalone mode: ends with SystemExit
    except DesignCalcError as exc:
        typer.echo(f"designcalc: error: {exc}", err=True)
        return 2
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    return 0


def _register_verbs() -> None:
    """Import the verb modules; each registers its command on :data:`app`."""
    from . import simulate  # noqa: F401
    from . import size  # noqa: F401
    from . import modal  # noqa: F401
    from . import runup  # noqa: F401
    from . import report  # noqa: F401
    from . import sweep  # noqa: F401
    from . import diagnose  # noqa: F401


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
