"""The sensitivity figure of ``reproduce --calibrate``: each claim's share against each free
parameter of the paper set, the parameter at 0.5x-2x its chosen value (log axis)."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from oapp_sumo.viz.style import legend_below, new_figure, save_figure

__all__ = ["sensitivity_figure"]


def sensitivity_figure(
    rows: Sequence[Mapping[str, Any]],
    path: Path,
    variant_names: Sequence[str],
    claim_texts: Mapping[str, str] | None = None,
    dashed: Collection[str] = (),
) -> Path:
    """One panel per free parameter: every claim's share [0, 1] against the factor.

    ``rows`` are :func:`oapp_sumo.studies.paper.calibrate.sensitivity` rows (``parameter``,
    ``factor``, ``value`` and one share per claim key); ``claim_texts`` labels the claims;
    the keys in ``dashed`` (statements reported next to the claims) are drawn dashed.
    """
    from matplotlib import colormaps

    colours = colormaps["tab20"]
    params = list(dict.fromkeys(r["parameter"] for r in rows))
    claims = [k for k in rows[0] if k not in ("parameter", "factor", "value")]
    labels = dict(claim_texts or {})
    fig = new_figure(3.2 * len(params), 4.2)
    axes = fig.subplots(1, len(params), sharey=True, squeeze=False)[0]
    markers = "osD^v<>px"
    for ax, p in zip(axes, params, strict=True):
        sel = sorted((r for r in rows if r["parameter"] == p), key=lambda r: r["factor"])
        x = [r["factor"] for r in sel]
        for i, c in enumerate(claims):
            # a small vertical offset per claim keeps coinciding lines apart
            y = [r[c] + 0.012 * (i - len(claims) / 2) for r in sel]
            ax.plot(
                x,
                y,
                marker=markers[i % len(markers)],
                ms=4,
                lw=1.2,
                ls="--" if c in dashed else "-",
                color=colours(i % 20),
                label=labels.get(c, c),
            )
        centre = next((r["value"] for r in sel if r["factor"] == 1.0), None)
        ax.set_xscale("log")
        ax.set_xticks(x, [f"{f:g}" for f in x])
        ax.minorticks_off()
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_title(f"{p}\n(1 = {centre:g})" if centre is not None else p, fontsize=9)
        ax.set_xlabel("factor on the chosen value [-]")
        ax.set_ylim(-0.08, 1.08)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(f"share of the {len(variant_names)} variants where the claim holds")
    legend_below(fig, axes[0], ncol=2)
    fig.suptitle(
        "Sensitivity of the claims to the free parameters (variants "
        + ", ".join(variant_names)
        + ")",
        fontsize=10,
    )
    return save_figure(fig, path)
