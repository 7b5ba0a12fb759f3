"""Report section "Tolerances and robustness" (``designcalc report CASE --uncertainty DIR``): the
tolerance table, the sentence a designer needs per limit ("t_ss_ni > 16 in 23 % of builds; 81 % of
its variance comes from damper.hysteresis_scale"), the bands of the metrics, the limits, the
peak-to-peak values per period with their 5-95 % bands over the nominal values, and the
sensitivity bar chart, and the regime map over two tolerances (the DS, SS and NI durations and the
probabilities of the limits on the transitions per cell). Reads the ``summary.json`` document of
``designcalc uncertainty`` (:mod:`designcalc.uncertainty.summary`) and, for the map, its
:class:`designcalc.uncertainty.regime_map.RegimeMap` computed by the caller from the samples
(report option ``uncertainty_map``); the template only formats."""

from __future__ import annotations

import re

from ..blocks import Column, Paragraph, Section, Table, Value
from ..figures import figure_block, pyplot
from ...labels import is_count, metric_label, path_label, plural
from ..render import DISPLAY_UNITS, format_value, in_display_unit, pretty_unit

REFERENCES = (
    "McKay, M. D., Beckman, R. J., Conover, W. J. (1979). A comparison of three methods for selecting values "
    "of input variables in the analysis of output from a computer code. Technometrics 21(2), 239-245.",
    "Saltelli, A., Annoni, P., Azzini, I., Campolongo, F., Ratto, M., Tarantola, S. (2010). Variance based "
    "sensitivity analysis of model output. Design and estimator for the total sensitivity index. Computer "
    "Physics Communications 181, 259-270.",
)
#: display kind (designcalc.report.render.DISPLAY_UNITS) of the ASCII SI units of summary.json
KIND_OF_UNIT = {"s": "time", "rad": "angle", "N*m": "torque", "kg*m^2": "inertia", "N*m/rad": "stiffness",
                "N*m*s/rad": "damping", "rad/s": "angular_velocity", "rad/s^2": "angular_acceleration",
                "Hz": "frequency", "m": "length", "kg": "mass", "Pa": "pressure", "N": "force",
                "N/m": "linear_stiffness"}
_DESIGN = {"lhs": "a Latin hypercube (McKay et al. 1979)", "sobol": "a scrambled Sobol' sequence",
           "saltelli": "the Saltelli design of the Sobol' indices (Saltelli et al. 2010)"}
_OP = {">": ">", ">=": "≥", "<": "<", "<=": "≤"}
#: at most this many metrics in the sensitivity chart
MAX_CHART_METRICS = 4


def section(bundle) -> Section | None:
    doc = bundle.uncertainty
    if doc is None:
        return None
    return uncertainty_section(doc, bundle.uncertainty_map)


def _cell(value, unit: str, count: bool = False):
    """An SI value as a cell in the display unit of its kind (a plain number when dimensionless;
    a whole number for a ``count``)."""
    if value is None:
        return None
    kind = KIND_OF_UNIT.get(unit)
    return Value(value, kind) if kind else Value(value, None, count=count)


def _metric_unit(doc: dict, name: str) -> str:
    key = f"metrics.{name}.mean" if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name) else f'metrics["{name}"].mean'
    return doc["units"].get(key, "-")


def _pct(p) -> str:
    if p is None:
        return "—"
    return f"{100 * p:.3g} %" if 0 < p < 0.01 or 0.99 < p < 1 else f"{100 * p:.0f} %"


_PRETTY = {"*": "·", "^2": "²", "^3": "³"}


def _unit(t: dict) -> str:
    """The tolerance's SI unit for print ("kg·m²"; "" when dimensionless)."""
    unit = t["unit"] if t["unit"] not in ("", "-") else ""
    for a, b in _PRETTY.items():
        unit = unit.replace(a, b)
    return unit


def _params(t: dict) -> str:
    p, unit = t["parameters"], _unit(t)
    q = (lambda x: format_value(float(f"{x:.4g}"), unit))
    if t["distribution"] == "relative-normal":
        return f"mean {q(p['mean'])} (the case's value), SD {p['sd_percent']:.3g} % ({q(p['sd'])})"
    if t["distribution"] == "normal":
        return f"mean {q(p['mean'])}, SD {q(p['sd'])}"
    if t["distribution"] == "uniform":
        return f"{q(p['low'])} … {q(p['high'])}"
    return f"{q(p['low'])} … {q(p['high'])}, mode {q(p['mode'])}"


def _truncation(t: dict) -> str:
    tr = t.get("truncation")
    if tr is None:
        return "bounded"
    unit, sd = _unit(t), t["parameters"]["sd"]
    # the bound found by bisection, to a millionth of the SD (a bound "> 0" prints as 0)
    cut = [f"{'below' if side == 'low' else 'above'} {round(tr[side] / (1e-6 * sd)) * 1e-6 * sd:.4g} {unit}".rstrip()
           for side in ("low", "high") if tr[f"{side}_reason"] == "validity"]
    if not cut:
        return "±8 SD only"
    return f"where the case is invalid ({', '.join(cut)}): {_pct(tr['mass'])} of the normal"


def sentence(doc: dict, limit: dict) -> str:
    """The designer's sentence of one limit: how often it is exceeded and where the metric's
    variance (or, without a Saltelli design, its strongest rank correlation) comes from."""
    name = limit["metric"]
    text = f"{metric_label(name)} {_OP[limit['op']]} {limit['value']:.4g} in {_pct(limit['probability'])} of builds"
    if limit.get("p_null"):
        text += f" (no value, i.e. not observed within the record, in {_pct(limit['p_null'])})"
    sens = doc["sensitivity"]
    ind = sens["indices"].get(name)
    if ind:
        if sens["method"] == "sobol":
            path, best = max(ind.items(), key=lambda kv: kv[1]["S1"])
            text += (f"; {100 * max(best['S1'], 0.0):.0f} % of its variance comes from {path_label(path)} alone "
                     f"(S1 ± {100 * best['S1_conf']:.0f} %, {100 * min(max(best['ST'], 0.0), 1.0):.0f} % with interactions)")
        else:
            path, best = max(ind.items(), key=lambda kv: abs(kv[1]["rho"] or 0.0))
            text += f"; it follows {path_label(path)} most closely (Spearman ρ = {best['rho']:.2f})"
    elif sens.get("rank_fallback", {}).get(name):
        path, best = max(sens["rank_fallback"][name].items(), key=lambda kv: abs(kv[1]["rho"] or 0.0))
        text += (f"; it follows {path_label(path)} most closely (Spearman ρ = {best['rho']:.2f}; no Sobol' indices: "
                 "they need a value in every run)")
    elif name in sens.get("missing", {}):
        text += f"; no sensitivity ({sens['missing'][name]})"
    return text + "."


def uncertainty_section(doc: dict, regime_map=None) -> Section:
    """The section from a ``summary.json`` document (and the regime map, when given: a
    :class:`designcalc.uncertainty.regime_map.RegimeMap`, or a string saying why there is none)."""
    s = doc["samples"]
    design = _DESIGN.get(s["design"], s["design"])
    runs = (f"{s['n_base']} base samples, {s['n_rows']} runs" if s["design"] == "saltelli"
            else f"{s['n_rows']} samples")
    blocks: list = [Paragraph(
        f"{plural(len(doc['tolerances']), 'tolerance')} as distributions over built parts: {runs} drawn by {design} "
        f"(seed {s['seed']}), each run as the case's own analysis; {plural(s['n_failed'], 'run')} failed. The "
        f"statistics use {plural(s['n_statistics'], 'run')}.", emphasis=s["n_failed"] > 0)]
    for lim in doc["limits"]:
        blocks.append(Paragraph(sentence(doc, lim), emphasis=True))
    blocks.append(Table(
        [Column("parameter"), Column("distribution"), Column("parameters"), Column("nominal"), Column("truncated")],
        [[path_label(t["path"]), t["distribution"], _params(t), _cell(t["nominal"], t["unit"]), _truncation(t)]
         for t in doc["tolerances"]],
        caption="Tolerances. A normal is truncated where the case becomes invalid (e.g. no negative friction) and "
                "at ±8 SD; values are drawn by the inverse CDF of the (truncated) distribution."))
    rows = []
    for name, m in doc["metrics"].items():
        if "mean" not in m or m.get("std") is None or m["std"] <= 1e-9 * max(abs(m["mean"]), 1e-300):
            continue  # constant over the builds (to rounding)
        unit = _metric_unit(doc, name)
        rows.append([metric_label(name), _cell(m["nominal"], unit, is_count(name)), _cell(m["mean"], unit),
                     _cell(m["std"], unit),
                     *(_cell(m[q], unit, is_count(name)) for q in ("q05", "q50", "q95")), _pct(m["p_null"])])
    if rows:
        blocks.append(Table(
            [Column("metric"), Column("nominal"), Column("mean"), Column("std"), Column("5 %"), Column("50 %"),
             Column("95 %"), Column("no value")], rows,
            caption="Metric bands over the builds: the nominal case, mean, standard deviation and the 5, 50 and 95 % "
                    "quantiles over the runs with a value; 'no value': the share of runs where the metric is not "
                    "observed (e.g. no SS→NI transition within the record). Metrics constant over the builds are "
                    "left out. Normalized times in t̄ = t/τ_n."))
    if doc["limits"]:
        blocks.append(Table(
            [Column("limit"), Column("probability"), Column("no value"), Column("runs")],
            [[lim["limit"], _pct(lim["probability"]), _pct(lim["p_null"]), lim["n"]]
             for lim in doc["limits"]],
            caption="Probabilities of the limits over the builds (runs with a value meeting the condition; "
                    "'no value' beside it)."))
    band = _band_figure(doc)
    if band is not None:
        blocks.append(band)
    chart = _sensitivity_figure(doc)
    if chart is not None:
        blocks.append(chart)
    if isinstance(regime_map, str):
        blocks.append(Paragraph(f"No regime map: {regime_map}."))
    elif regime_map is not None:
        blocks.extend(regime_map_figures(regime_map))
    return Section("uncertainty", "Tolerances and robustness", blocks, references=REFERENCES,
                   summary=[Paragraph(sentence(doc, lim)) for lim in doc.get("limits") or ()])


def _band_figure(doc: dict):
    """Peak-to-peak normalized acceleration per period: nominal and the 5-95 % band."""
    per = {}
    for name, m in doc["metrics"].items():
        g = re.fullmatch(r"p2p_alpha_norm_p(\d+)", name)
        if g and m.get("q05") is not None:
            per[int(g.group(1))] = m
    if len(per) < 2:
        return None
    ks = sorted(per)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 2.8))
    ax.fill_between(ks, [per[k]["q05"] for k in ks], [per[k]["q95"] for k in ks], alpha=0.3, label="5–95 % of builds")
    ax.plot(ks, [per[k]["q50"] for k in ks], "--", label="median")
    nominal = [(k, per[k]["nominal"]) for k in ks if per[k]["nominal"] is not None]
    if nominal:
        ax.plot(*zip(*nominal), "o-", color="black", label="nominal")
    ax.set_xlabel("period K")
    ax.set_ylabel("P-P of θ̄'' in period K")
    ax.set_xticks(ks)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return figure_block(fig, "Peak-to-peak normalized acceleration θ̄'' = θ̈ τ_n²/θ_0+ per period (Krak 2016, "
                             "Eq. 14d): the nominal case and the band of 90 % of the builds.",
                        "peak-to-peak acceleration bands per period")


def _chart_metrics(doc: dict) -> list[str]:
    ind = doc["sensitivity"]["indices"]
    names = [lim["metric"] for lim in doc["limits"] if lim["metric"] in ind]
    for preferred in ("t_ds_ss", "t_ss_ni", "p2p_alpha_norm_p1", "p2p_torque_p1", "Emax", "Omega_p", "natural_period"):
        if preferred in ind:
            names.append(preferred)
    names += list(ind)
    return list(dict.fromkeys(names))[:MAX_CHART_METRICS]


def _sensitivity_figure(doc: dict):
    sens = doc["sensitivity"]
    names = _chart_metrics(doc)
    if not names:
        return None
    paths = [t["path"] for t in doc["tolerances"]]
    plt = pyplot()
    ncols = min(2, len(names))
    nrows = -(-len(names) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5, nrows * (0.9 + 0.4 * len(paths)) + 0.3),
                             sharey=True, squeeze=False)
    y = range(len(paths))
    flat = [ax for row in axes for ax in row]
    for ax in flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(flat, names):
        ind = sens["indices"][name]
        if sens["method"] == "sobol":
            s1 = [ind[p]["S1"] for p in paths]
            st = [ind[p]["ST"] for p in paths]
            ax.barh([k + 0.2 for k in y], st, height=0.4, xerr=[abs(ind[p]["ST_conf"]) for p in paths], label="ST")
            ax.barh([k - 0.2 for k in y], s1, height=0.4, xerr=[abs(ind[p]["S1_conf"]) for p in paths], label="S1")
            ax.set_xlim(-0.05, 1.05)
        else:
            rho = [ind[p]["rho"] or 0.0 for p in paths]
            lo = [max(0.0, (ind[p]["rho"] or 0.0) - (ind[p]["rho_low"] or 0.0)) for p in paths]
            hi = [max(0.0, (ind[p]["rho_high"] or 0.0) - (ind[p]["rho"] or 0.0)) for p in paths]
            ax.barh(list(y), rho, height=0.5, xerr=[lo, hi])
            ax.set_xlim(-1.05, 1.05)
            ax.axvline(0, color="black", lw=0.6)
        ax.set_title(metric_label(name), fontsize=9)
        ax.grid(True, axis="x", alpha=0.3)
    axes[0][0].set_yticks(list(y))
    axes[0][0].set_yticklabels([path_label(p) for p in paths], fontsize=8)
    if sens["method"] == "sobol":
        flat[len(names) - 1].legend(fontsize=8)
        caption = ("Sensitivity: first-order (S1, the share of the metric's variance a tolerance explains alone) "
                   "and total (ST, with interactions) Sobol' indices with their 95 % intervals (Saltelli et al. "
                   "2010 estimators).")
    else:
        caption = ("Sensitivity: Spearman rank correlation ρ of each metric with each tolerance and its 95 % "
                   "interval. A rank correlation measures a monotone dependence, not a share of variance (the "
                   "Saltelli design gives Sobol' indices).")
    fig.tight_layout()
    return figure_block(fig, caption, "sensitivity bar chart")


# ------------------------------------------------------------------------------ regime map
_REGIME_NAMES = {"DS": "DS (double-sided impacts)", "SS": "SS (single-sided impacts)", "NI": "NI (no impacts)"}


def _axis(values, unit: str):
    """Bin edges [SI] in the display unit of their kind, and the axis unit for print."""
    kind = KIND_OF_UNIT.get(unit)
    if kind:
        return [in_display_unit(v, kind) for v in values], DISPLAY_UNITS[kind][1]
    return [float(v) for v in values], ("-" if unit in ("", "-") else pretty_unit(unit))


def _bins_text(m) -> str:
    nonzero = m.count[m.count > 0]
    lo, hi = (int(nonzero.min()), int(nonzero.max())) if nonzero.size else (0, 0)
    empty = int((m.count == 0).sum())
    share = (f"1/{m.shape[1]}" if m.shape[0] == m.shape[1] else
             f"1/{m.shape[1]} ({path_label(m.x_path)}) or 1/{m.shape[0]} ({path_label(m.y_path)})")
    per_cell = f"{lo}–{hi}" if lo != hi else f"{lo}"
    text = (f"{m.shape[1]} × {m.shape[0]} cells: quantile bins of {path_label(m.x_path)} and "
            f"{path_label(m.y_path)} (each bin of a parameter holds {share} of the {m.n_runs} runs), {per_cell} runs "
            f"a cell")
    if empty:
        text += f", {plural(empty, 'cell')} empty"
    if m.n_failed:
        text += f"; {plural(m.n_failed, 'failed run')} left out"
    if m.n_ab:
        text += (f"; the {m.n_ab} rows AB of the Saltelli design are not used (they repeat "
                 f"coordinates of the independent rows A and B)")
    return text


def _map_panel(fig, ax, m, values, notes, label, vmin=None, vmax=None, cmap="viridis"):
    import numpy as np

    xe, xu = _axis(m.x_edges, m.x_unit)
    ye, yu = _axis(m.y_edges, m.y_unit)
    mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(values), cmap=cmap, vmin=vmin, vmax=vmax, shading="flat",
                         edgecolors="face", linewidth=0.2)
    cbar = fig.colorbar(mesh, ax=ax)
    cbar.set_label(label, fontsize=8)
    cbar.ax.tick_params(labelsize=7)
    # a label only where it fits its cell (quantile bins differ in width): the size of the axes in
    # points, each cell's share of it, the text at about 0.6 em a character and 1.3 em high
    box = ax.get_position()
    width_pt, height_pt = box.width * fig.get_figwidth() * 72, box.height * fig.get_figheight() * 72
    fontsize = 6.5
    drawn = True
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            cell_w = width_pt * abs(xe[j + 1] - xe[j]) / abs(xe[-1] - xe[0])
            cell_h = height_pt * abs(ye[i + 1] - ye[i]) / abs(ye[-1] - ye[0])
            if len(notes[i][j]) * 0.6 * fontsize > 0.9 * cell_w or 1.3 * fontsize > 0.9 * cell_h:
                drawn = False
                continue
            dark = False
            if np.isfinite(values[i, j]):
                r, g, b, _ = mesh.cmap(mesh.norm(values[i, j]))
                dark = 0.2126 * r + 0.7152 * g + 0.0722 * b < 0.5  # relative luminance of the cell
            ax.text(0.5 * (xe[j] + xe[j + 1]), 0.5 * (ye[i] + ye[i + 1]), notes[i][j], ha="center", va="center",
                    fontsize=fontsize, color="white" if dark else "black")
    ax.grid(False)
    ax.set_xlabel(f"{path_label(m.x_path)} [{xu}]", fontsize=8)
    ax.set_ylabel(f"{path_label(m.y_path)} [{yu}]", fontsize=8)
    ax.tick_params(labelsize=7)
    return drawn


def _counts_table(m, caption: str):
    """The runs per cell (observed DS, SS, NI / runs) as a table: for a map whose cells are too small
    for their labels."""
    xe, xu = _axis(m.x_edges, m.x_unit)
    ye, yu = _axis(m.y_edges, m.y_unit)
    rows = []
    for i in range(m.shape[0]):
        for j in range(m.shape[1]):
            rows.append([f"{format_value(xe[j], None, 3)} … {format_value(xe[j + 1], None, 3)}",
                         f"{format_value(ye[i], None, 3)} … {format_value(ye[i + 1], None, 3)}",
                         int(m.count[i, j]), *(int(m.observed[r][i, j]) for r in ("DS", "SS", "NI"))])
    return Table([Column(f"{path_label(m.x_path)} [{xu}]"), Column(f"{path_label(m.y_path)} [{yu}]"),
                  Column("runs", count=True), Column("DS observed", count=True), Column("SS observed", count=True),
                  Column("NI observed", count=True)], rows, caption=caption)


def regime_map_figures(m) -> list:
    """The regime map's figures: the mean DS, SS and NI durations per cell (annotated with the runs
    where the duration is observed out of the runs in the cell), and one panel per limit on a
    transition (the probability per cell, annotated with the runs in the cell)."""
    plt = pyplot()
    blocks = []
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.3))
    labelled = True
    for ax, regime in zip(axes, ("DS", "SS", "NI")):
        obs = m.observed[regime]
        notes = [[f"{obs[i, j]}/{m.count[i, j]}" for j in range(m.shape[1])] for i in range(m.shape[0])]
        labelled &= _map_panel(fig, ax, m, m.mean[regime], notes, f"mean {regime} duration [t/τ_n]")
        ax.set_title(_REGIME_NAMES[regime], fontsize=9)
    fig.tight_layout()
    unobserved = {r: int(m.unobserved(r).sum()) for r in ("DS", "SS", "NI")}
    blocks.append(figure_block(
        fig, f"Regime map: mean duration of each regime (Krak 2016) in natural periods t̄ = t/τ_n per cell of "
             f"{m.x_path} and {m.y_path}; DS = t̄(DS→SS), SS = t̄(SS→NI) − t̄(DS→SS), NI = end of record − "
             f"t̄(SS→NI). {_bins_text(m)}. Each cell is labelled observed/runs: a duration is averaged over the "
             f"runs where its transitions are observed within the record; not observed (no value given) in "
             f"{unobserved['DS']} (DS), {unobserved['SS']} (SS) and {unobserved['NI']} (NI) of the {m.n_runs} runs; "
             f"a blank cell has none observed" + ("." if labelled else "; cells too small for their label are "
                                                 "listed in the table below."),
        "regime map of the DS, SS and NI durations"))
    if not labelled:
        blocks.append(_counts_table(m, "Regime map: runs per cell and the runs in which each regime's duration is "
                                       "observed."))
    if m.limits:
        k = len(m.limits)
        fig, axes = plt.subplots(1, k, figsize=(3.6 * k + 0.4, 3.3), squeeze=False)
        for ax, lim in zip(axes[0], m.limits):
            notes = [[f"{m.count[i, j]}" for j in range(m.shape[1])] for i in range(m.shape[0])]
            fits = _map_panel(fig, ax, m, lim.probability, notes, f"P({lim.spec})",
                              vmin=0.0, vmax=1.0, cmap="magma")
            ax.set_title(lim.spec, fontsize=9)
            if not fits and labelled:  # the runs per cell in a table instead (once)
                blocks.append(_counts_table(m, "Regime map: runs per cell and the runs in which each regime's "
                                               "duration is observed."))
                labelled = False
        fig.tight_layout()
        nulls = ", ".join(f"{lim.spec}: {int(round(float((lim.p_null * m.count)[m.count > 0].sum())))}"
                          for lim in m.limits)
        blocks.append(figure_block(
            fig, f"Regime map: probability of each limit per cell of {m.x_path} and {m.y_path} (the share of the "
                 f"cell's runs whose transition time has a value and meets the limit; each cell is labelled with "
                 f"its runs). {_bins_text(m)}. Runs without a value (the transition not reached within the record) "
                 f"are not in the probability; for a limit 'later than' they add to it (later or never, runs): "
                 f"{nulls}.", "regime map of the probabilities of the limits"))
    return blocks
