#!/usr/bin/env python3
"""docs/figures/texels-frontier.svg from texel_frontier.sh's table: per scene, RMSE against the per-pixel
reference (sky and studio.exr, mean of the two) as a function of the file's bytes (top row) and of the bake's
CPU seconds (bottom row), one line per method.

    bash bench/experiments/texel_frontier.sh > frontier.txt
    python3 bench/experiments/texel_frontier_figure.py frontier.txt docs/figures/texels-frontier.svg
"""
import math
import sys

rows = [line.split() for line in open(sys.argv[1]) if line.strip() and not line.startswith("scene")]
scenes = ["box", "room", "bunny"]
methods = {"vertices": ("adaptive vertices, least squares", "#1f77b4"),
           "texels": ("texels, uniform (10-bit)", "#d62728"),
           "texels8": ("texels, uniform (8-bit)", "#ff9896"),
           "adaptive": ("texels, adaptive (tolerance 2 %)", "#2ca02c")}
points = {}
for scene, method, setting, size, cpu, traced, sky, studio in rows:
    key = "texels8" if method == "texels" and "bits_8" in setting else method
    points.setdefault((scene, key), []).append((int(size), float(cpu), (float(sky) + float(studio)) / 2))

W, H, pad, gap = 300, 220, 46, 24
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{3 * W + 4 * gap}" height="{2 * H + 3 * gap + 60}" '
       'font-family="sans-serif" font-size="11">', '<rect width="100%" height="100%" fill="white"/>']
for r, (axis, label) in enumerate([(0, "file bytes"), (1, "bake CPU seconds (user + sys)")]):
    for c, scene in enumerate(scenes):
        x0, y0 = gap + c * (W + gap), gap + r * (H + gap)
        series = {k: sorted((p[axis], p[2]) for p in v) for (s, k), v in points.items() if s == scene}
        xs = [x for v in series.values() for x, _ in v]
        ys = [y for v in series.values() for _, y in v]
        lx0, lx1 = math.log10(min(xs)) - 0.05, math.log10(max(xs)) + 0.05
        y1 = max(ys) * 1.1
        X = lambda x: x0 + pad + (math.log10(x) - lx0) / (lx1 - lx0) * (W - pad - 8)
        Y = lambda y: y0 + H - 28 - y / y1 * (H - 40)
        svg.append(f'<rect x="{x0 + pad}" y="{y0 + 12}" width="{W - pad - 8}" height="{H - 40}" fill="none" stroke="#999"/>')
        svg.append(f'<text x="{x0 + pad}" y="{y0 + 8}" font-weight="bold">{scene}</text>')
        svg.append(f'<text x="{x0 + W / 2}" y="{y0 + H - 4}" text-anchor="middle">{label} (log)</text>')
        for k in range(5):
            y = y1 * k / 4
            svg.append(f'<text x="{x0 + pad - 4}" y="{Y(y) + 4:.1f}" text-anchor="end">{y:.2f}</text>')
        for e in range(math.floor(lx0), math.ceil(lx1) + 1):
            for m in (1, 2, 5):
                v = m * 10 ** e
                if lx0 <= math.log10(v) <= lx1:
                    text = f"{v / 1000:g}k" if axis == 0 and v >= 1000 else f"{v:g}"
                    svg.append(f'<text x="{X(v):.1f}" y="{y0 + H - 16}" text-anchor="middle">{text}</text>')
        for key, v in series.items():
            colour = methods[key][1]
            path = " ".join(f"{'M' if i == 0 else 'L'}{X(x):.1f},{Y(y):.1f}" for i, (x, y) in enumerate(v))
            svg.append(f'<path d="{path}" fill="none" stroke="{colour}" stroke-width="2"/>')
            for x, y in v:
                svg.append(f'<circle cx="{X(x):.1f}" cy="{Y(y):.1f}" r="3" fill="{colour}"/>')
    svg.append(f'<text x="{gap}" y="{gap + r * (H + gap) + H / 2}" transform="rotate(-90 {gap - 10} '
               f'{gap + r * (H + gap) + H / 2})" text-anchor="middle">RMSE, % of peak</text>')
ly = 2 * H + 3 * gap
for i, (name, colour) in enumerate(methods.values()):
    lx = gap + pad + i * 230
    svg.append(f'<rect x="{lx}" y="{ly}" width="14" height="4" fill="{colour}"/>')
    svg.append(f'<text x="{lx + 20}" y="{ly + 6}">{name}</text>')
svg.append(f'<text x="{gap + pad}" y="{ly + 30}">RMSE of the picture against the per-pixel reference, mean of the sky and '
           'studio.exr, 320x240 (bench/experiments/texel_frontier.sh, 512 rays)</text>')
svg.append("</svg>")
open(sys.argv[2], "w").write("\n".join(svg) + "\n")
