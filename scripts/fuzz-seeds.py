#!/usr/bin/env python3
"""Seeds for the `outline` fuzz target: real glyphs of the test fonts, written in the target's
input format (a character selector byte, then 5-byte records: op, x·16, y·16 as little-endian
i16; op 0 starts a contour, 1 a line, 134 a quadratic whose control point the target puts 6 units
off its end).

    .venv/bin/python scripts/fuzz-seeds.py fuzz/corpus/outline
"""
import os, struct, sys

from fontTools.pens.recordingPen import RecordingPen
from fontTools.ttLib import TTFont

ROOT = os.path.join(os.path.dirname(__file__), "..")


def records(font, ch):
    glyphs = font.getGlyphSet()
    name = font.getBestCmap().get(ord(ch))
    if name is None:
        return None
    pen = RecordingPen()
    glyphs[name].draw(pen)
    scale = 1024 / font["head"].unitsPerEm
    out = bytearray()
    for op, args in pen.value:
        if op == "moveTo":
            pts, code = args, 0
        elif op == "lineTo":
            pts, code = args, 1
        elif op in ("qCurveTo", "curveTo"):
            pts, code = args[-1:], 134  # 134 % 8 = 6: a quadratic, control point 6 units off
        else:
            continue
        for x, y in pts:
            q = lambda v: max(-32768, min(32767, int(v * scale * 16)))
            out += struct.pack("<Bhh", code, q(x), q(y))
    return bytes(out)


def main(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    n = 0
    for name in ["gkai00mp-subset.ttf", "wqy-microhei-subset.ttf", "FandolHei-subset.otf"]:
        font = TTFont(os.path.join(ROOT, "fonts-test", name))
        for sel, ch in enumerate("永口一"):
            data = records(font, ch)
            if data:
                with open(os.path.join(out_dir, f"{name}-{ord(ch):04x}"), "wb") as f:
                    f.write(bytes([sel]) + data)
                n += 1
    print(f"{n} seeds in {out_dir}")


if __name__ == "__main__":
    main(sys.argv[1])
