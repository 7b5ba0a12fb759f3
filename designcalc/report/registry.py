"""Section registry: which sections a report has, in which order, from which provider.

A *provider* is a callable ``provider(ctx) -> Section | None`` (``ctx`` a
:class:`ReportContext`). It returns None when its capability does not apply to the case (e.g. no
damper). Built-in providers are registered with :func:`register_section`.

Capabilities developed elsewhere (sizing, modal, run-up, diagnosis) are *optional providers*:
each is named by the module(s) that would implement it and a function ``fn(case)`` returning a
:class:`~designcalc.report.blocks.Section` (or a mapping with ``title`` and ``blocks``) or None.
When the module is not installed, or does not define the function, the section is simply absent:
nothing is faked. An error raised *inside* an existing provider is not hidden (it is a bug). See
``docs/report.md``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable

from . import adapters
from .blocks import Section


@dataclass
class ReportContext:
    """What providers see: the case and a cache shared by the sections of one report (so that a
    simulation run for the results section is reused by any other section)."""

    case: Any
    cache: dict = field(default_factory=dict)
    #: report options given on the command line (e.g. ``measured``: the measured files for the
    #: diagnosis section); a provider that needs an option that is not given is absent
    options: dict = field(default_factory=dict)

    def cached(self, key: str, compute: Callable[[], Any]) -> Any:
        if key not in self.cache:
            self.cache[key] = compute()
        return self.cache[key]

    def step_response(self):
        """The case's simulation result (:func:`designcalc.cli.simulate.simulate_case`), cached."""
        from ..cli.simulate import simulate_case

        return self.cached("step_response", lambda: simulate_case(self.case))


@dataclass(frozen=True)
class SectionProvider:
    key: str
    order: int
    build: Callable[[ReportContext], Section | None]


@dataclass(frozen=True)
class OptionalProvider:
    """A capability that may be absent: try ``modules`` in order for ``function(case)``.

    ``adapter(data, case)`` turns whatever the function returns into a Section (default:
    :meth:`Section.coerce`); the lead can plug one in at merge time. ``options`` names report
    options (:attr:`ReportContext.options`) passed to the function as keyword arguments; when
    one of them is not given, the section is absent (e.g. no diagnosis without measured data).
    """

    key: str
    order: int
    modules: tuple[str, ...]
    function: str
    adapter: Callable[[Any, Any], Section | None] | None = None
    models: tuple[str, ...] = ()  # model kinds it applies to (empty: any)
    options: tuple[str, ...] = ()  # report options it needs (passed as keyword arguments)

    def resolve(self) -> Callable | None:
        """The provider function, or None when no candidate module defines it."""
        for name in self.modules:
            try:
                module = importlib.import_module(name)
            except ModuleNotFoundError as exc:
                # absent only if the missing module is the candidate itself (or a parent);
                # a missing dependency *inside* an existing module is a real error
                if exc.name and (name == exc.name or name.startswith(exc.name + ".")):
                    continue
                raise
            fn = getattr(module, self.function, None)
            if callable(fn):
                return fn
        return None

    def build(self, ctx: ReportContext) -> Section | None:
        if self.models and getattr(getattr(ctx.case, "info", None), "model", None) not in self.models:
            return None
        if any(ctx.options.get(name) is None for name in self.options):
            return None
        fn = self.resolve()
        if fn is None:
            return None
        data = fn(ctx.case, **{name: ctx.options[name] for name in self.options})
        if data is None:
            return None
        if self.adapter is not None:
            return self.adapter(data, ctx.case)
        return Section.coerce(self.key, data)


_PROVIDERS: dict[str, SectionProvider | OptionalProvider] = {}


def register_section(key: str, order: int):
    """Decorator registering ``build(ctx) -> Section | None`` as the provider of section ``key``."""

    def deco(build):
        _PROVIDERS[key] = SectionProvider(key, order, build)
        return build

    return deco


def register_optional(provider: OptionalProvider) -> None:
    """Register a capability-provided section (absent when its module is absent)."""
    _PROVIDERS[provider.key] = provider


def providers() -> list[SectionProvider | OptionalProvider]:
    """All registered providers, in report order."""
    _load_builtin()
    return sorted(_PROVIDERS.values(), key=lambda p: (p.order, p.key))


def build_sections(ctx: ReportContext) -> list[Section]:
    """The sections that apply to ``ctx.case``, in order."""
    out = []
    for provider in providers():
        section = provider.build(ctx)
        if section is not None:
            out.append(section)
    return out


# Capabilities built in other issues. Orders leave room between the built-in sections
# (damper 20, model 30, results 40). Each applies to the model kinds of its own case files.
OPTIONAL_PROVIDERS = (
    OptionalProvider("sizing", 50, ("designcalc.sizing.report", "designcalc.sizing"), "sizing_report_data",
                     adapters.sizing_section, ("rig-sizing",)),
    OptionalProvider("modal", 60, ("designcalc.chain.modal", "designcalc.modal", "designcalc.chain"),
                     "modal_report_data", adapters.modal_section, ("chain",)),
    OptionalProvider("runup", 70, ("designcalc.runup.report", "designcalc.runup"), "runup_report_data",
                     adapters.runup_section, ("runup-sdof",)),
    OptionalProvider("diagnosis", 80, ("designcalc.diagnosis_report",), "diagnosis_report_data",
                     models=("sdof-step", "chain"), options=("measured",)),
)


def _load_builtin() -> None:
    from . import sections_step  # noqa: F401  (registers damper, model, results)

    for p in OPTIONAL_PROVIDERS:
        _PROVIDERS.setdefault(p.key, p)
