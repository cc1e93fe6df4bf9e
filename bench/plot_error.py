#!/usr/bin/env python3
"""Draws error_bench's CSV as an SVG (standard library only): per map, each configuration's true error
(lightmaps RMS against the converged reference, its noise taken out, 0-255 units) over its wall time, one
curve per tool through its configurations in order of time.

    bench/plot_error.py docs/error_bench.csv docs/error_bench.svg
"""
import csv
import math
import sys
from collections import defaultdict

from plot_bounce import log_ticks as ticks  # the same log-axis ticks as bounce_bench's plot

COLOURS = {"q3light": "#d62728", "q3map2": "#1f77b4"}
W, H, ML, MR, MT, MB = 360, 270, 60, 16, 34, 46


def panel(svg, x0, title, rows):
    xs = [float(r["wall_s"]) for r in rows]
    ys = [max(float(r["true_rmse"]), 1e-3) for r in rows]
    xlo, xhi = min(xs) / 1.3, max(xs) * 1.3
    ylo, yhi = min(ys) / 1.3, max(ys) * 1.3

    def px(x):
        return x0 + ML + (math.log(x) - math.log(xlo)) / (math.log(xhi) - math.log(xlo)) * (W - ML - MR)

    def py(y):
        return MT + (math.log(yhi) - math.log(y)) / (math.log(yhi) - math.log(ylo)) * (H - MT - MB)

    svg.append(f'<text x="{x0 + W / 2}" y="20" text-anchor="middle" font-weight="bold">{title}</text>')
    svg.append(f'<rect x="{x0 + ML}" y="{MT}" width="{W - ML - MR}" height="{H - MT - MB}" fill="none" stroke="#888"/>')
    for t in ticks(xlo, xhi):
        svg.append(f'<text x="{px(t):.1f}" y="{H - MB + 14}" text-anchor="middle">{t:g}</text>')
    for t in ticks(ylo, yhi):
        svg.append(f'<text x="{x0 + ML - 4}" y="{py(t) + 4:.1f}" text-anchor="end">{t:g}</text>')
    svg.append(f'<text x="{x0 + ML + (W - ML - MR) / 2}" y="{H - 8}" text-anchor="middle">wall seconds</text>')
    svg.append(f'<text x="{x0 + 14}" y="{MT + (H - MT - MB) / 2}" text-anchor="middle" '
               f'transform="rotate(-90 {x0 + 14} {MT + (H - MT - MB) / 2})">true RMS error (0-255)</text>')
    by_tool = defaultdict(list)
    for r, x, y in zip(rows, xs, ys):
        by_tool[r["tool"]].append((x, y, r["options"].replace(" -bounceseed 303", "")))
    for tool, points in by_tool.items():
        points.sort()
        colour = COLOURS.get(tool, "#444")
        path = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y, _ in points)
        svg.append(f'<polyline points="{path}" fill="none" stroke="{colour}" stroke-width="1.5"/>')
        for x, y, label in points:
            svg.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3" fill="{colour}"/>')
            svg.append(f'<text x="{px(x) + 4:.1f}" y="{py(y) - 4:.1f}" fill="{colour}">{label}</text>')


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    maps = list(dict.fromkeys(r["map"] for r in rows))
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W * len(maps)}" height="{H + 20}" '
           'font-family="sans-serif" font-size="9">', '<rect width="100%" height="100%" fill="white"/>']
    for i, m in enumerate(maps):
        panel(svg, i * W, m, [r for r in rows if r["map"] == m])
    for i, (tool, colour) in enumerate(COLOURS.items()):
        svg.append(f'<text x="{10 + 70 * i}" y="{H + 14}" fill="{colour}" font-size="11">{tool}</text>')
    svg.append("</svg>")
    open(sys.argv[2], "w").write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
