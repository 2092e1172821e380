"""The animated top-down view of a recorded encounter, as a GIF."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

from oapp_sumo.config.files import atomic_write_bytes
from oapp_sumo.config.run_folder import ENCOUNTER_FILE, RunFolder
from oapp_sumo.viz.style import legend_below, line_style, new_figure
from oapp_sumo.viz.topdown import TopDown, legend_handles, scene_at

__all__ = ["make_gif"]


def make_gif(
    run: RunFolder,
    path: Path,
    *,
    before_s: float = 4.0,
    after_s: float = 6.0,
    frame_dt_s: float = 0.1,
    behind_m: float = 25.0,
    ahead_m: float = 105.0,
) -> Path:
    """Animated top-down view around the emergence (or the middle of the run), one GIF.

    A road-aligned window from ``behind_m`` [m] behind to ``ahead_m`` [m] ahead of the ego
    follows it; frames every ``frame_dt_s`` [s] from ``before_s`` [s] before to ``after_s``
    [s] after the emergence, played in real time. The axes, legend and labels are drawn once;
    each frame only redraws the scene (blitting).
    """
    enc = run.encounter
    if enc is None or len(enc) == 0:
        raise ValueError(f"{run.name}: no {ENCOUNTER_FILE} recorded")
    t = enc.time_s
    t_e = run.emergence_s
    who = (run.summary.get("emergence_vehicles") or ["?"])[0]
    t_mid = t_e if t_e is not None else float(t[len(t) // 2])
    t0 = max(float(t[0]), t_mid - before_s)
    t1 = min(float(t[-1]), t0 + before_s + after_s)
    dt_step = float(np.median(np.diff(t))) if len(t) > 1 else frame_dt_s
    every = max(1, round(frame_dt_s / dt_step))
    steps = [k for k in range(0, len(t), every) if t0 - 1e-9 <= t[k] <= t1 + 1e-9]
    fig = new_figure(10.0, 4.0, dpi=100)
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)
    ax = fig.add_subplot()
    legend_below(fig, legend_handles(), ncol=4, fontsize=8)
    top = TopDown(ax, enc, animated=True)
    ax.set_xlim(-behind_m, ahead_m)
    name = line_style(run.name)["label"]
    # Only the left part of the title changes from frame to frame; the right part is drawn
    # once, with the background (a frame's cost is mostly its text).
    ax.set_title("vehicles coloured by what the ego perceives", loc="right", fontsize=10)
    title = ax.set_title(f"{name}   t = 00.00 s   (placeholder)", loc="left", fontsize=10)
    title.set_animated(True)
    canvas.draw()  # lays the figure out once and draws everything that does not move
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)
    frames: list[Image.Image] = []
    palette: Image.Image | None = None
    for k in steps:
        sc = scene_at(enc, k)
        artists = top.draw(sc, top.view(sc.ego_box))
        if t_e is None:
            status = "no emergence"
        elif t[k] < t_e - 1e-9:
            status = f"'{who}' emerges at {t_e:.2f} s"
        else:
            status = f"{t[k] - t_e:+.2f} s after the emergence"
        title.set_text(f"{name}   t = {t[k]:5.2f} s   ({status})")
        canvas.restore_region(background)
        for artist in [*artists, *ax.spines.values(), title]:
            ax.draw_artist(artist)
        img = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba())
        img = img.convert("RGB")
        if palette is None:
            palette = img.quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        frames.append(img.quantize(palette=palette, dither=Image.Dither.NONE))
    duration_ms = round(1000.0 * every * dt_step)
    buf = io.BytesIO()
    frames[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=duration_ms,
        loop=0,
        optimize=False,
    )
    atomic_write_bytes(Path(path), buf.getvalue())  # whole or not at all
    return path
