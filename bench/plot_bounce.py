#!/usr/bin/env python3
"""Draws bounce_bench's CSV as an SVG (standard library only): for each map, the lightmaps' RMS error
against the converged reference (reference noise removed, % of the mean indirect light) over the bounce
phase's CPU time, and over the rays per patch with a 1/sqrt(n) guide, one line per patch size.

    bench/plot_bounce.py build-bounce/bench-bounce/bounce_bench.csv docs/bounce_bench.svg
"""
import csv
import math
import sys
from collections import defaultdict

COLOURS = {16.0: "#d62728", 32.0: "#1f77b4", 64.0: "#2ca02c"}
PANEL_W, PANEL_H, MARGIN_L, MARGIN_R, MARGIN_T, MARGIN_B = 340, 250, 62, 18, 34, 46


def log_ticks(lo, hi):
    ticks = []
    e = math.floor(math.log10(lo))
    while 10 ** e <= hi * 1.0001:
        for m in (1, 2, 5):
            v = m * 10 ** e
            if lo * 0.9999 <= v <= hi * 1.0001:
                ticks.append(v)
        e += 1
    return ticks


def fmt(v):
    return f"{v:g}" if v >= 0.01 else f"{v:.0e}"


def panel(out, x0, y0, title, xlabel, series, xlo, xhi, ylo, yhi, guide=None):
    def px(x):
        return x0 + MARGIN_L + (math.log10(x) - math.log10(xlo)) / (math.log10(xhi) - math.log10(xlo)) * (
            PANEL_W - MARGIN_L - MARGIN_R)

    def py(y):
        return y0 + PANEL_H - MARGIN_B - (math.log10(y) - math.log10(ylo)) / (math.log10(yhi) - math.log10(ylo)) * (
            PANEL_H - MARGIN_T - MARGIN_B)

    left, right = x0 + MARGIN_L, x0 + PANEL_W - MARGIN_R
    top, bottom = y0 + MARGIN_T, y0 + PANEL_H - MARGIN_B
    out.append(f'<rect x="{left}" y="{top}" width="{right - left}" height="{bottom - top}" fill="none" stroke="#444"/>')
    out.append(f'<text x="{(left + right) / 2}" y="{y0 + 20}" text-anchor="middle" font-size="13">{title}</text>')
    out.append(f'<text x="{(left + right) / 2}" y="{bottom + 36}" text-anchor="middle" font-size="11">{xlabel}</text>')
    out.append(f'<text x="{x0 + 14}" y="{(top + bottom) / 2}" text-anchor="middle" font-size="11" '
               f'transform="rotate(-90 {x0 + 14} {(top + bottom) / 2})">RMS error, % of mean indirect</text>')
    for t in log_ticks(xlo, xhi):
        out.append(f'<line x1="{px(t):.1f}" y1="{bottom}" x2="{px(t):.1f}" y2="{top}" stroke="#ddd"/>')
        out.append(f'<text x="{px(t):.1f}" y="{bottom + 14}" text-anchor="middle" font-size="10">{fmt(t)}</text>')
    for t in log_ticks(ylo, yhi):
        out.append(f'<line x1="{left}" y1="{py(t):.1f}" x2="{right}" y2="{py(t):.1f}" stroke="#ddd"/>')
        out.append(f'<text x="{left - 4}" y="{py(t) + 3:.1f}" text-anchor="end" font-size="10">{fmt(t)}</text>')
    if guide:
        (gx0, gy0), (gx1, gy1) = guide
        out.append(f'<line x1="{px(gx0):.1f}" y1="{py(gy0):.1f}" x2="{px(gx1):.1f}" y2="{py(gy1):.1f}" '
                   'stroke="#888" stroke-dasharray="4 3"/>')
        out.append(f'<text x="{px(gx1) - 4:.1f}" y="{py(gy1) - 5:.1f}" text-anchor="end" font-size="10" '
                   'fill="#666">1/√n</text>')
    for size, points in sorted(series.items()):
        colour = COLOURS.get(size, "#000")
        pts = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in points)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{colour}" stroke-width="1.6"/>')
        for x, y in points:
            out.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="2.6" fill="{colour}"/>')


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1])))
    maps = []
    for r in rows:
        if r["map"] not in maps:
            maps.append(r["map"])
    out = []
    width, height = 2 * PANEL_W, len(maps) * PANEL_H + 30
    for k, name in enumerate(maps):
        by_time, by_rays = defaultdict(list), defaultdict(list)
        for r in rows:
            err = float(r["relative_error_percent"])
            if r["map"] != name or err <= 0:
                continue
            size = float(r["patch_size"])
            by_time[size].append((float(r["cpu_seconds"]), err))
            by_rays[size].append((float(r["rays_per_patch"]), err))
        if not by_time:
            continue
        xs = [x for s in by_time.values() for x, _ in s]
        ns = [x for s in by_rays.values() for x, _ in s]
        ys = [y for s in by_time.values() for _, y in s]
        ylo, yhi = min(ys) / 1.5, max(ys) * 1.5
        y0 = k * PANEL_H
        panel(out, 0, y0, f"{name}: error over CPU time", "bounce CPU seconds (all threads)", by_time,
              min(xs) / 1.5, max(xs) * 1.5, ylo, yhi)
        # Guide through the largest patch size's first point, falling as 1/sqrt(n).
        first = sorted(by_rays[max(by_rays)])[0]
        guide = (first, (max(ns), first[1] * math.sqrt(first[0] / max(ns))))
        panel(out, PANEL_W, y0, f"{name}: error over rays per patch", "first-bounce rays per patch", by_rays,
              min(ns) / 1.5, max(ns) * 1.5, min(ylo, guide[1][1] / 1.2), yhi, guide)
    lx = 20
    for size, colour in COLOURS.items():
        out.append(f'<line x1="{lx}" y1="{height - 12}" x2="{lx + 22}" y2="{height - 12}" stroke="{colour}" '
                   'stroke-width="2"/>')
        out.append(f'<text x="{lx + 27}" y="{height - 8}" font-size="11">patch {size:g} units</text>')
        lx += 130
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif">',
           f'<rect width="{width}" height="{height}" fill="white"/>'] + out + ["</svg>"]
    open(sys.argv[2], "w").write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
