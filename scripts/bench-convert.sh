#!/usr/bin/env bash
# Benchmark of `zimorph convert --charset gb2312` on the full fonts: wall time, peak RSS, output
# size against input size, and fidelity of the written glyphs (zimorph compare).
#   bash scripts/bench-convert.sh
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/full-fonts.sh >/dev/null
command -v /usr/bin/time >/dev/null || { apt-get update -qq && apt-get install -y -qq time >/dev/null; }
cargo build --release -q
out=target/bench && mkdir -p "$out"
printf '%-24s %8s %10s %10s %10s\n' font wall_s peak_MB in_MB out_MB
for f in gkai00mp.ttf gbsn00lp.ttf wqy-microhei.ttc FandolHei-Regular.otf; do
  o="$out/convert-${f%.*}.ttf"
  /usr/bin/time -f '%e %M' -o "$out/time.txt" ./target/release/zimorph convert "target/full-fonts/$f" -o "$o" -q
  read -r wall rss < "$out/time.txt"
  awk -v f="$f" -v w="$wall" -v r="$rss" -v i="$(stat -c %s "target/full-fonts/$f")" -v o="$(stat -c %s "$o")" \
    'BEGIN { printf "%-24s %8s %10.1f %10.2f %10.2f\n", f, w, r/1024, i/1048576, o/1048576 }'
done
for f in gkai00mp.ttf FandolHei-Regular.otf; do
  echo "fidelity of $f:"; ./target/release/zimorph compare "target/full-fonts/$f" "$out/convert-${f%.*}.ttf" --worst 5
done
