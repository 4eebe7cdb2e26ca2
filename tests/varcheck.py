#!/usr/bin/env python3
"""Instantiates a variable font at axis values with fontTools, as a user would.

    varcheck.py VF OUT_DIR TAG=VALUE [TAG=VALUE ...]

Writes OUT_DIR/TAG-VALUE.ttf for each location (fontTools.varLib.instancer, static instance)
and prints one JSON line: the axes of fvar, the named instances, and the files written.
"""
import json, os, sys

from fontTools.ttLib import TTFont
from fontTools.varLib import instancer


def main(vf, out_dir, *locations):
    font = TTFont(vf)
    result = {
        "axes": [
            {"tag": a.axisTag, "min": a.minValue, "default": a.defaultValue, "max": a.maxValue}
            for a in font["fvar"].axes
        ],
        "instances": [dict(i.coordinates) for i in font["fvar"].instances],
        "stat_axes": [a.AxisTag for a in font["STAT"].table.DesignAxisRecord.Axis],
        "files": [],
    }
    for loc in locations:
        tag, value = loc.split("=")
        static = instancer.instantiateVariableFont(TTFont(vf), {tag: float(value)})
        path = os.path.join(out_dir, f"{tag}-{value}.ttf")
        static.save(path)
        result["files"].append(path)
    print(json.dumps(result))


if __name__ == "__main__":
    main(*sys.argv[1:])
