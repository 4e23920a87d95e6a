"""A layout check for matplotlib figures: nothing clipped, nothing covering anything.

:func:`layout_problems` draws a figure with the Agg renderer (the one ``savefig`` uses for
PNG) and measures, in display pixels, every text that is drawn: titles, the suptitle, axis
labels, the tick labels actually shown, offset texts, legend entries and titles,
annotations, bar labels and cell values. It reports

* a text or a legend that leaves the figure's canvas (cut off in the saved file);
* two texts whose boxes overlap;
* a legend whose frame overlaps a text outside it (a title, a tick label, another
  legend) or the plotted data: a line's segments (clipped to its axes, as drawn), a
  marker, a scatter point, a bar.

Each problem is one line naming the texts or the artists involved, so a failing test says
what to fix. :func:`check_figure` raises :class:`FigureLayoutError` with them.
:func:`mjroll.output.save_figure` calls it before writing when the environment variable
``MJROLL_CHECK_FIGURES`` is set (the test suite sets it, so every figure a test writes is
checked); otherwise figures are written unchecked. A check draws a copy: the file written
is the same with the check and without.
"""

from __future__ import annotations

import os

import numpy as np

#: Set (to anything but "" or "0") to check every figure :func:`mjroll.output.save_figure` writes.
CHECK_ENV = "MJROLL_CHECK_FIGURES"

# Tolerances in display pixels (at the figure's dpi): text boxes are the font's full
# ascent-to-descent boxes, so neighbours that merely touch are not an overlap.
_CANVAS_TOL_PX = 0.5
_OVERLAP_TOL_PX = 1.0


class FigureLayoutError(AssertionError):
    """A figure's layout has problems (the message lists them, one a line)."""


def check_enabled() -> bool:
    return os.environ.get(CHECK_ENV, "") not in ("", "0")


def check_figure(fig, name: str = "figure", dpi: float | None = None) -> None:
    """Raise :class:`FigureLayoutError` listing the problems of ``fig`` drawn at ``dpi``
    (default: the figure's own); no problem: return."""
    problems = layout_problems(fig, dpi)
    if problems:
        raise FigureLayoutError(f"{name}: {len(problems)} layout problem(s):\n  "
                                + "\n  ".join(problems))


def layout_problems(fig, dpi: float | None = None) -> list[str]:
    """The layout problems of a matplotlib ``Figure`` (module docstring), one string each,
    drawn at ``dpi`` (default: the figure's own; ``save_figure`` passes the dpi it saves
    at, so the check sees the file's layout).

    The check draws a copy of the figure (a pickle round trip): a layout engine's first
    draw differs from a second one by fractions of a pixel, so drawing the figure itself
    would change the file it is about to be saved into; a figure that cannot be pickled is
    drawn itself."""
    import pickle

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    try:
        fig = pickle.loads(pickle.dumps(fig))
    except Exception:  # noqa: BLE001 - an unpicklable artist: check the figure itself
        pass
    original, original_dpi = fig.canvas, fig.dpi
    canvas = original if isinstance(original, FigureCanvasAgg) else FigureCanvasAgg(fig)
    try:
        if dpi is not None:
            fig.set_dpi(dpi)
        renderer = canvas.get_renderer()
        # lay out and place every artist without painting pixels (what
        # Figure.draw_without_rendering does): the extents are the drawn ones
        disabled = getattr(renderer, "_draw_disabled", None)
        if disabled is None:
            canvas.draw()
        else:
            with disabled():
                fig.draw(renderer)
        return _problems(fig, renderer)
    finally:
        if dpi is not None:
            fig.set_dpi(original_dpi)
        if canvas is not original:
            fig.set_canvas(original)


# --- what is drawn ---------------------------------------------------------------------------
def _shown(artist) -> bool:
    return artist is not None and artist.get_visible()


def _has_text(t) -> bool:
    return _shown(t) and bool(t.get_text().strip())


def _name(t) -> str:
    s = " ".join(t.get_text().split())
    return repr(s if len(s) <= 40 else s[:37] + "...")


def _axes_texts(ax):
    """(kind, Text) of everything textual an axes draws (legend aside)."""
    out = []
    for title in (ax.title, getattr(ax, "_left_title", None), getattr(ax, "_right_title", None)):
        if title is not None and _has_text(title):
            out.append(("axes title", title))
    for axis_name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
        if not (ax.axison and _shown(axis)):    # set_axis_off() draws no axis
            continue
        if _has_text(axis.label):
            out.append((f"{axis_name} label", axis.label))
        if _has_text(axis.offsetText):
            out.append((f"{axis_name} offset", axis.offsetText))
        # the ticks drawn (inside the view interval), not every Tick object the axis keeps
        for tick in axis._update_ticks():
            for lab in (tick.label1, tick.label2):
                if _has_text(lab):
                    out.append((f"{axis_name} tick label", lab))
    for t in ax.texts:
        if _has_text(t):
            out.append(("text", t))
    return out


def _legends(fig):
    out = [leg for leg in fig.legends if _shown(leg)]
    for ax in fig.axes:
        leg = ax.get_legend()
        if _shown(ax) and _shown(leg):
            out.append(leg)
    return out


def _legend_texts(leg):
    texts = [t for t in leg.get_texts() if _has_text(t)]
    if _has_text(leg.get_title()):
        texts.append(leg.get_title())
    return texts


# --- geometry --------------------------------------------------------------------------------
def _overlap(a, b, tol: float = _OVERLAP_TOL_PX) -> bool:
    """Whether two Bboxes overlap by more than ``tol`` pixels in both directions."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w > tol and h > tol


def _intersection(a, b):
    from matplotlib.transforms import Bbox

    x0, y0 = max(a.x0, b.x0), max(a.y0, b.y0)
    x1, y1 = min(a.x1, b.x1), min(a.y1, b.y1)
    return Bbox([[x0, y0], [x1, y1]]) if x1 > x0 and y1 > y0 else None


def _segments_hit(xy: np.ndarray, box) -> bool:
    """Whether the polyline ``xy`` (N x 2 display points, NaN breaks it) crosses ``box``
    (Liang-Barsky clipping of every segment at once)."""
    if len(xy) == 0:
        return False
    if len(xy) == 1:
        x, y = xy[0]
        return bool(box.x0 <= x <= box.x1 and box.y0 <= y <= box.y1)
    p0, p1 = xy[:-1], xy[1:]
    ok = np.isfinite(p0).all(axis=1) & np.isfinite(p1).all(axis=1)
    p0, p1 = p0[ok], p1[ok]
    if not len(p0):
        return False
    d = p1 - p0
    t0 = np.zeros(len(p0))
    t1 = np.ones(len(p0))
    inside = np.ones(len(p0), dtype=bool)
    for p, q in ((-d[:, 0], p0[:, 0] - box.x0), (d[:, 0], box.x1 - p0[:, 0]),
                 (-d[:, 1], p0[:, 1] - box.y0), (d[:, 1], box.y1 - p0[:, 1])):
        parallel = p == 0
        inside &= ~(parallel & (q < 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(parallel, 0.0, q / np.where(parallel, 1.0, p))
        t0 = np.where(~parallel & (p < 0), np.maximum(t0, t), t0)
        t1 = np.where(~parallel & (p > 0), np.minimum(t1, t), t1)
    return bool(np.any(inside & (t0 <= t1)))


def _points_hit(xy: np.ndarray, box, radius_px: float) -> bool:
    if len(xy) == 0:
        return False
    x, y = xy[:, 0], xy[:, 1]
    return bool(np.any((x >= box.x0 - radius_px) & (x <= box.x1 + radius_px)
                       & (y >= box.y0 - radius_px) & (y <= box.y1 + radius_px)))


def _data_under(fig, box, renderer) -> list[str]:
    """The data artists (lines, markers, scatter points, bars) drawn inside ``box``."""
    from matplotlib.collections import LineCollection, PathCollection, PolyCollection
    from matplotlib.patches import Rectangle

    px_per_pt = fig.dpi / 72.0
    hits = []
    for ax in fig.axes:
        if not _shown(ax):
            continue
        clip = _intersection(box, ax.bbox)
        for line in ax.lines:
            if not _shown(line):
                continue
            region = clip if line.get_clip_on() else box
            if region is None:
                continue
            xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
            drawn = line.get_linestyle() not in ("None", "none", "", " ")
            marker = line.get_marker() not in (None, "None", "none", "", " ")
            if ((drawn and _segments_hit(xy, region))
                    or (marker and _points_hit(xy, region,
                                               0.5 * line.get_markersize() * px_per_pt))):
                hits.append(f"line {line.get_label()!r}" if not line.get_label().startswith("_")
                            else "a line")
        for coll in ax.collections:
            if not _shown(coll):
                continue
            region = clip if coll.get_clip_on() else box
            if region is None:
                continue
            if isinstance(coll, PathCollection):
                offsets = np.asarray(coll.get_offsets(), dtype=float)
                if offsets.size:
                    xy = coll.get_offset_transform().transform(offsets)
                    sizes = coll.get_sizes()
                    r = 0.5 * np.sqrt(float(np.max(sizes))) * px_per_pt if len(sizes) else 0.0
                    if _points_hit(xy, region, r):
                        hits.append("scatter points")
            elif isinstance(coll, (LineCollection, PolyCollection)):
                tr = coll.get_transform()
                if any(_segments_hit(tr.transform(np.asarray(p.vertices, dtype=float)), region)
                       for p in coll.get_paths()):
                    hits.append("a line collection" if isinstance(coll, LineCollection)
                                else "a filled area's edge")
        for patch in ax.patches:
            if isinstance(patch, Rectangle) and _shown(patch):
                region = clip if patch.get_clip_on() else box
                ext = patch.get_window_extent(renderer)
                if region is not None and ext.width > 0 and ext.height > 0 \
                        and _overlap(ext, region, 0.0):
                    hits.append(f"bar {patch.get_label()!r}" if not
                                patch.get_label().startswith("_") else "a bar")
                    break
    return list(dict.fromkeys(hits))


# --- the checks ------------------------------------------------------------------------------
def _problems(fig, renderer) -> list[str]:
    canvas = fig.bbox
    texts = []   # (kind, Text, bbox, owner) with owner the legend a text belongs to or None
    for ax in fig.axes:
        if _shown(ax):
            texts += [(k, t, t.get_window_extent(renderer), None) for k, t in _axes_texts(ax)]
    for attr, kind in (("_suptitle", "suptitle"), ("_supxlabel", "supxlabel"),
                       ("_supylabel", "supylabel")):
        t = getattr(fig, attr, None)
        if t is not None and _has_text(t):
            texts.append((kind, t, t.get_window_extent(renderer), None))
    for t in fig.texts:
        if _has_text(t) and t not in (getattr(fig, "_suptitle", None),):
            texts.append(("figure text", t, t.get_window_extent(renderer), None))
    legends = _legends(fig)
    for leg in legends:
        texts += [("legend entry", t, t.get_window_extent(renderer), leg)
                  for t in _legend_texts(leg)]

    problems = []
    w, h = canvas.width, canvas.height
    for kind, t, bb, _ in texts:
        if (bb.x0 < -_CANVAS_TOL_PX or bb.y0 < -_CANVAS_TOL_PX or bb.x1 > w + _CANVAS_TOL_PX
                or bb.y1 > h + _CANVAS_TOL_PX):
            problems.append(f"{kind} {_name(t)} leaves the canvas (text box x {bb.x0:.0f}.."
                            f"{bb.x1:.0f}, y {bb.y0:.0f}..{bb.y1:.0f} px; canvas {w:.0f} x "
                            f"{h:.0f} px)")
    for i in range(len(texts)):
        ki, ti, bi, _ = texts[i]
        for j in range(i + 1, len(texts)):
            kj, tj, bj, _ = texts[j]
            if _overlap(bi, bj):
                problems.append(f"{ki} {_name(ti)} overlaps {kj} {_name(tj)}")
    frames = [(leg, leg.get_window_extent(renderer)) for leg in legends]
    for n, (leg, frame) in enumerate(frames):
        entries = ", ".join(_name(t) for t in _legend_texts(leg)[:3])
        if (frame.x0 < -_CANVAS_TOL_PX or frame.y0 < -_CANVAS_TOL_PX
                or frame.x1 > w + _CANVAS_TOL_PX or frame.y1 > h + _CANVAS_TOL_PX):
            problems.append(f"legend ({entries}) leaves the canvas")
        for kind, t, bb, owner in texts:
            if owner is not leg and _overlap(frame, bb):
                problems.append(f"legend ({entries}) overlaps {kind} {_name(t)}")
        for other, oframe in frames[n + 1:]:
            if _overlap(frame, oframe):
                problems.append(f"legend ({entries}) overlaps another legend")
        for what in _data_under(fig, frame, renderer):
            problems.append(f"legend ({entries}) covers data: {what}")
    return problems
