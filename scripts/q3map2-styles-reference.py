#!/usr/bin/env python3
"""q3map2-styles-reference.py BSP SCRIPT > tests/light/data/q3map2_styles.txt

Made from q3map2's result of `../shared/peer/pair.sh styles -fast` (with the styles map in a copy of
maps/testmaps beside a copy of pair.sh): BSP = <work>/q3map2/styles.bsp, SCRIPT = <work>/scripts/q3map2_styles.shader.
Run on q3light's result (<work>/q3light/styles.bsp, <work>/q3light/scripts/q3map2_styles.shader) it prints the same
figures for q3light (what LightStyles.LayersMatchQ3map2sRecordedLight checks).

Per surface drawn by a generated style shader: the mean light of its steady lightmap
(layer 0) and of each style layer (sampled at every triangle's vertices, edge midpoints and centroid, bilinear,
through the surface's lightmap coordinates shifted by the stage's tcMod transform), as the test reads q3light's."""
import math, re, struct, sys
d = open(sys.argv[1], 'rb').read()
text = open(sys.argv[2]).read()
L = [struct.unpack_from('<ii', d, 8 + 8 * i) for i in range(17)]
shaders = {}
for m in re.finditer(r'^(\S+/[0-9A-F]{32})\s*\n\{(.*?)^\}', text, re.S | re.M):
    stages = re.findall(r'\{([^{}]*?blendFunc GL_SRC_ALPHA GL_ONE[^{}]*?)\}', m.group(2), re.S)
    shaders[m.group(1).lower()] = stages
so = L[1][0]
name = lambda k: d[so + 72 * k: so + 72 * k + 64].split(b'\0')[0].decode().lower()
lm = d[L[14][0]:L[14][0] + L[14][1]]
def texel(p, x, y):
    x = min(max(x, 0), 127); y = min(max(y, 0), 127)
    o = p * 49152 + (y * 128 + x) * 3
    return lm[o:o + 3]
def sample(p, s, t):
    x = s * 128 - 0.5; y = t * 128 - 0.5; x0 = math.floor(x); y0 = math.floor(y); fx = x - x0; fy = y - y0
    out = []
    for c in range(3):
        a = texel(p, x0, y0)[c] * (1 - fx) + texel(p, x0 + 1, y0)[c] * fx
        b = texel(p, x0, y0 + 1)[c] * (1 - fx) + texel(p, x0 + 1, y0 + 1)[c] * fx
        out.append(a * (1 - fy) + b * fy)
    return out
vo, io = L[10][0], L[11][0]
print("# q3map2 2.5.17n -light -fast -threads 2 on maps/testmaps/baseq3/maps/styles (its BSP stage's unlit BSP):")
print("# per surface drawn by a generated style shader, per layer (0 steady, 1..3 its style stages in order),")
print("# the style and the mean lightmap value r g b (0-255) over its triangles' vertices, edge midpoints and")
print("# centroids, bilinear, through its lightmap coordinates shifted by the stage's tcMod transform.")
print("# surface layer style r g b")
fo, fl = L[13]
for i in range(fl // 104):
    s = struct.unpack_from('<12i', d, fo + 104 * i)
    n = name(s[0])
    if n not in shaders or s[7] < 0: continue
    layers = [(0, 0.0, 0.0)]
    for st in shaders[n]:
        assert '$lightmap' in st
        t = re.search(r'tcMod transform 1 0 0 1 (\S+) (\S+)', st)
        layers.append((int(re.search(r'// style (\d+)', st).group(1)), float(t.group(1)) if t else 0.0, float(t.group(2)) if t else 0.0))
    for k, (style, ds, dt) in enumerate(layers):
        acc = [0.0, 0.0, 0.0]; cnt = 0
        idx = [struct.unpack_from('<i', d, io + 4 * (s[5] + j))[0] for j in range(s[6])]
        st = lambda v: struct.unpack_from('<2f', d, vo + 44 * (s[3] + v) + 20)
        for tri in range(0, len(idx) - 2, 3):
            c = [st(idx[tri + j]) for j in range(3)]
            pts = c + [((c[j][0] + c[(j + 1) % 3][0]) / 2, (c[j][1] + c[(j + 1) % 3][1]) / 2) for j in range(3)]
            pts.append((sum(p[0] for p in c) / 3, sum(p[1] for p in c) / 3))
            for p in pts:
                v = sample(s[7], p[0] + ds, p[1] + dt)
                acc = [acc[q] + v[q] for q in range(3)]; cnt += 1
        print(i, k, style, *("%.2f" % (a / cnt) for a in acc))
