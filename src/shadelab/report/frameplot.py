"""The error of each method over an animation's frames, as a PNG (matplotlib, Agg canvas): the largest
error in each frame and, under light motion, the pops between one frame and the next."""
from __future__ import annotations

import io


def error_over_frames_png(anim) -> bytes:
    """PNG bytes: one line per method (the reference left out) against the frame's angle."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    specs = [s for s in anim.metrics if s != anim.reference]
    temporal = any(anim.metrics[s].get("pops_per_frame") is not None for s in specs)
    fig = Figure(figsize=(9.0, 5.6 if temporal else 3.2), dpi=110)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if temporal else 1, 1, sharex=True, squeeze=False)[:, 0]
    angles = anim.angles
    for s in specs:
        m = anim.metrics[s]
        axes[0].plot(angles, m["max_levels_per_frame"], lw=1.4, label=s)
        if temporal:
            axes[1].plot(angles[1:], m["pops_per_frame"], lw=1.4, label=s)
    axes[0].set_ylabel("largest error in the frame\n(8-bit levels)", fontsize=9)
    axes[0].set_title(f"Error against {anim.reference} over the frames ({anim.motion} motion)", fontsize=10,
                      loc="left")
    if temporal:
        axes[1].set_ylabel(f"pops: pixels whose change\ndiffers from {anim.reference}'s by > 8 levels", fontsize=9)
    axes[-1].set_xlabel(f"{anim.motion} angle (degrees)", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
        ax.set_ylim(bottom=0)
    if specs:
        axes[0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
