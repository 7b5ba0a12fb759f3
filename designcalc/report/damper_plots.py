"""Stand-alone damper figures (SVG files) of ``designcalc damper``: a measured quasi-static loop with
its fit (:func:`loop_fit_figure`) and the quasi-static curves of a case's dampers
(:func:`damper_curves_figure`). matplotlib with the Agg backend, imported lazily
(:func:`designcalc.report.figures.pyplot`), as the report figures."""

from __future__ import annotations

import math

from .figures import literal, pyplot, svg_text

DEG = 180.0 / math.pi


def svg_bytes(fig) -> bytes:
    """The figure as a stand-alone SVG file (:func:`.figures.svg_text`, UTF-8); closes it."""
    return svg_text(fig).encode("utf-8")


def _curves(ax, curves, label_prefix: str = "") -> None:
    """Draw T_K (its jumps vertical) and the loading and unloading branches of a
    :class:`designcalc.app.damper.DamperCurves`."""
    (th_l, t_l), (th_u, t_u), (xs, ys) = curves.loading, curves.unloading, curves.elastic_steps
    ax.plot(xs * DEG, ys, color="0.25", ls="--", lw=1.1, label=f"{label_prefix}elastic torque $T_K$ (Eq. 17)")
    ax.plot(th_l * DEG, t_l, color="#c0392b", lw=1.5, label=f"{label_prefix}loading $T_K + H$")
    ax.plot(th_u * DEG, t_u, color="#2471a3", lw=1.5, label=f"{label_prefix}unloading $T_K - H$")


def loop_fit_figure(result, source: str = ""):
    """The measured loop (points), the fitted T_K and T_K ± H (Krak 2016, Eqs. 16–18) and the
    residual [deg, N·m] of a :class:`designcalc.app.damper.DamperFit`."""
    plt = pyplot()
    loop, fit = result.loop, result.fit
    fig, (ax, res) = plt.subplots(2, 1, figsize=(7.5, 5.6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(loop.angle * DEG, loop.torque, ".", color="0.6", ms=1.5, label="measured", zorder=1, rasterized=True)
    _curves(ax, result.curves, "fitted ")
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
    res.plot(loop.angle * DEG, result.residual, ".", color="0.4", ms=1.2, rasterized=True)
    res.axhline(0.0, color="k", lw=0.6)
    res.set_ylabel("residual [N·m]")
    res.set_xlabel("relative angle θ [deg]")
    return fig


def damper_curves_figure(dampers, title: str = ""):
    """Quasi-static curves T_K, T_K ± H of one or more dampers ((label,
    :class:`designcalc.app.damper.DamperCurves`) pairs), one panel each [deg, N·m]."""
    plt = pyplot()
    n = len(dampers)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 3.6 * n), squeeze=False)
    for ax, (label, curves) in zip(axes[:, 0], dampers):
        _curves(ax, curves)
        for x in curves.breakpoints:
            ax.axvline(x * DEG, color="0.7", lw=0.6, ls=":")
        ax.set_xlabel("relative angle θ [deg]")
        ax.set_ylabel("torque [N·m]")
        ax.set_title(literal(f"{title}: {label}" if title else label), fontsize=9)
        ax.legend(loc="upper left", fontsize=7)
    fig.tight_layout()
    return fig
