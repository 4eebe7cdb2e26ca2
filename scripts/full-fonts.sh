#!/usr/bin/env bash
# Installs the full GB2312-complete fonts that the benchmarks and the scale run use, and gathers
# them under target/full-fonts/ (Debian packages; Fandol comes from texlive-lang-chinese, unpacked
# with dpkg -x rather than installed, since the package is large).
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/full-fonts
mkdir -p "$out"
if [ ! -f /usr/share/fonts/truetype/arphic-gkai00mp/gkai00mp.ttf ] \
   || [ ! -f /usr/share/fonts/truetype/arphic-gbsn00lp/gbsn00lp.ttf ] \
   || [ ! -f /usr/share/fonts/truetype/wqy/wqy-microhei.ttc ]; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
    fonts-arphic-gkai00mp fonts-arphic-gbsn00lp fonts-wqy-microhei >/dev/null
fi
cp -f /usr/share/fonts/truetype/arphic-gkai00mp/gkai00mp.ttf "$out/"
cp -f /usr/share/fonts/truetype/arphic-gbsn00lp/gbsn00lp.ttf "$out/"
cp -f /usr/share/fonts/truetype/wqy/wqy-microhei.ttc "$out/"
if [ ! -f "$out/FandolHei-Regular.otf" ]; then
  tmp=$(mktemp -d)
  (cd "$tmp" && apt-get download texlive-lang-chinese >/dev/null 2>&1 && dpkg -x texlive-lang-chinese_*.deb x)
  cp -f "$tmp"/x/usr/share/texlive/texmf-dist/fonts/opentype/public/fandol/*.otf "$out/"
  rm -rf "$tmp"
fi
ls -l "$out"
