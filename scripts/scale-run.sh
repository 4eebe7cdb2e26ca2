#!/usr/bin/env bash
# The scale run (not CI): morphs every pair of the GB2312-complete fonts Debian ships — AR PL
# KaitiM GB, AR PL SungtiL GB, WenQuanYi Micro Hei, and the Fandol Song, Hei, Kai and Fang — at
# t = 0.5 over the whole GB2312, and prints one table row per pair: glyphs by method, glyphs with
# warnings, fold-overs, glyphs with strokes moved straight, wall time, exit code, and whether the
# OpenType Sanitizer accepts the output.
#   bash scripts/scale-run.sh            (uses .venv from scripts/test.sh for the sanitizer)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/full-fonts.sh >/dev/null
[ -x .venv/bin/python ] || { python3 -m venv .venv && .venv/bin/pip install -q -r tests/requirements.txt && cp tests/requirements.txt .venv/requirements.txt; }
cargo build --release -q
f=target/full-fonts
out=target/scale && mkdir -p "$out"
fonts=(gkai00mp.ttf gbsn00lp.ttf wqy-microhei.ttc FandolSong-Regular.otf FandolHei-Regular.otf FandolKai-Regular.otf FandolFang-Regular.otf)
echo "| source | target | stroke | generic | fallback | warnings | fold-overs | straight | wall s | exit | OTS |"
echo "|---|---|---|---|---|---|---|---|---|---|---|"
for ((i = 0; i < ${#fonts[@]}; i++)); do
  for ((j = i + 1; j < ${#fonts[@]}; j++)); do
    a=${fonts[i]} b=${fonts[j]}
    o="$out/${a%.*}--${b%.*}.ttf"
    start=$(date +%s.%N)
    set +e
    ./target/release/zimorph morph "$f/$a" "$f/$b" -t 0.5 -o "$o" --report "${o%.ttf}.json" -q
    code=$?
    set -e
    wall=$(python3 -c "print(f'{$(date +%s.%N) - $start:.1f}')")
    ots=$(.venv/bin/python -c "import ots,sys; r=ots.sanitize('$o','/dev/null',capture_output=True); print('pass' if r.returncode==0 else 'FAIL')" 2>/dev/null || echo "no output")
    python3 - "$a" "$b" "${o%.ttf}.json" "$wall" "$code" "$ots" <<'PY'
import json, sys
a, b, path, wall, code, ots = sys.argv[1:]
try:
    r = json.load(open(path))
    m = r["methods"]
    print(f"| {a} | {b} | {m.get('stroke', 0)} | {m.get('generic', 0)} | {m.get('fallback', 0)} | "
          f"{r['with_warnings']} | {r['fold_overs']} | {r['straight_glyphs']} | {wall} | {code} | {ots} |")
except (OSError, ValueError, KeyError) as e:
    print(f"| {a} | {b} | – | – | – | – | – | – | {wall} | {code} | no report ({e}) |")
PY
  done
done
