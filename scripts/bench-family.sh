#!/usr/bin/env bash
# `zimorph family --steps 5` against one `zimorph morph` on the full fonts (AR PL KaitiM GB →
# WenQuanYi Micro Hei): wall time, peak RSS, and their ratio (target: ≤ 1.3).
#   bash scripts/bench-family.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/full-fonts.sh >/dev/null
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time >/dev/null; }
cargo build --release -q
out=target/bench/family && mkdir -p "$out"
f=target/full-fonts
a="$f/gkai00mp.ttf" b="$f/wqy-microhei.ttc"
# Exit 3 means written with fallback glyphs; both are fine here.
/usr/bin/time -f '%e %M' -o "$out/morph.txt" ./target/release/zimorph morph "$a" "$b" -t 0.5 -o "$out/one.ttf" -q || [ $? -eq 3 ]
/usr/bin/time -f '%e %M' -o "$out/family.txt" ./target/release/zimorph family "$a" "$b" --steps 5 -o "$out/five" -q || [ $? -eq 3 ]
read -r mw mr < <(tail -1 "$out/morph.txt")
read -r fw fr < <(tail -1 "$out/family.txt")
echo "morph -t 0.5:      wall $mw s, peak RSS $((mr / 1024)) MB"
echo "family --steps 5:  wall $fw s, peak RSS $((fr / 1024)) MB"
python3 -c "print(f'family K=5 / morph: {$fw / $mw:.3f} (wall)')"
cmp -s "$out/one.ttf" "$out/five/morph-0.5.ttf" && echo "family t=0.5 is byte-identical to morph -t 0.5" \
  || { echo "family t=0.5 differs from morph -t 0.5"; exit 1; }
