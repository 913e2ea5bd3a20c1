"""Hand-written inline SVG line plots for the HTML report (no plotting library).

Everything here is deterministic: the same input gives the same bytes. Coordinates are written
with two decimals, tick labels with the decimals their step needs, and nothing depends on dict
or set iteration order, the clock or the platform.

The building blocks are generic (`Plot` with `Line`, `Band`, `Span`, `Box`, `Points`); the
report's experimental-data-zone figure is assembled by `edz_plot`. All values passed to
`edz_plot` are SI; it multiplies them by the signal's display scale before drawing.

Colours are the Okabe-Ito palette (safe for the common forms of colour blindness); every
element that carries meaning is also distinguished by line style or shape, not by colour alone.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from html import escape
from typing import Any, TypeGuard

Number = float | int | None

# Okabe & Ito (2008), "Color Universal Design"
OKABE_ITO = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky_blue": "#56B4E9",
    "bluish_green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "reddish_purple": "#CC79A7",
}

TEXT = "#1a1a1a"
GRID = "#d9d9d9"
AXIS = "#4d4d4d"
FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif"


# --------------------------------------------------------------------------- primitives


@dataclass
class Line:
    """A polyline over the plot's x values; None (or non-finite) values break the line."""

    label: str
    y: Sequence[Number]
    color: str = OKABE_ITO["black"]
    width: float = 1.5
    dash: str | None = None  # SVG stroke-dasharray, e.g. "6 4"


@dataclass
class Band:
    """A filled area between two curves; gaps where either bound is None."""

    label: str
    lower: Sequence[Number]
    upper: Sequence[Number]
    color: str = OKABE_ITO["sky_blue"]
    opacity: float = 0.35
    outline_dash: str | None = None  # draw the two bounds as thin lines with this dash
    fill: bool = True


@dataclass
class Span:
    """A shaded x interval over the full plot height (e.g. the EDZ exclusion window)."""

    label: str
    x0: float
    x1: float
    color: str = "#000000"
    opacity: float = 0.08
    hatch: bool = True


@dataclass
class Box:
    """An axis-aligned rectangle in data coordinates (e.g. a metric validity window)."""

    label: str
    x0: float
    x1: float
    y0: float
    y1: float
    color: str = OKABE_ITO["bluish_green"]
    opacity: float = 0.15
    width: float = 2.0
    cls: str = "box"  # class of the <rect> ("box mvw" for the lane change's metric validity windows)
    text: str | None = None  # a short tag written above the box (e.g. "E3")
    text_below: bool = False  # write the tag below the box (a minimum: away from the curve)
    dash: str | None = None  # stroke-dasharray, e.g. "5 3" (an MVW widened by the allowances)


@dataclass
class Points:
    """Markers at (x, y) data coordinates."""

    label: str
    x: Sequence[Number]  # None (or non-finite) values are not drawn
    y: Sequence[Number]
    color: str = OKABE_ITO["reddish_purple"]
    shape: str = "circle"  # "circle" | "diamond"
    size: float = 3.0
    stroke: str = "#000000"


@dataclass
class Rug:
    """Marked x intervals in a strip along the bottom of the plot (e.g. where the simulation
    leaves the band): they show where without covering the curves."""

    label: str
    intervals: Sequence[tuple[float, float]]
    color: str = OKABE_ITO["vermillion"]
    height: float = 7.0


@dataclass
class Plot:
    """A line plot: one shared x vector, any number of layers, axes, ticks, legend."""

    x: Sequence[Number]
    title: str
    desc: str
    x_label: str
    y_label: str
    id: str  # unique within the HTML page; prefixes the ids of title/desc
    lines: list[Line] = field(default_factory=list)
    bands: list[Band] = field(default_factory=list)
    spans: list[Span] = field(default_factory=list)
    boxes: list[Box] = field(default_factory=list)
    points: list[Points] = field(default_factory=list)
    rugs: list[Rug] = field(default_factory=list)
    vlines: list[float] = field(default_factory=list)  # thin dotted reference lines (x = const)
    vmarks: list[tuple[float, str]] = field(default_factory=list)  # labelled dash-dot lines (x, label)
    width: int = 720
    height: int = 380
    xlim: tuple[float, float] | None = None  # fixed axis limits; data outside is clipped
    ylim: tuple[float, float] | None = None
    legend: bool = True
    xlog: bool = False  # logarithmic x axis (Bode plots); x values <= 0 are not drawn


# --------------------------------------------------------------------------- numbers


def _finite(v: object) -> TypeGuard[float]:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def fmt_coord(v: float) -> str:
    """A coordinate with two decimals, never '-0.00'."""
    s = f"{v:.2f}"
    return "0.00" if s == "-0.00" else s


def nice_step(span: float, target: int) -> tuple[float, int]:
    """A 1/2/5 x 10^k step giving about `target` intervals over `span`; returns (step, k)."""
    if not (span > 0 and math.isfinite(span)):
        return 1.0, 0
    raw = span / max(target, 1)
    k = math.floor(math.log10(raw))
    frac = raw / 10.0**k
    if frac < 1.5:
        m = 1
    elif frac < 3.5:
        m = 2
    elif frac < 7.5:
        m = 5
    else:
        m, k = 1, k + 1
    return m * 10.0**k, k


def nice_ticks(lo: float, hi: float, target: int = 6) -> tuple[list[float], int]:
    """Tick values covering [lo, hi] on a nice step, and the decimals their labels need."""
    step, k = nice_step(hi - lo, target)
    first = math.ceil(lo / step - 1e-9)
    last = math.floor(hi / step + 1e-9)
    ticks = [i * step for i in range(first, last + 1)]
    return ticks, max(0, -k)


def _fitting_ticks(lo: float, hi: float, length: float, horizontal: bool) -> tuple[list[float], int]:
    """The densest nice ticks whose labels do not overlap along an axis of `length` px."""
    target = max(2, int(length / (70 if horizontal else 34)))
    best = nice_ticks(lo, hi, 2)
    for n in range(target, 1, -1):
        ticks, d = nice_ticks(lo, hi, n)
        if len(ticks) < 2:
            continue
        gap = length * (ticks[1] - ticks[0]) / (hi - lo) if hi > lo else length
        need = (max(len(fmt_tick(v, d)) for v in ticks) * _CHAR_W + 12) if horizontal else 18
        if gap >= need:
            return ticks, d
        best = (ticks, d)
    return best


def log_ticks(lo: float, hi: float) -> tuple[list[float], int]:
    """Ticks of a logarithmic axis: 1, 2 and 5 times the powers of ten inside [lo, hi] (more
    mantissas when the range spans less than a decade), and the decimals to print them."""
    if not (lo > 0 and hi > lo):
        return [], 0
    for mantissas in ((1.0, 2.0, 5.0), (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)):
        ticks = [m * 10.0 ** e for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
                 for m in mantissas if lo * (1 - 1e-9) <= m * 10.0 ** e <= hi * (1 + 1e-9)]
        if len(ticks) >= 3:
            break
    decimals = max(max(0, -math.floor(math.log10(v) + 1e-9)) for v in ticks)
    if any(abs(v / 10.0 ** math.floor(math.log10(v) + 1e-9) - 1.5) < 1e-6 for v in ticks):
        decimals += 1
    return [float(f"{v:.6g}") for v in ticks], decimals


def fmt_tick(v: float, decimals: int) -> str:
    s = f"{v:.{decimals}f}"
    if s.lstrip("-").strip("0.") == "":
        s = s.lstrip("-")
    return s


def nice_range(lo: float, hi: float, pad: float = 0.05, target: int = 6) -> tuple[float, float]:
    """Pad [lo, hi] by a fraction and round outwards to the tick step."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return 0.0, 1.0
    if hi - lo <= 0:
        half = abs(lo) * 0.1 or 1.0
        lo, hi = lo - half, hi + half
    span = hi - lo
    lo, hi = lo - pad * span, hi + pad * span
    step, _ = nice_step(hi - lo, target)
    return math.floor(lo / step + 1e-9) * step, math.ceil(hi / step - 1e-9) * step


def _segments(xs: Sequence[Number], ys: Sequence[Number]) -> list[list[tuple[float, float]]]:
    """Split (x, y) pairs into runs of consecutive finite samples."""
    out: list[list[tuple[float, float]]] = []
    cur: list[tuple[float, float]] = []
    for x, y in zip(xs, ys, strict=False):  # a layer may be shorter than x (e.g. [] when missing)
        if _finite(x) and _finite(y):
            cur.append((float(x), float(y)))
        elif cur:
            out.append(cur)
            cur = []
    if cur:
        out.append(cur)
    return out


def _band_segments(
    xs: Sequence[Number], lo: Sequence[Number], hi: Sequence[Number]
) -> list[list[tuple[float, float, float]]]:
    out: list[list[tuple[float, float, float]]] = []
    cur: list[tuple[float, float, float]] = []
    for x, a, b in zip(xs, lo, hi, strict=False):  # a bound may be shorter than x: draw what is there
        if _finite(x) and _finite(a) and _finite(b):
            cur.append((float(x), float(a), float(b)))
        elif cur:
            out.append(cur)
            cur = []
    if cur:
        out.append(cur)
    return out


#: polylines longer than this are thinned to what the pixels show (``_thin``)
THIN_FROM = 64
THIN_TOLERANCE = 0.25  # px: a dropped sample is at most this far from the drawn line


def _thin(pts: list[tuple[float, float]], tol: float = THIN_TOLERANCE) -> list[tuple[float, float]]:
    """Ramer-Douglas-Peucker in pixel coordinates: the fewest points whose polyline stays within
    `tol` px of every sample (the line looks the same; the page gets smaller). Deterministic."""
    n = len(pts)
    if n <= THIN_FROM:
        return pts
    keep = [False] * n
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        (ax, ay), (bx, by) = pts[a], pts[b]
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        far, far_d = -1, tol
        for i in range(a + 1, b):
            px, py = pts[i]
            d = abs(dy * (px - ax) - dx * (py - ay)) / length if length > 0 else math.hypot(px - ax, py - ay)
            if d > far_d:
                far, far_d = i, d
        if far >= 0:
            keep[far] = True
            stack += [(a, far), (far, b)]
    return [p for p, k in zip(pts, keep, strict=True) if k]


def _path(pts: Sequence[tuple[float, float]]) -> str:
    return " ".join(f"{fmt_coord(x)},{fmt_coord(y)}" for x, y in pts)


def _e(text: str) -> str:
    """Escape text for XML content and attribute values."""
    return escape(str(text), quote=True)


def pretty_unit(unit: str | None) -> str:
    """'m/s^2' -> 'm/s²' (display only)."""
    if not unit:
        return ""
    return unit.replace("^2", "²").replace("^3", "³").replace("^-1", "⁻¹")


# --------------------------------------------------------------------------- rendering


class _Frame:
    def __init__(self, plot: Plot, xlo: float, xhi: float, ylo: float, yhi: float, legend_h: int):
        self.left, self.right, self.top = 74, 18, 34
        self.bottom = 48 + legend_h
        self.w = plot.width - self.left - self.right
        self.h = plot.height - self.top - self.bottom
        self.xlo, self.xhi, self.ylo, self.yhi = xlo, xhi, ylo, yhi
        self.xlog = plot.xlog

    def px(self, x: float) -> float:
        if self.xlog:
            return self.left + (math.log10(max(x, self.xlo)) - math.log10(self.xlo)) / (
                math.log10(self.xhi) - math.log10(self.xlo)) * self.w
        return self.left + (x - self.xlo) / (self.xhi - self.xlo) * self.w

    def py(self, y: float) -> float:
        return self.top + (self.yhi - y) / (self.yhi - self.ylo) * self.h

    def clamp_x(self, x: float) -> float:
        return min(max(x, self.xlo), self.xhi)

    def clamp_y(self, y: float) -> float:
        return min(max(y, self.ylo), self.yhi)


def _data_range(plot: Plot) -> tuple[float, float, float, float] | None:
    """(xlo, xhi, ylo, yhi) of everything drawn (inside `xlim` when given)."""
    lim = plot.xlim

    def inside(x: Number) -> TypeGuard[float]:
        return _finite(x) and (lim is None or lim[0] <= x <= lim[1]) and (not plot.xlog or x > 0)

    xs = [float(x) for x in plot.x if inside(x)]
    ys: list[float] = []
    # layers shorter than x (e.g. [] when missing) are tolerated: zip(strict=False)
    for ln in plot.lines:
        ys += [float(v) for x, v in zip(plot.x, ln.y, strict=False) if inside(x) and _finite(v)]
    for b in plot.bands:
        ys += [float(v) for x, v in zip(plot.x, b.lower, strict=False) if inside(x) and _finite(v)]
        ys += [float(v) for x, v in zip(plot.x, b.upper, strict=False) if inside(x) and _finite(v)]
    for bx in plot.boxes:
        ys += [v for v in (bx.y0, bx.y1) if _finite(v)]
    for p in plot.points:
        ys += [float(v) for x, v in zip(p.x, p.y, strict=False) if inside(x) and _finite(v)]
    if lim is not None:
        xs = [float(lim[0]), float(lim[1])]
    if plot.ylim is not None:
        ys = [float(plot.ylim[0]), float(plot.ylim[1])]
    if not xs or not ys:
        return None
    return min(xs), max(xs), min(ys), max(ys)


_LEGEND_ROW = 20
_CHAR_W = 6.6  # approximate advance of a 12 px sans-serif glyph


#: a layer that can have a legend entry (its glyph is drawn per type)
Layer = Band | Span | Line | Box | Points | Rug


def _legend_items(plot: Plot) -> list[Layer]:
    """Every labelled layer, in drawing order; a label repeated by a layer of the same kind (two
    hatched spans "not judged", the lines of several runs) is listed once."""
    items: list[Layer] = []
    items += [b for b in plot.bands if b.label]
    items += [s for s in plot.spans if s.label]
    items += [ln for ln in plot.lines if ln.label]
    items += [bx for bx in plot.boxes if bx.label]
    items += [p for p in plot.points if p.label]
    items += [r for r in plot.rugs if r.label and r.intervals]
    seen: set[tuple[str, str]] = set()
    out: list[Layer] = []
    for obj in items:
        key = (type(obj).__name__, obj.label)
        if key not in seen:
            seen.add(key)
            out.append(obj)
    return out


def _legend_layout(items: Sequence[Layer], width: int, left: int) -> list[tuple[float, int]]:
    """(x offset, row) for each legend item, wrapping at the plot width."""
    pos: list[tuple[float, int]] = []
    x, row = 0.0, 0
    avail = width - left - 18
    for obj in items:
        w = 30 + len(obj.label) * _CHAR_W + 18
        if x > 0 and x + w > avail:
            x, row = 0.0, row + 1
        pos.append((x, row))
        x += w
    return pos


def _glyph(obj: Layer, x: float, y: float, hatch_id: str) -> list[str]:
    """A 24 x 12 legend sample at (x, y) = left, vertical centre."""
    out: list[str] = []
    if isinstance(obj, Band):
        fill = f'fill="{obj.color}" fill-opacity="{obj.opacity:.2f}"' if obj.fill else 'fill="none"'
        stroke = f' stroke="{obj.color}" stroke-dasharray="{obj.outline_dash}"' if obj.outline_dash else ""
        out.append(f'<rect x="{fmt_coord(x)}" y="{fmt_coord(y - 6)}" width="24" height="12" {fill}{stroke}/>')
    elif isinstance(obj, Span):
        out.append(
            f'<rect x="{fmt_coord(x)}" y="{fmt_coord(y - 6)}" width="24" height="12" '
            f'fill="{obj.color}" fill-opacity="{obj.opacity:.2f}" stroke="{AXIS}" stroke-width="0.5"/>'
        )
        if obj.hatch:
            out.append(
                f'<rect x="{fmt_coord(x)}" y="{fmt_coord(y - 6)}" width="24" height="12" '
                f'fill="url(#{hatch_id})" stroke="none"/>'
            )
    elif isinstance(obj, Line):
        dash = f' stroke-dasharray="{obj.dash}"' if obj.dash else ""
        out.append(
            f'<line x1="{fmt_coord(x)}" y1="{fmt_coord(y)}" x2="{fmt_coord(x + 24)}" y2="{fmt_coord(y)}" '
            f'stroke="{obj.color}" stroke-width="{obj.width:.1f}"{dash}/>'
        )
    elif isinstance(obj, Box):
        out.append(
            f'<rect x="{fmt_coord(x + 2)}" y="{fmt_coord(y - 6)}" width="20" height="12" '
            f'fill="{obj.color}" fill-opacity="{obj.opacity:.2f}" stroke="{obj.color}" '
            f'stroke-width="{obj.width:.1f}"/>'
        )
    elif isinstance(obj, Points):
        out.append(_marker(obj, x + 12, y, obj.size + 1))
    elif isinstance(obj, Rug):
        out.append(f'<rect x="{fmt_coord(x)}" y="{fmt_coord(y + 1)}" width="24" height="5" fill="{obj.color}"/>')
        out.append(f'<rect x="{fmt_coord(x + 4)}" y="{fmt_coord(y + 1)}" width="3" height="5" fill="#ffffff"/>')
    return out


def _marker(p: Points, cx: float, cy: float, size: float | None = None) -> str:
    r = p.size if size is None else size
    if p.shape == "diamond":
        d = r * 1.5
        pts = f"{fmt_coord(cx)},{fmt_coord(cy - d)} {fmt_coord(cx + d)},{fmt_coord(cy)} " \
              f"{fmt_coord(cx)},{fmt_coord(cy + d)} {fmt_coord(cx - d)},{fmt_coord(cy)}"
        return f'<polygon points="{pts}" fill="{p.color}" stroke="{p.stroke}" stroke-width="1"/>'
    return (
        f'<circle cx="{fmt_coord(cx)}" cy="{fmt_coord(cy)}" r="{r:.1f}" fill="{p.color}" '
        f'stroke="{p.stroke}" stroke-width="0.5"/>'
    )


def render(plot: Plot) -> str:
    """The plot as one `<svg>` element (well-formed XML, no external references)."""
    pid = _e(plot.id)
    items = _legend_items(plot) if plot.legend else []
    layout = _legend_layout(items, plot.width, 74)
    rows = (max(r for _, r in layout) + 1) if layout else 0
    legend_h = rows * _LEGEND_ROW + (8 if rows else 0)

    rng = _data_range(plot)
    if rng is None:
        xlo, xhi, ylo, yhi = 0.0, 1.0, 0.0, 1.0
    else:
        dxlo, dxhi, dylo, dyhi = rng
        xlo, xhi = (dxlo, dxhi) if dxhi > dxlo else (dxlo - 1.0, dxhi + 1.0)
        ylo, yhi = (dylo, dyhi) if plot.ylim is not None and dyhi > dylo else nice_range(dylo, dyhi)
    fr = _Frame(plot, xlo, xhi, ylo, yhi, legend_h)

    o: list[str] = []
    o.append(
        f'<svg xmlns="http://www.w3.org/2000/svg" class="plot" id="{pid}" '
        f'viewBox="0 0 {plot.width} {plot.height}" width="{plot.width}" height="{plot.height}" '
        # never narrower than 10/12 of its size: its 12 px text stays >= 10 px (the box around scrolls)
        f'style="min-width:{math.ceil(plot.width * 10 / 12)}px" '
        f'role="img" aria-labelledby="{pid}-title {pid}-desc" '
        f'font-family="{_e(FONT)}" font-size="12">'
    )
    o.append(f'<title id="{pid}-title">{_e(plot.title)}</title>')
    o.append(f'<desc id="{pid}-desc">{_e(plot.desc)}</desc>')
    o.append(
        f'<defs><pattern id="{pid}-hatch" width="6" height="6" patternUnits="userSpaceOnUse" '
        'patternTransform="rotate(45)"><line x1="0" y1="0" x2="0" y2="6" stroke="#808080" '
        'stroke-width="1" stroke-opacity="0.45"/></pattern>'
        f'<clipPath id="{pid}-clip"><rect x="{fmt_coord(fr.left)}" y="{fmt_coord(fr.top)}" '
        f'width="{fmt_coord(fr.w)}" height="{fmt_coord(fr.h)}"/></clipPath></defs>'
    )
    o.append(f'<rect x="0" y="0" width="{plot.width}" height="{plot.height}" fill="#ffffff"/>')
    o.append(
        f'<text x="{fr.left}" y="20" font-size="14" font-weight="600" fill="{TEXT}">{_e(plot.title)}</text>'
    )

    # grid and ticks
    xt, xd = log_ticks(xlo, xhi) if plot.xlog else _fitting_ticks(xlo, xhi, fr.w, horizontal=True)
    yt, yd = _fitting_ticks(ylo, yhi, fr.h, horizontal=False)
    x0, x1 = fr.left, fr.left + fr.w
    y0, y1 = fr.top, fr.top + fr.h
    g: list[str] = []
    for v in xt:
        X = fmt_coord(fr.px(v))
        g.append(f'<line x1="{X}" y1="{fmt_coord(y0)}" x2="{X}" y2="{fmt_coord(y1)}"/>')
    for v in yt:
        Y = fmt_coord(fr.py(v))
        g.append(f'<line x1="{fmt_coord(x0)}" y1="{Y}" x2="{fmt_coord(x1)}" y2="{Y}"/>')
    o.append(f'<g class="grid" stroke="{GRID}" stroke-width="1">{"".join(g)}</g>')

    if rng is None:
        o.append(
            f'<text x="{fmt_coord(fr.left + fr.w / 2)}" y="{fmt_coord(fr.top + fr.h / 2)}" '
            f'text-anchor="middle" fill="{TEXT}">no data</text>'
        )

    # with fixed limits, only the samples inside (plus one neighbour each side) are written
    xs_eff: list[Number] = list(plot.x)
    if plot.xlim is not None:
        inside = [_finite(x) and xlo <= float(x) <= xhi for x in plot.x]
        n = len(inside)
        xs_eff = [
            x if (inside[i] or (i > 0 and inside[i - 1]) or (i + 1 < n and inside[i + 1])) else None
            for i, x in enumerate(plot.x)
        ]
    o.append(f'<g clip-path="url(#{pid}-clip)">')
    # spans (behind everything else)
    for s in plot.spans:
        if not (_finite(s.x0) and _finite(s.x1)):
            continue
        sa, sb = sorted((fr.clamp_x(float(s.x0)), fr.clamp_x(float(s.x1))))
        if sb <= sa:
            continue
        X, W = fmt_coord(fr.px(sa)), fmt_coord(fr.px(sb) - fr.px(sa))
        o.append(
            f'<g class="span"><rect x="{X}" y="{fmt_coord(y0)}" width="{W}" height="{fmt_coord(fr.h)}" '
            f'fill="{s.color}" fill-opacity="{s.opacity:.2f}"/>'
            + (
                f'<rect x="{X}" y="{fmt_coord(y0)}" width="{W}" height="{fmt_coord(fr.h)}" fill="url(#{pid}-hatch)"/>'
                if s.hatch
                else ""
            )
            + "</g>"
        )

    # bands
    for b in plot.bands:
        for bseg in _band_segments(xs_eff, b.lower, b.upper):
            up_pts = _thin([(fr.px(x), fr.py(hi)) for x, _, hi in bseg])
            lo_thin = _thin([(fr.px(x), fr.py(lo)) for x, lo, _ in bseg])
            up = _path(up_pts)
            dn = _path(lo_thin[::-1])
            if b.fill:
                o.append(
                    f'<polygon class="band" points="{up} {dn}" fill="{b.color}" '
                    f'fill-opacity="{b.opacity:.2f}" stroke="none"/>'
                )
            if b.outline_dash:
                lo_pts = _path(lo_thin)
                o.append(
                    f'<polyline points="{up}" fill="none" stroke="{b.color}" stroke-width="1" '
                    f'stroke-dasharray="{b.outline_dash}"/>'
                )
                o.append(
                    f'<polyline points="{lo_pts}" fill="none" stroke="{b.color}" stroke-width="1" '
                    f'stroke-dasharray="{b.outline_dash}"/>'
                )

    # reference lines
    for v in plot.vlines:
        if _finite(v) and xlo <= v <= xhi:
            X = fmt_coord(fr.px(float(v)))
            o.append(
                f'<line x1="{X}" y1="{fmt_coord(y0)}" x2="{X}" y2="{fmt_coord(y1)}" stroke="{AXIS}" '
                f'stroke-width="1" stroke-dasharray="2 3"/>'
            )

    # labelled markers (e.g. the split between the halves of a lane change)
    for v, label in plot.vmarks:
        if _finite(v) and xlo <= v <= xhi:
            X = fmt_coord(fr.px(float(v)))
            o.append(
                f'<g class="vmark"><line x1="{X}" y1="{fmt_coord(y0)}" x2="{X}" y2="{fmt_coord(y1)}" '
                f'stroke="{OKABE_ITO["blue"]}" stroke-width="1.2" stroke-dasharray="8 3 2 3"/>'
                + (f'<text x="{fmt_coord(fr.px(float(v)) - 4)}" y="{fmt_coord(y0 + 12)}" text-anchor="end" '
                   if fr.px(float(v)) > fr.left + 0.75 * fr.w else
                   f'<text x="{fmt_coord(fr.px(float(v)) + 4)}" y="{fmt_coord(y0 + 12)}" ')
                + f'fill="{OKABE_ITO["blue"]}">{_e(label)}</text></g>'
            )

    # lines
    for ln in plot.lines:
        dash = f' stroke-dasharray="{ln.dash}"' if ln.dash else ""
        for seg in _segments(xs_eff, ln.y):
            pts = _path(_thin([(fr.px(x), fr.py(y)) for x, y in seg]))
            if len(seg) == 1:
                X, Y = pts.split(",")
                o.append(f'<circle cx="{X}" cy="{Y}" r="1.5" fill="{ln.color}"/>')
                continue
            o.append(
                f'<polyline class="line" points="{pts}" fill="none" stroke="{ln.color}" '
                f'stroke-width="{ln.width:.1f}" stroke-linejoin="round"{dash}/>'
            )

    # boxes
    for bx in plot.boxes:
        if not all(_finite(v) for v in (bx.x0, bx.x1, bx.y0, bx.y1)):
            continue
        xa, xb = sorted((fr.clamp_x(float(bx.x0)), fr.clamp_x(float(bx.x1))))
        ya, yb = sorted((fr.clamp_y(float(bx.y0)), fr.clamp_y(float(bx.y1))))
        bx_x, bx_y = fr.px(xa), fr.py(yb)
        bx_w, bx_h = max(fr.px(xb) - bx_x, 1.0), max(fr.py(ya) - bx_y, 1.0)
        o.append(
            f'<rect class="{_e(bx.cls)}" x="{fmt_coord(bx_x)}" y="{fmt_coord(bx_y)}" width="{fmt_coord(bx_w)}" '
            f'height="{fmt_coord(bx_h)}" fill="{bx.color}" fill-opacity="{bx.opacity:.2f}" '
            f'stroke="{bx.color}" stroke-width="{bx.width:.1f}"'
            + (f' stroke-dasharray="{_e(bx.dash)}"' if bx.dash else "") + '/>'
        )
        if bx.text:
            above, below = bx_y - 5, bx_y + bx_h + 13
            ty = below if (bx.text_below and below < fr.top + fr.h) or above <= fr.top + 10 else above
            o.append(
                f'<text x="{fmt_coord(bx_x + bx_w / 2)}" y="{fmt_coord(ty)}" text-anchor="middle" '
                f'fill="{TEXT}" font-weight="600">{_e(bx.text)}</text>'
            )

    # points
    for p in plot.points:
        marks = [
            _marker(p, fr.px(float(x)), fr.py(float(y)))
            for x, y in zip(p.x, p.y, strict=False)  # as in _data_range: draw the complete pairs
            if _finite(x) and _finite(y) and xlo <= x <= xhi and ylo <= y <= yhi
        ]
        if marks:
            o.append(f'<g class="points">{"".join(marks)}</g>')

    # rugs: a strip of marked intervals along the bottom edge of the grid
    for rug in plot.rugs:
        rects = []
        for r0, r1 in rug.intervals:
            if not (_finite(r0) and _finite(r1)) or r1 < xlo or r0 > xhi:
                continue
            xa, xb = fr.px(fr.clamp_x(float(r0))), fr.px(fr.clamp_x(float(r1)))
            rects.append(f'<rect x="{fmt_coord(xa)}" y="{fmt_coord(y1 - rug.height)}" '
                         f'width="{fmt_coord(max(xb - xa, 1.5))}" height="{fmt_coord(rug.height)}"/>')
        if rects:
            o.append(f'<g class="rug" fill="{rug.color}">{"".join(rects)}</g>')

    o.append("</g>")
    # axes, tick labels, axis labels
    ax: list[str] = [
        f'<line x1="{fmt_coord(x0)}" y1="{fmt_coord(y1)}" x2="{fmt_coord(x1)}" y2="{fmt_coord(y1)}"/>',
        f'<line x1="{fmt_coord(x0)}" y1="{fmt_coord(y0)}" x2="{fmt_coord(x0)}" y2="{fmt_coord(y1)}"/>',
    ]
    for v in xt:
        X = fmt_coord(fr.px(v))
        ax.append(f'<line x1="{X}" y1="{fmt_coord(y1)}" x2="{X}" y2="{fmt_coord(y1 + 5)}"/>')
    for v in yt:
        Y = fmt_coord(fr.py(v))
        ax.append(f'<line x1="{fmt_coord(x0 - 5)}" y1="{Y}" x2="{fmt_coord(x0)}" y2="{Y}"/>')
    o.append(f'<g class="axes" stroke="{AXIS}" stroke-width="1">{"".join(ax)}</g>')
    lab: list[str] = []
    for v in xt:
        lab.append(
            f'<text x="{fmt_coord(fr.px(v))}" y="{fmt_coord(y1 + 18)}" text-anchor="middle">'
            f"{fmt_tick(v, xd)}</text>"
        )
    for v in yt:
        lab.append(
            f'<text x="{fmt_coord(x0 - 8)}" y="{fmt_coord(fr.py(v) + 4)}" text-anchor="end">'
            f"{fmt_tick(v, yd)}</text>"
        )
    o.append(f'<g class="ticks" fill="{TEXT}">{"".join(lab)}</g>')
    o.append(
        f'<text x="{fmt_coord(fr.left + fr.w / 2)}" y="{fmt_coord(y1 + 36)}" text-anchor="middle" '
        f'fill="{TEXT}">{_e(plot.x_label)}</text>'
    )
    cy = fr.top + fr.h / 2
    o.append(
        f'<text x="16" y="{fmt_coord(cy)}" text-anchor="middle" fill="{TEXT}" '
        f'transform="rotate(-90 16 {fmt_coord(cy)})">{_e(plot.y_label)}</text>'
    )

    # legend
    if items:
        ly = y1 + 48 + _LEGEND_ROW / 2
        lg: list[str] = []
        for obj, (dx, row) in zip(items, layout, strict=True):
            gx = fr.left + dx
            gy = ly + row * _LEGEND_ROW
            lg += _glyph(obj, gx, gy, f"{pid}-hatch")
            lg.append(
                f'<text x="{fmt_coord(gx + 30)}" y="{fmt_coord(gy + 4)}" fill="{TEXT}">{_e(obj.label)}</text>'
            )
        o.append(f'<g class="legend">{"".join(lg)}</g>')

    o.append("</svg>")
    return "".join(o)


# --------------------------------------------------------------------------- the EDZ figure


def _scaled(values: Sequence[Number] | None, scale: float) -> list[float | None]:
    if values is None:
        return []
    return [float(v) * scale if _finite(v) else None for v in values]


def _finite_pair(values: Sequence[Number] | None) -> tuple[float, float] | None:
    """Two finite numbers, sorted (an exclusion window ``[t0, t1]``); None for anything else."""
    if not values or len(values) != 2:
        return None
    a, b = values
    if not (_finite(a) and _finite(b)):
        return None
    lo, hi = sorted((float(a), float(b)))
    return lo, hi


def _widen(values: Sequence[Number], width: Number | Sequence[Number], sign: float) -> list[float | None]:
    """values + sign * width (width a scalar or a per-sample sequence)."""
    out: list[float | None] = []
    for i, v in enumerate(values):
        w = width[i] if isinstance(width, (list, tuple)) else width
        out.append(float(v) + sign * float(w) if _finite(v) and _finite(w) else None)
    return out


@dataclass
class Excursions:
    """Where the simulation is outside the band (outside the exclusion window)."""

    t: list[float]
    y: list[float]  # SI
    samples: int  # evaluated samples (finite, outside the exclusion window)
    intervals: list[tuple[float, float]] = field(default_factory=list)  # runs of outside samples, +- half a step


def excursions(
    t: Sequence[Number],
    sim: Sequence[Number],
    lower: Sequence[Number],
    upper: Sequence[Number],
    exclude: Sequence[Number] | None = None,
) -> Excursions:
    """Samples where `sim` lies outside [lower, upper], ignoring t inside `exclude`."""
    ex = _finite_pair(exclude)
    xs: list[float] = []
    ys: list[float] = []
    n = 0
    runs: list[list[int]] = []  # [first, last] sample index of each run of outside samples
    # tolerant of series of unequal length (a malformed document): the samples all of them have
    for i, (ti, s, lo, hi) in enumerate(zip(t, sim, lower, upper, strict=False)):
        if not (_finite(ti) and _finite(s) and _finite(lo) and _finite(hi)):
            continue
        if ex is not None and ex[0] <= ti <= ex[1]:
            continue
        n += 1
        if s < lo or s > hi:
            xs.append(float(ti))
            ys.append(float(s))
            if runs and runs[-1][1] == i - 1:
                runs[-1][1] = i
            else:
                runs.append([i, i])
    ts = [float(v) for v in t if _finite(v)]
    half = (abs(ts[-1] - ts[0]) / (len(ts) - 1) / 2.0) if len(ts) > 1 else 0.0
    intervals = [(float(t[a]) - half, float(t[b]) + half) for a, b in runs]  # type: ignore[arg-type]
    return Excursions(xs, ys, n, intervals)


def edz_plot(
    *,
    id: str,
    title: str,
    quantity: str,
    display_unit: str,
    display_scale: float,
    t: Sequence[Number],
    mean: Sequence[Number],
    lower: Sequence[Number] | None,
    upper: Sequence[Number] | None,
    simulation: Sequence[Number] | None = None,
    exclude: Sequence[Number] | None = None,
    allowance_width: Number | Sequence[Number] = None,
    mvw: Mapping[str, Any] | None = None,
    confidence: float | None = None,
    runs: int | None = None,
    detail: bool = False,
    width: int = 720,
    height: int = 380,
    x_label: str = "time relative to reference time in s",
    x_desc: str = "time relative to the reference time",
    x_unit: str = "s",
    mvws: Sequence[Mapping[str, Any]] | None = None,
    split: Number = None,
) -> str:
    """The experimental data zone of one signal with the averaged simulation, as SVG.

    `t` is relative to the reference time (s); all values are SI and are multiplied by
    `display_scale` for drawing. `mvw` is the results document's MVW object of the signal
    ({"metric", "t": {mean, lower, upper}, "value": {mean, lower, upper}, "simulation": {t, value}}).
    `x_label`, `x_desc` and `x_unit` name the x axis (the random steer's EDZ: distance in m).

    `detail=True` draws the same layers zoomed onto the metric validity window and the
    simulation's extremum (no legend); it needs a complete `mvw`, otherwise "" is returned.

    `mvws` (the lane change) are several windows, each {"extremum": k, "t", "value",
    "simulation"}: drawn as boxes of class "box mvw" tagged "E<k>", with the simulation's
    extrema as diamonds; `split` draws a labelled dash-dot line at the split between the halves.
    """
    k = float(display_scale) if _finite(display_scale) else 1.0
    unit = pretty_unit(display_unit)
    conf = f"{confidence * 100:.0f} % " if _finite(confidence) else ""
    lines: list[Line] = []
    bands: list[Band] = []
    spans: list[Span] = []
    boxes: list[Box] = []
    points: list[Points] = []
    rugs: list[Rug] = []
    notes: list[str] = []

    ex = _finite_pair(exclude)
    if ex is not None:
        a, b = ex
        spans.append(Span(f"excluded {fmt_tick(a, 2)} … {fmt_tick(b, 2)} s", a, b))
        notes.append(f"The window from {fmt_tick(a, 2)} s to {fmt_tick(b, 2)} s is excluded from the check.")

    band = (lower, upper) if lower is not None and upper is not None and len(lower) and len(upper) else None
    has_band = band is not None
    has_allow = has_band and (_finite(allowance_width) or isinstance(allowance_width, (list, tuple)))
    if band is not None:
        if has_allow:
            bands.append(
                Band(
                    "band + allowance",
                    _scaled(_widen(band[0], allowance_width, -1.0), k),
                    _scaled(_widen(band[1], allowance_width, +1.0), k),
                    color=OKABE_ITO["sky_blue"],
                    opacity=0.16,
                    outline_dash="3 2",
                )
            )
        bands.append(
            Band(f"experiment {conf}CI", _scaled(lower, k), _scaled(upper, k), OKABE_ITO["sky_blue"], 0.42)
        )
    lines.append(Line("experiment mean", _scaled(mean, k), OKABE_ITO["black"], 1.6, "6 4"))
    sim = simulation if simulation is not None and any(_finite(v) for v in simulation) else None
    has_sim = sim is not None
    if has_sim:
        lines.append(Line("simulation mean", _scaled(sim, k), OKABE_ITO["vermillion"], 2.0))

    if mvw and isinstance(mvw, Mapping):
        metric = str(mvw.get("metric") or "extremum")
        rect = _window(mvw, k)
        if rect:
            boxes.append(Box(f"MVW {metric}", *rect, OKABE_ITO["bluish_green"]))
            notes.append(f"Metric validity window of the {metric}: {_window_text(rect, unit)}.")
        _accepted_box(mvw, k, unit, boxes, notes)
        ms = mvw.get("simulation") or {}
        if _finite(ms.get("t")) and _finite(ms.get("value")):
            points.append(
                Points(
                    f"simulation {metric}",
                    [float(ms["t"])],
                    [float(ms["value"]) * k],
                    color=OKABE_ITO["vermillion"],
                    shape="diamond",
                    size=4.0,
                )
            )
            notes.append(
                f"Simulation {metric} at {fmt_tick(ms['t'], 3)} s, {fmt_tick(ms['value'] * k, 3)} {unit}."
            )

    sim_t: list[float] = []
    sim_v: list[float] = []
    for box in mvws or []:
        if not isinstance(box, Mapping):
            continue
        mv = box.get("value") or {}
        tag = f"E{box.get('extremum')}" if box.get("extremum") is not None else "MVW"
        rect = _window(box, k)
        if rect:
            boxes.append(
                Box(
                    "MVW (extremum time × value CI)" if not any(b.cls == "box mvw" for b in boxes) else "",
                    *rect,
                    OKABE_ITO["bluish_green"],
                    opacity=0.25,
                    cls="box mvw",
                    text=tag,
                    text_below=_finite(mv.get("mean")) and float(mv["mean"]) < 0,
                )
            )
            notes.append(f"Metric validity window of extremum {box.get('extremum')}: {_window_text(rect, unit)}.")
        _accepted_box(box, k, unit, boxes, notes)
        ms = box.get("simulation") or {}
        if _finite(ms.get("t")) and _finite(ms.get("value")):
            sim_t.append(float(ms["t"]))
            sim_v.append(float(ms["value"]) * k)
            notes.append(
                f"Simulation extremum {box.get('extremum')} at {fmt_tick(ms['t'], 3)} s, "
                f"{fmt_tick(ms['value'] * k, 3)} {unit}."
            )
    if sim_t:
        points.append(Points("simulation extrema", sim_t, sim_v, color=OKABE_ITO["vermillion"],
                             shape="diamond", size=4.0))
    vmarks: list[tuple[float, str]] = []
    if _finite(split):
        vmarks.append((float(split), f"split {fmt_tick(float(split), 2)} s"))
        notes.append(f"The halves are split at {fmt_tick(float(split), 2)} s.")

    if sim is not None and band is not None:
        w = allowance_width if has_allow else 0.0
        lo = _widen(band[0], w, -1.0)
        hi = _widen(band[1], w, +1.0)
        exc = excursions(t, sim, lo, hi, ex)
        if exc.t:
            rugs.append(Rug("simulation outside band", exc.intervals))
            notes.append(
                f"The simulation is outside the band at {len(exc.t)} of {exc.samples} evaluated samples, "
                f"first at {fmt_tick(exc.t[0], 2)} {x_unit}."
            )
        else:
            notes.append(f"The simulation stays inside the band at all {exc.samples} evaluated samples.")

    xlim = ylim = None
    if vmarks and not detail:  # widen the axis so that a split just outside the grid is shown
        ts = [float(v) for v in t if _finite(v)]
        if ts:
            xlim = (min(ts[0], ts[-1], vmarks[0][0]), max(ts[0], ts[-1], vmarks[0][0]))
    if detail:
        win = mvw_limits(mvw, k)
        if win is None:
            return ""
        xlim, ylim = win
    n_runs = f" over {runs} runs" if runs else ""
    desc = (
        ("Detail around the metric validity window. " if detail else "")
        + f"{quantity} in {unit} against {x_desc}: experimental mean (dashed)"
        + (f" with its {conf}confidence band{n_runs}" if has_band else n_runs)
        + (" and the averaged simulation (solid)" if has_sim else "")
        + ". "
        + " ".join(notes)
    ).strip()
    plot = Plot(
        x=list(t),
        title=title,
        desc=desc,
        x_label=x_label,
        y_label=f"{quantity} in {unit}" if unit else quantity,
        id=id,
        lines=lines,
        bands=bands,
        spans=spans,
        boxes=boxes,
        points=points,
        rugs=rugs,
        vlines=[0.0],
        vmarks=vmarks,
        width=width,
        height=height,
        xlim=xlim,
        ylim=ylim,
        legend=not detail,
    )
    return render(plot)


def _window(d: Mapping[str, Any], k: float) -> tuple[float, float, float, float] | None:
    """(t lower, t upper, value lower, value upper) of an MVW-like ``{t: {lower, upper}, value:
    {lower, upper}}``, values times the display scale ``k``; None unless all four are finite."""
    mt, mv = d.get("t") or {}, d.get("value") or {}
    t0, t1, v0, v1 = mt.get("lower"), mt.get("upper"), mv.get("lower"), mv.get("upper")
    if not (_finite(t0) and _finite(t1) and _finite(v0) and _finite(v1)):
        return None
    return float(t0), float(t1), float(v0) * k, float(v1) * k


def _window_text(rect: tuple[float, float, float, float], unit: str) -> str:
    t0, t1, v0, v1 = rect
    return f"time {fmt_tick(t0, 3)} to {fmt_tick(t1, 3)} s, value {fmt_tick(v0, 3)} to {fmt_tick(v1, 3)} {unit}"


def _accepted_box(mvw: Mapping[str, Any], k: float, unit: str, boxes: list[Box], notes: list[str]) -> None:
    """The MVW widened by the criteria's allowances (``mvw["accepted"]``), dashed, if given."""
    rect = _window(mvw.get("accepted") or {}, k)
    if rect is None:
        return
    first = not any(b.cls == "box mvw-accepted" for b in boxes)
    boxes.append(Box("MVW + allowances (accepted)" if first else "", *rect, OKABE_ITO["bluish_green"],
                     opacity=0.0, width=1.5, cls="box mvw-accepted", dash="5 3"))
    which = f"extremum {mvw['extremum']}" if mvw.get("extremum") is not None else "window"
    t0, t1, v0, v1 = rect
    notes.append(f"With the criteria's allowances the {which} accepts {fmt_tick(t0, 3)} to "
                 f"{fmt_tick(t1, 3)} s, {fmt_tick(v0, 3)} to {fmt_tick(v1, 3)} {unit}.")


def mvw_limits(
    mvw: Mapping[str, Any] | None, scale: float = 1.0
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Axis limits (display units) framing an MVW box and the simulation's extremum."""
    if not isinstance(mvw, Mapping):
        return None
    mt, mv, ms = mvw.get("t") or {}, mvw.get("value") or {}, mvw.get("simulation") or {}
    box_t = (mt.get("lower"), mt.get("upper"))
    box_v = (mv.get("lower"), mv.get("upper"))
    if not all(_finite(v) for v in box_t + box_v):
        return None
    acc = mvw.get("accepted") or {}
    acc_t = ((acc.get("t") or {}).get("lower"), (acc.get("t") or {}).get("upper"))
    acc_v = ((acc.get("value") or {}).get("lower"), (acc.get("value") or {}).get("upper"))
    # the box's bounds are finite (checked above); the accepted window's only where given
    ts = [float(v) for v in box_t + acc_t if _finite(v)]
    vs = [float(v) * scale for v in box_v + acc_v if _finite(v)]
    if _finite(ms.get("t")) and _finite(ms.get("value")):
        ts.append(float(ms["t"]))
        vs.append(float(ms["value"]) * scale)
    t0, t1, v0, v1 = min(ts), max(ts), min(vs), max(vs)
    w = max(t1 - t0, 0.05)
    h = max(v1 - v0, abs(v1) * 0.02, 1e-12)
    return (t0 - 1.2 * w, t1 + 1.2 * w), (v0 - 1.0 * h, v1 + 1.0 * h)
