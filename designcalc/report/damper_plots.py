"""Stand-alone damper figures (SVG files) of ``designcalc damper``: a measured quasi-static loop with
its fit (:func:`loop_fit_figure`) and the quasi-static curves of a case's dampers
(:func:`damper_curves_figure`). matplotlib with the Agg backend, imported lazily
(:func:`designcalc.report.figures.pyplot`), as the report figures."""

from __future__ import annotations

import math

import numpy as np

from .figures import literal, pyplot, svg_text
from .sections.damper import loop_range

DEG = 180.0 / math.pi


def svg_bytes(fig) -> bytes:
    """The figure as a stand-alone SVG file (:func:`.figures.svg_text`, UTF-8); closes it."""
    return svg_text(fig).encode("utf-8")


def _curves(ax, damper, lo: float, hi: float, label_prefix: str = "") -> None:
    th_l, t_l, th_u, t_u = damper.quasi_static_loop(lo, hi, 600)
    grid = np.unique(np.concatenate([np.linspace(lo, hi, 800), th_l]))
    tk_left, tk_right = damper.elastic_limits(grid)
    xs = np.repeat(grid, 2) * DEG
    ys = np.column_stack([tk_left, tk_right]).ravel()
    ax.plot(xs, ys, color="0.25", ls="--", lw=1.1, label=f"{label_prefix}elastic torque $T_K$ (Eq. 17)")
    ax.plot(th_l * DEG, t_l, color="#c0392b", lw=1.5, label=f"{label_prefix}loading $T_K + H$")
    ax.plot(th_u * DEG, t_u, color="#2471a3", lw=1.5, label=f"{label_prefix}unloading $T_K - H$")


def loop_fit_figure(loop, fit, source: str = ""):
    """The measured loop (points) and the fitted T_K and T_K ± H (Krak 2016, Eqs. 16–18) [deg, N·m]."""
    plt = pyplot()
    damper = fit.damper()
    lo, hi = fit.angle_range
    fig, (ax, res) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(loop.angle * DEG, loop.torque, ".", color="0.6", ms=1.5, label="measured", zorder=1, rasterized=True)
    _curves(ax, damper, lo, hi, "fitted ")
    for b in fit.knots:
        ax.axvline(b * DEG, color="0.7", lw=0.6, ls=":")
        res.axvline(b * DEG, color="0.7", lw=0.6, ls=":")
    clear = fit.clearance
    if clear is not None:
        ax.axvspan(clear[0] * DEG, clear[1] * DEG, color="#bfe3c0", alpha=0.4, lw=0, label="clearance", zorder=0)
    ax.set_ylabel("torque [N·m]")
    title = f"{fit.n_stages} stages ({'BIC' if fit.requested is None else 'requested'}), residual RMS " \
            f"{fit.residual_rms:.3g} N·m"
    ax.set_title(literal(f"{source}: {title}" if source else title), fontsize=9)
    ax.legend(loc="upper left", fontsize=7)
    # residual of each sample against its own branch
    from ..elements.loopfit import branch_directions

    direction, _ = branch_directions(loop.angle)
    model = damper.elastic_torque(loop.angle) + direction * damper.hysteresis(loop.angle)
    res.plot(loop.angle * DEG, loop.torque - model, ".", color="0.4", ms=1.2, rasterized=True)
    res.axhline(0.0, color="k", lw=0.6)
    res.set_ylabel("residual [N·m]")
    res.set_xlabel("relative angle θ [deg]")
    return fig


def damper_curves_figure(dampers, title: str = ""):
    """Quasi-static curves T_K, T_K ± H of one or more dampers ((label, ClutchDamper) pairs), one
    panel each [deg, N·m]."""
    plt = pyplot()
    n = len(dampers)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 3.6 * n), squeeze=False)
    for ax, (label, damper) in zip(axes[:, 0], dampers):
        lo, hi = loop_range(damper)
        _curves(ax, damper, lo, hi)
        for x in np.unique(damper.elastic_angles):
            ax.axvline(x * DEG, color="0.7", lw=0.6, ls=":")
        ax.set_xlabel("relative angle θ [deg]")
        ax.set_ylabel("torque [N·m]")
        ax.set_title(literal(f"{title}: {label}" if title else label), fontsize=9)
        ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    return fig
