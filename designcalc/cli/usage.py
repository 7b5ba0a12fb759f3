"""One line for a command-line parsing error (issue 26 item 7).

The parser (typer's click) reports a bad command line as a usage error; in standalone mode it
prints a 5-6 line box. :func:`usage_error_line` turns each kind into the one line every other
refusal prints, naming the option (or argument, or verb), the value given and what is allowed:

- a value the option's type refuses (``--samples 1e9``): the option, the value, the type's rule;
- a required option or argument not given (``--out``, ``CASE.toml``): its name and its metavar;
- an option given without its value (``--jobs`` last): the option and what it takes;
- an unknown option (``--bogus``): the option and the verb's options;
- an unknown verb (``frobnicate``): the word and the verbs;
- extra arguments: the arguments and the verb's usage.
"""

from __future__ import annotations

import importlib

import typer

#: the parser's exceptions module: typer's vendored click (typer >= 0.20) or click itself
click_exceptions = importlib.import_module(typer.BadParameter.__module__)

#: pydantic error type (typer converts option values with pydantic) -> what is allowed
_TYPE_RULES = {
    "int_parsing": "must be a whole number (an integer, e.g. 100)",
    "int_from_float": "must be a whole number (an integer, e.g. 100)",
    "float_parsing": "must be a number (e.g. 0.5 or 1e-3)",
    "bool_parsing": "must be true or false",
    "finite_number": "must be a finite number",
}


def _param_name(param) -> str:
    opts = getattr(param, "opts", None) or []
    if getattr(param, "param_type_name", "") == "option" and opts:
        return max(opts, key=len)
    return param.metavar or param.name.upper()


def _param_metavar(param, ctx) -> str:
    """What the option takes, as its help column shows it (``DIR``, ``INTEGER``)."""
    shown = None
    if hasattr(param, "display_type_rich"):
        try:
            shown = param.display_type_rich(ctx)
        except Exception:  # noqa: BLE001 - help formatting varies between typer versions; fall back
            shown = None
    return str(getattr(param, "metavar", None) or shown or "VALUE").strip("{}")


def _resolve(root, argv: list[str]):
    """The (sub)command ``argv`` names and its path (``designcalc damper fit``), for an error the
    parser raised without a context."""
    command, path = root, ["designcalc"]
    for token in argv:
        sub = getattr(command, "commands", {}).get(token)
        if sub is None:
            if not token.startswith("-") and getattr(command, "commands", None):
                break
            continue
        command, path = sub, path + [token]
    return command, " ".join(path)


def _given(argv: list[str], opts: list[str]) -> str | None:
    """The value given to an option on the command line (the last one when repeated)."""
    value = None
    for i, token in enumerate(argv):
        for opt in opts:
            if token == opt and i + 1 < len(argv):
                value = argv[i + 1]
            elif token.startswith(opt + "="):
                value = token[len(opt) + 1:]
    return value


def _command_path(ctx) -> str:
    return ctx.command_path if ctx is not None else "designcalc"


def _options_of(ctx) -> list[str]:
    names: list[str] = []
    for param in getattr(ctx.command, "params", []) if ctx is not None else []:
        if getattr(param, "param_type_name", "") == "option":
            names.extend(o for o in param.opts if o.startswith("--"))
    return names + ["--help"]


def _bad_value(exc, argv: list[str]) -> str:
    param, ctx = exc.param, exc.ctx
    name = _param_name(param)
    value = None
    allowed = exc.message
    cause = exc.__cause__
    errors = getattr(cause, "errors", None)
    if callable(errors):
        try:
            first = errors()[0]
        except Exception:  # noqa: BLE001 - not a pydantic error after all
            first = None
        if first is not None:
            value = first.get("input")
            allowed = _TYPE_RULES.get(first.get("type"), first.get("msg", exc.message))
    if value is None:
        value = _given(argv, list(getattr(param, "opts", []) or []))
    shown = "(not given)" if value is None else repr(value)
    return f"option '{name}' = {shown}: {allowed}"


def usage_error_line(exc: click_exceptions.UsageError, argv: list[str], root=None) -> str:
    """The one line (without the ``designcalc: error:`` prefix) for a parsing error of ``argv``;
    ``root`` is the top click command, to find the verb of an error raised without a context."""
    ctx = exc.ctx
    where = _command_path(ctx)
    command = ctx.command if ctx is not None else None
    if ctx is None and root is not None:
        command, where = _resolve(root, argv)
    help_hint = f"(see {where} --help)"
    verb = where.partition(" ")[2]  # the line starts "designcalc: error: ", the verb follows
    lead = f"{verb}: " if verb else ""
    if isinstance(exc, click_exceptions.MissingParameter) and exc.param is not None:
        name = _param_name(exc.param)
        kind = "option" if getattr(exc.param, "param_type_name", "") == "option" else "argument"
        takes = f" {_param_metavar(exc.param, ctx)}" if kind == "option" else ""
        return f"{lead}{kind} '{name}' is required and was not given: give {name}{takes} {help_hint}"
    if isinstance(exc, click_exceptions.BadParameter) and exc.param is not None:
        return f"{lead}{_bad_value(exc, argv)} {help_hint}"
    if isinstance(exc, click_exceptions.NoSuchOption):
        return (f"{lead}option '{exc.option_name}' is unknown: the options of {where} are "
                f"{', '.join(_options_of(ctx))}")
    if isinstance(exc, click_exceptions.BadOptionUsage):
        param = next((p for p in getattr(command, "params", []) if exc.option_name in getattr(p, "opts", [])),
                     None)
        takes = _param_metavar(param, ctx) if param is not None else "a value"
        return f"{lead}option '{exc.option_name}' = (no value): it takes {takes} {help_hint}"
    message = " ".join(str(exc.message).split())
    if message.startswith("No such command") and ctx is not None and hasattr(ctx.command, "list_commands"):
        word = message.split("'")[1] if message.count("'") >= 2 else message
        verbs = ", ".join(ctx.command.list_commands(ctx))
        return f"{lead}command '{word}' is unknown: the commands are {verbs}"
    if message.startswith("Got unexpected extra argument") and ctx is not None:
        extra = message[message.rfind("(") + 1:message.rfind(")")] if "(" in message else message
        usage = " ".join(p.strip("{}") for p in ctx.command.collect_usage_pieces(ctx))
        return f"{lead}extra argument(s) '{extra}' given: the usage is {where} {usage} {help_hint}"
    return f"{lead}{message} {help_hint}"
