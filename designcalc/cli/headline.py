"""The headline answer every verb prints last, in two to six lines on stdout after its line of
output files: the one place that turns a verb's result into the lines a person reads.

Every number carries a human label (:mod:`designcalc.labels`) and its unit; counts are
integers; times, lengths, pressures and frequencies take an SI prefix (``585.2 ms``, ``539.1 kPa``);
angles are written in degrees. Each function takes the verb's result (or its JSON document) and
returns the lines; :func:`echo` prints them, indented by two spaces.
"""

from __future__ import annotations

import math

import typer

from ..labels import check_label, mechanism_label, metric_label, parameter_label, regime_label, unit_suffix

#: units that take an SI prefix in prose
_PREFIXED = ("s", "m", "Pa", "Hz", "J", "N", "W")
_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))
_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def echo(lines: list[str]) -> None:
    """Print the headline lines on stdout, indented by two spaces."""
    for line in lines:
        typer.echo(f"  {line}")


# ------------------------------------------------------------------------------ numbers
def number(value, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits without trailing zeros; a power of ten as
    ``×10⁻⁹``, never ``e-09``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        return "n/a"
    if value == 0:
        return "0"
    if 1e-3 <= abs(value) < 1e6:
        return _plain(value, digits)
    mantissa, exponent = f"{value:.{digits - 1}e}".split("e")
    return f"{mantissa}×10{str(int(exponent)).translate(_SUPERSCRIPT)}"


def _plain(value: float, digits: int) -> str:
    decimals = max(digits - 1 - int(math.floor(math.log10(abs(value)))), 0)
    text = f"{value:.{decimals}f}"
    return text.rstrip("0").rstrip(".") if "." in text else text


def quantity(value, unit: str | None) -> str:
    """``value`` [``unit``, the outputs' ASCII spelling] with its unit as prose writes it: an SI
    prefix where the unit takes one, an angle in degrees, a normalized unit by its scale."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return number(value)
    if unit == "rad":
        return f"{number(math.degrees(value))}°"
    if unit in _PREFIXED and value != 0:
        scale, prefix = next(((s, p) for s, p in _PREFIXES if abs(value) >= s * (1 - 5e-5)), _PREFIXES[-1])
        return f"{number(value / scale)} {prefix}{unit}"
    text = unit_suffix(unit)
    if not text:
        return number(value)
    return f"{number(value)}{text if text.startswith(('°', '/')) else ' ' + text}"


def _percent(share: float) -> str:
    return "n/a" if share is None or not math.isfinite(share) else f"{number(100 * share, 3)} %"


def _pm(stderr, value) -> str:
    """`` ± 1.2 %`` of a standard error, relative to its value (nothing when unknown)."""
    if stderr is None or not math.isfinite(stderr) or not value:
        return ""
    return f" ± {abs(stderr / value) * 100:.2g} %"


# ------------------------------------------------------------------------------ simulate
def step(metrics: dict, units: dict) -> list[str]:
    """A step response (``metrics.json`` of an ``sdof-step`` case and its ``units``): τ_n, the
    regime times and the impacts."""
    lines = [f"{metric_label('natural_period')}: {quantity(metrics['natural_period'], 's')}; "
             f"{metric_label('theta_bar_initial')}: {quantity(metrics['theta_bar_initial'], units['theta_bar_initial'])}"]
    for r in metrics.get("regimes") or []:
        lines.append(f"{regime_label(r['regime'])}: {number(r['t_start'])} to {number(r['t_end'])} τ_n "
                     f"({quantity(r['t_start_s'], 's')} to {quantity(r['t_end_s'], 's')})")
    for name in ("t_ds_ss", "t_ss_ni"):
        if metrics.get(name) is None:
            lines.append(f"{metric_label(name)}: not observed in the record")
    impacts = len(metrics.get("impact_times") or [])
    pp = metrics.get("p2p_alpha_norm") or []
    lines.append(f"{metric_label('n_impacts')}: {impacts}; complete periods: {len(pp)}"
                 + (f"; {metric_label('p2p_alpha_norm')} in period 1: {quantity(pp[0], 'alpha*tau_n^2/theta_0')}"
                    if pp else ""))
    return lines[:6]


def chain(metrics: dict, units: dict) -> list[str]:
    """A chain simulation (``metrics.json`` of a ``chain`` case and its ``units``): the torque range
    of each coupling and the rattle of each contact."""
    low, high = metrics.get("torque_min") or {}, metrics.get("torque_max") or {}
    ranges = [f"{name} {quantity(low.get(name), units.get(f'torque_min.{name}'))} to "
              f"{quantity(high[name], units.get(f'torque_max.{name}'))}" for name in high]
    lines = [f"torque range: {'; '.join(ranges)}"] if ranges else []
    for contact, r in (metrics.get("rattle") or {}).items():
        lines.append(f"rattle at {contact}: {r['n_impacts']} {metric_label('n_impacts')} "
                     f"({r['n_double_sided']} double-sided, {r['n_single_sided']} single-sided), "
                     f"{metric_label('contact_lost_share_percent')} {number(r['contact_lost_share_percent'], 3)} % "
                     f"from {quantity(r['start'], 's')} to {quantity(r['end'], 's')}")
    if metrics.get("energy_residual_max") is not None and metrics.get("energy_scale"):
        lines.append(f"{metric_label('energy_residual_max')}: "
                     f"{_percent(metrics['energy_residual_max'] / metrics['energy_scale'])} of the energy scale")
    return (lines or [f"{metric_label('n_events')}: {metrics.get('n_events', 0)}"])[:6]


def simulate(result) -> list[str]:
    """The headline of ``designcalc simulate``."""
    if result.case.info.model == "chain":
        return chain(result.metrics, result.units)
    return step(result.metrics, result.units)


# ------------------------------------------------------------------------------ runup
def runup(result) -> list[str]:
    """The headline of ``designcalc runup``: E_max and Ω_p, numerically and by the formula."""
    d = result.metrics
    if d.get("kind") == "dimensional":  # a chain start-up in engineering units
        lines = [f"{metric_label('Emax')}: {quantity(d['Emax_deg'], 'deg')} at {quantity(d['t_p'], 's')}, "
                 f"{metric_label('flywheel_speed_at_peak_rpm')} {number(d['flywheel_speed_at_peak_rpm'])} rpm, "
                 f"{metric_label('firing_frequency_at_peak_hz')} {quantity(d['firing_frequency_at_peak_hz'], 'Hz')}"]
        if d.get("Emax_formula") is not None:
            lines.append(f"{metric_label('Emax_formula')}: {quantity(d['Emax_formula_deg'], 'deg')} at "
                         f"{quantity(d['firing_frequency_formula_hz'], 'Hz')} "
                         f"({metric_label('formula_error')} {100 * d['formula_error']:+.1f} %)")
        if not d.get("dimensionless_applies"):
            lines.append(f"Li's dimensionless model does not describe this case "
                         f"({len(d.get('notes') or [])} departures, in runup.json)")
        return lines
    return [f"{metric_label('Emax')} (dimensionless angle of the run-up model): {number(d['Emax'])} at "
            f"{metric_label('Omega_p')} = {quantity(d['Omega_p'], 'omega/omega_1')}",
            f"{metric_label('Emax_formula')}: {number(d['Emax_formula'])} at {quantity(d['Omega_p_formula'], 'omega/omega_1')} "
            f"({metric_label('formula_error')} {100 * d['formula_error']:+.1f} %)",
            f"{metric_label('Emax_slowflow')}: {number(d['Emax_slowflow'])} at "
            f"{quantity(d['Omega_p_slowflow'], 'omega/omega_1')}"]


# ------------------------------------------------------------------------------ size
def _check(c: dict) -> str:
    sign = {"min": "≥", "max": "≤", "target": "≈"}.get(c["kind"], "vs")
    unit = c["unit"] or "-"
    text = f"{check_label(c['name'])} {quantity(c['value'], unit)} {sign} {quantity(c['limit'], unit)}"
    if c["kind"] == "target" and c.get("tolerance") is not None:
        text += f" (± {100 * c['tolerance']:.3g} %)"
    return f"{text} {'pass' if c['passed'] else 'FAIL'}"


def size(document: dict) -> list[str]:
    """The headline of ``designcalc size``: the design checks, pass or fail with their values
    (``sizing.json`` ``checks``), failed ones first, three a line."""
    checks = document["checks"]
    failed = [c for c in checks if not c["passed"]]
    ordered = failed + [c for c in checks if c["passed"]]
    lines = [f"design checks: {len(checks) - len(failed)} of {len(checks)} passed"
             + (f", {len(failed)} failed" if failed else "")]
    for k in range(0, len(ordered), 3):
        lines.append("; ".join(_check(c) for c in ordered[k:k + 3]))
    return lines[:6]


# ------------------------------------------------------------------------------ modal
def modal(result) -> list[str]:
    """The headline of ``designcalc modal``: the natural frequencies of each stage (drive and coast
    together when they are the same)."""
    groups: dict = {}
    for s in result.output:
        key = tuple(f"{f:.4g}" for f in s.frequencies_hz)
        stage, _, side = s.label.rpartition(" ")
        groups.setdefault((stage or s.label, key), []).append(side if stage else "")
    lines = []
    for (stage, key), sides in groups.items():
        which = " and ".join(x for x in sides if x)
        lines.append(f"natural frequencies, {stage}{' ' + which if which else ''}: {', '.join(key)} Hz")
    if len(lines) > 6:
        lines = lines[:5] + [f"and {len(lines) - 5} more states (modal.json)"]
    return lines


# ------------------------------------------------------------------------------ sweep, uncertainty
def sweep(summary) -> list[str]:
    """The headline of ``designcalc sweep``: the rows and the range of the model's main metric."""
    lines = [f"rows: {summary.n_points} ({summary.n_points - summary.n_failed} without error, "
             f"{summary.n_failed} failed)"]
    if summary.main_range is not None:
        name, low, high, unit, n = summary.main_range
        lines.append(f"{metric_label(name)}: {quantity(low, unit)} to {quantity(high, unit)} over {n} points")
    else:
        lines.append("no point has the main metric of the model")
    return lines


def uncertainty(document: dict) -> list[str]:
    """The headline of ``designcalc uncertainty`` (``summary.json``): the probability of each
    ``--limit`` and the largest sensitivity of each limited metric (or of the main metrics)."""
    lines = []
    for lim in document.get("limits") or []:
        unit = _metric_unit(lim["metric"], document["model"])
        lines.append(f"probability of {metric_label(lim['metric'])} {lim['op']} {quantity(lim['value'], unit)}: "
                     f"{_percent(lim['probability'])} of {lim['n']} runs"
                     + (f" ({_percent(lim['p_null'])} without the metric)" if lim.get("p_null") else ""))
    from ..uncertainty.sensitivity import ranked_tolerances, strength

    limited = list(dict.fromkeys(lim["metric"] for lim in document.get("limits") or []))
    main = [m for m in ("t_ss_ni", "Emax", "natural_period") if m in document.get("metrics", {})][:1]
    for metric in limited or main:
        ranked = ranked_tolerances(document, metric)
        if ranked and strength(ranked[0][1]) >= 0:
            path, e = ranked[0]
            index = (f"Sobol' total index S_T = {e['ST']:.2f}" if "ST" in e
                     else f"Spearman rank correlation ρ = {e['rho']:+.2f}")
            lines.append(f"largest sensitivity of {metric_label(metric)}: {parameter_label(path)}, {index}")
    return (lines or ["no limits given (--limit) and no sensitivities"])[:6]


def _metric_unit(metric: str, model: str) -> str:
    """The unit of a metric (a sweep column) of a model kind."""
    from ..app.analyses import sweep_units
    from ..sweep import column_unit

    return column_unit(metric, sweep_units(model))


# ------------------------------------------------------------------------------ fit
def _target_label(t: dict) -> str:
    label = metric_label(t["metric"])
    if t.get("index") is not None:
        label += f", period {t['index']}" if t["metric"].startswith("p2p") else f", element {t['index']}"
    return label


def _goal(t: dict) -> str:
    from ..fit.solve import goal_text

    return goal_text(t, lambda v: quantity(v, t.get("unit")))


def _parameters(params: dict) -> str:
    return "; ".join(f"{parameter_label(name)} {quantity(p['value'], _ascii(p.get('unit')))}{_pm(p.get('stderr'), p['value'])}"
                     + (" (at a bound)" if p.get("at_bound") else "")
                     for name, p in params.items())


def _ascii(unit: str | None) -> str:
    from ..files.output_units import ascii_unit

    return ascii_unit(unit) if unit else "-"


def fit(document: dict) -> list[str]:
    """The headline of ``designcalc fit`` (``fit.json``): the fitted parameters with their values
    and units, and whether the targets were met (with the targets missed and why when not)."""
    from ..fit.solve import STATUS_TEXT

    targets = {k: t for k, t in document["targets"].items() if not t.get("held_out")}  # the fitted ones
    n_met = sum(bool(t["met"]) for t in targets.values())
    lines = [f"fitted parameters: {_parameters(document['parameters'])}",
             f"targets met: {n_met} of {len(targets)} ({STATUS_TEXT[document['status']]})"]
    missed = [t for t in targets.values() if not t["met"]]
    for t in missed[:3]:
        residual = t.get("residual")
        lines.append(f"not met: {_target_label(t)} {quantity(t['achieved'], t.get('unit'))} against {_goal(t)}"
                     + (f" ({number(abs(residual), 2)} σ off)" if residual is not None and math.isfinite(residual) else ""))
    if len(missed) > 3:
        lines.append(f"and {len(missed) - 3} more targets not met (fit.json)")
    for c in (document.get("conflicts") or [])[:1]:
        lines.append(f"conflict: {c['message']}")
    if not document.get("converged", True) and document["status"] != "met":
        lines.append(f"search: {document.get('message')}")
    return lines[:6]


# ------------------------------------------------------------------------------ diagnose
def _causes(document: dict) -> str:
    causes = document.get("causes") or []
    return " and ".join(mechanism_label(c) for c in causes) if causes else "none named"


def diagnose(document: dict) -> list[str]:
    """The headline of ``designcalc diagnose`` (``diagnosis.json``): the causes with their fitted
    values and units, the discovered terms, the verdict and the gain on held-out data."""
    lines = [f"cause: {_causes(document)}"]
    if document.get("parameters"):
        lines.append(f"fitted: {_parameters(document['parameters'])}")
    ext = document.get("extension") or []
    if ext:
        lines.append("data-driven extra torque (not a cause): "
                     + "; ".join(f"{e.get('description') or e['term']} {quantity(e['value'], _ascii(e.get('unit')))}"
                                 for e in ext[:3]))
    verdict = f"verdict: {document['verdict']}"
    if document.get("gain") is not None:
        verdict += f"; gain on held-out data: {_percent(document['gain'])}"
    noise = document.get("noise")
    if isinstance(noise, dict) and noise.get("level") is not None:
        verdict += f"; noise level {quantity(noise['level'], _ascii(noise.get('unit')))}"
    lines.append(verdict)
    return lines[:6]


def diagnose_metrics(document: dict) -> list[str]:
    """The headline of ``designcalc diagnose --measured-metrics``: the causes with their fitted
    values, the verdict, the gain on the held-out metrics and the metrics still missed."""
    lines = [f"cause: {_causes(document)}"]
    if document.get("parameters"):
        lines.append(f"fitted: {_parameters(document['parameters'])}")
    lines.append(f"verdict: {document['verdict']}; gain on the held-out metrics: {_percent(document['gain'])}")
    missed = document.get("unexplained") or []
    if missed:
        rows = {t["name"]: t for t in document.get("targets") or []}
        names = [(_target_label(rows[u["target"]]) if u["target"] in rows else u["target"]) for u in missed]
        lines.append(f"missed by more than 2 σ: {'; '.join(names[:4])}" + (f"; and {len(names) - 4} more" if len(names) > 4 else ""))
    return lines


# ------------------------------------------------------------------------------ damper, report, cases
def damper_fit(result) -> list[str]:
    """The headline of ``designcalc damper fit``: each stage's angles, stiffness (per degree, as
    datasheets give it) and hysteresis, and the residual."""
    f = result.fit
    lines = []
    for n, s in enumerate(f.stages[:4], start=1):
        k = math.radians(s.stiffness.value)  # N·m/rad -> N·m/deg
        lines.append(f"stage {n}: {quantity(s.lower.value, 'rad')} to {quantity(s.upper.value, 'rad')}, "
                     f"stiffness {number(k)} N·m/°{_pm(s.stiffness.se, s.stiffness.value)}, "
                     f"hysteresis H {quantity(s.hysteresis.value, 'N*m')}{_pm(s.hysteresis.se, s.hysteresis.value)}")
    if len(f.stages) > 4:
        lines.append(f"and {len(f.stages) - 4} more stages (damper_fit.json)")
    span = f.torque_range[1] - f.torque_range[0]
    lines.append(f"stages: {f.n_stages} ({'chosen by the evidence, BIC' if f.requested is None else 'as requested'}); "
                 f"residual RMS {quantity(f.residual_rms, 'N*m')}"
                 + (f" ({_percent(f.residual_rms / span)} of the torque range)" if span > 0 else ""))
    return lines


def damper_plot(dampers) -> list[str]:
    """The headline of ``designcalc damper plot``: each damper's clearance and the range of its
    stage stiffnesses, its angle and torque range and its hysteresis (``dampers``: (label,
    ClutchDamper) pairs)."""
    lines = []
    for label, d in dampers[:3]:
        stages = [s for s in d.stages if s.number and not s.preload and math.isfinite(s.stiffness)]
        clear = d.clearance
        text = f"clutch {label}: {len(stages)} stages"
        if stages:
            ks = [math.radians(s.stiffness) for s in stages]
            text += f", stiffness {number(min(ks))} to {number(max(ks))} N·m/°"
        text += (f", clearance {quantity(clear[0], 'rad')} to {quantity(clear[1], 'rad')}" if clear
                 else ", no clearance")
        lines.append(text)
        x, y, h = d.elastic_angles, d.elastic_torques, d.hysteresis_torques
        lines.append(f"  elastic torque T_K {quantity(float(y[0]), 'N*m')} at {quantity(float(x[0]), 'rad')} to "
                     f"{quantity(float(y[-1]), 'N*m')} at {quantity(float(x[-1]), 'rad')}; hysteresis H "
                     f"{quantity(float(h.min()), 'N*m')} to {quantity(float(h.max()), 'N*m')}")
    return lines


def report(case, results: dict) -> list[str]:
    """The headline of ``designcalc report``: that of the case's own analysis, as the report
    computed it (``results``: analysis name -> Result)."""
    from ..app.analyses import DEFAULT_ANALYSIS

    order = [DEFAULT_ANALYSIS.get(case.info.model), "simulate", "runup", "size", "modal"]
    for name in order:
        if name in results:
            return HEADLINES[name](results[name])
    return []


#: analysis -> the headline of its Result
HEADLINES = {"simulate": simulate, "runup": runup, "size": lambda r: size(r.metrics), "modal": modal}
