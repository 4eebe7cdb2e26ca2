#!/usr/bin/env python3
"""Checks a font the way a user's tools would, and prints one JSON line.

    fontcheck.py FONT

- fontTools opens it, decompiles every table and every glyph, and compiles it again;
- the OpenType Sanitizer (ots-sanitize, from the opentype-sanitizer package) accepts it;
- reports the cmap (code points), glyph count and the tables present.
Exit status 0 when both checks pass, 1 otherwise.
"""
import io, json, os, sys, tempfile

from fontTools.ttLib import TTFont
import ots


def main(path):
    result = {"path": path, "fonttools": None, "ots": None}
    try:
        font = TTFont(path, lazy=False)
        font.ensureDecompiled()
        glyf = font["glyf"] if "glyf" in font else None
        empty = 0
        if glyf is not None:
            for name in font.getGlyphOrder():
                g = glyf[name]
                if g.isComposite():
                    g.getComponentNames(glyf)
                if g.numberOfContours == 0:
                    empty += 1
        buf = io.BytesIO()
        font.save(buf)
        cmap = font.getBestCmap() or {}
        result.update(
            fonttools="ok",
            glyphs=len(font.getGlyphOrder()),
            empty_glyphs=empty,
            tables=sorted(t for t in font.keys() if t != "GlyphOrder"),
            cmap=sorted(cmap.keys()),
            empty_mapped=sorted(c for c, n in cmap.items() if glyf is not None and glyf[n].numberOfContours == 0),
            family=font["name"].getDebugName(1),
        )
    except Exception as e:  # noqa: BLE001 - any failure is the finding
        result["fonttools"] = f"{type(e).__name__}: {e}"
    with tempfile.TemporaryDirectory() as d:
        r = ots.sanitize(path, os.path.join(d, "out.ttf"), capture_output=True)
        result["ots"] = "ok" if r.returncode == 0 else (r.stderr or r.stdout).decode("utf-8", "replace").strip()
    print(json.dumps(result))
    return 0 if result["fonttools"] == "ok" and result["ots"] == "ok" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
