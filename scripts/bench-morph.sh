#!/usr/bin/env bash
# Benchmark of a whole-GB2312 morph on the full fonts, for the two pairs the morph is judged by:
# wall time and peak RSS of `zimorph morph -t 0.5`, then `zimorph bench morph` (per-stage CPU,
# methods, fold-overs, endpoint fidelity, size).
#   bash scripts/bench-morph.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/full-fonts.sh >/dev/null
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time >/dev/null; }
cargo build --release -q
out=target/bench && mkdir -p "$out"
f=target/full-fonts
for pair in "gkai00mp.ttf wqy-microhei.ttc" "gbsn00lp.ttf FandolHei-Regular.otf"; do
  set -- $pair
  o="$out/morph-${1%.*}-${2%.*}.ttf"
  /usr/bin/time -f '%e %M' -o "$out/time.txt" ./target/release/zimorph morph "$f/$1" "$f/$2" -t 0.5 -o "$o" --report "${o%.ttf}.json" -q \
    || [ $? -eq 3 ]  # 3: written, with fallback glyphs
  read -r wall rss < <(tail -1 "$out/time.txt")
  echo "zimorph morph $1 $2 -t 0.5: wall $wall s, peak RSS $((rss / 1024)) MB, output $(stat -c %s "$o") bytes"
  ./target/release/zimorph bench morph "$f/$1" "$f/$2"
  echo
done
