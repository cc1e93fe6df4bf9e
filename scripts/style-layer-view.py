#!/usr/bin/env python3
"""style_view.py BSP SCRIPT SLOT OUT: a copy of a lit BSP in which the surfaces drawn by generated style shaders
show their style layer SLOT (1..3; 0: the steady lightmap) through their own lightmap coordinates (shifted by the
stage's tcMod transform), all generated shader entries renamed 'styled', and (SLOT > 0) every other lightmapped
surface made vertex lit, so that `q3light diff` compares that layer of two compiles:

    for n in 0 1 2 3; do
      scripts/style-layer-view.py W/q3map2/styles.bsp W/scripts/q3map2_styles.shader $n ref$n.bsp
      scripts/style-layer-view.py W/q3light/styles.bsp W/q3light/scripts/q3map2_styles.shader $n new$n.bsp
      build/q3light/q3light diff ref$n.bsp new$n.bsp
    done
"""
import re, struct, sys
bsp_path, script_path, slot, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
d = bytearray(open(bsp_path, 'rb').read())
lumps = [list(struct.unpack_from('<ii', d, 8 + 8 * i)) for i in range(17)]
text = open(script_path).read()
shaders = {}
for m in re.finditer(r'^(\S+/[0-9A-F]{32})\s*\n\{(.*?)^\}', text, re.S | re.M):
    stages = re.findall(r'\{([^{}]*?blendFunc GL_SRC_ALPHA GL_ONE[^{}]*?)\}', m.group(2), re.S)
    shaders[m.group(1).lower()] = stages
so, sl = lumps[1]
names = [d[so + 72 * k: so + 72 * k + 64].split(b'\0')[0].decode().lower() for k in range(sl // 72)]
generated = {k for k, n in enumerate(names) if n in shaders}
for k in generated:
    d[so + 72 * k: so + 72 * k + 64] = b'styled'.ljust(64, b'\0')
fo, fl = lumps[13]
vo = lumps[10][0]
for i in range(fl // 104):
    base = fo + 104 * i
    s = list(struct.unpack_from('<12i', d, base))
    if s[7] < 0 or slot == 0:
        continue
    if s[0] not in generated or len(shaders[names[s[0]]]) < slot:
        struct.pack_into('<i', d, base + 28, -3)  # not compared in this layer
        continue
    stage = shaders[names[s[0]]][slot - 1]
    if '$lightmap' not in stage:
        sys.exit(f"{script_path}: {names[s[0]]}: layer {slot} on another page (not handled)")
    t = re.search(r'tcMod transform 1 0 0 1 (\S+) (\S+)', stage)
    ds, dt = (float(t.group(1)), float(t.group(2))) if t else (0.0, 0.0)
    for v in range(s[3], s[3] + s[4]):
        o = vo + 44 * v + 20
        a, b = struct.unpack_from('<2f', d, o)
        struct.pack_into('<2f', d, o, a + ds, b + dt)
open(out, 'wb').write(d)
