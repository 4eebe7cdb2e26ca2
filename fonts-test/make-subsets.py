#!/usr/bin/env python3
"""Makes the small test fonts in fonts-test/ from the full fonts.

    bash scripts/full-fonts.sh                      # full fonts into target/full-fonts/
    python3 fonts-test/make-subsets.py [HANZI_WRITER_DATA_DIR]

The character list (fonts-test/chars.txt) is chosen once: the most frequent hanzi, GB2312 hanzi
spread over stroke counts 1-30 (stroke counts from the hanzi-writer-data package, so the data dir
is needed only when chars.txt is made anew), and a spread of GB2312 symbols including the two cells
that fonts map to different code points. Each font is subset with the fontTools subsetter, keeping
its glyph outlines as they are (composites stay composites, CFF stays CFF).
"""
import json, os, sys
from fontTools import subset
from fontTools.ttLib import TTFont

HERE = os.path.dirname(os.path.abspath(__file__))
FULL = os.path.join(HERE, "..", "target", "full-fonts")
FREQUENT = (
    "的一是不了人我在有他这中大来上国个到说们为子和你地出道也时年得就那要下以生会自着去之过家学对"
    "可里后小么心多天而能好都然没日于起还发成事只作当想看文无开手十用主行方又如前所本见经头面公同"
    "三已老从动两长知民样现分将外但身些与高意进把法此实回二理美点月明其种声全工己话儿者向情部正名"
    "定女问力机给等几很业最间新什打便位因重被走电四第门相次东政海口使教西再平真听世气信北少关并内"
)
DEMO = "永国字体书法"  # the characters the README and previews show
SYMBOLS = "　、。・―～…“”《》【】±×÷∶√≠≤≥∞℃￥§№☆★○●◎◇◆□■△▲※→←↑↓⒈⑴①㈠ⅠⅫ！＂＃％＆（）＊＋，－．／０１９：；＜＝＞？＠ＡＺ［＼］ａｚ｛｜｝ぁあゑんァアヶΑΩαδσωАЯаяāáǎàㄅㄩ─┼╋"
FONTS = [  # (source file, face number, output name)
    ("gkai00mp.ttf", 0, "gkai00mp-subset.ttf"),
    ("gbsn00lp.ttf", 0, "gbsn00lp-subset.ttf"),
    ("wqy-microhei.ttc", 0, "wqy-microhei-subset.ttf"),
    ("FandolHei-Regular.otf", 0, "FandolHei-subset.otf"),
]


def gb2312():
    with open(os.path.join(HERE, "..", "data", "gb2312.txt"), encoding="utf-8") as f:
        symbols, hanzi = f.read().split("\n")[:2]
    return symbols, hanzi


def choose(data_dir):
    symbols, hanzi = gb2312()
    chosen = [c for c in DEMO + FREQUENT if c in hanzi]
    by_count = {}
    for c in hanzi:
        if c == "虍":  # known outlier of the stroke data (its template does not match the font)
            continue
        with open(os.path.join(data_dir, c + ".json"), encoding="utf-8") as f:
            by_count.setdefault(len(json.load(f)["strokes"]), []).append(c)
    for n in range(1, 31):
        cands = by_count.get(n, [])
        k = min(6, len(cands))
        for i in range(k):  # evenly over GB2312 order, so both levels are represented
            c = cands[(i * len(cands)) // k]
            if c not in chosen:
                chosen.append(c)
    chosen += [c for c in SYMBOLS if c in symbols]
    return "".join(chosen)


def main():
    path = os.path.join(HERE, "chars.txt")
    if len(sys.argv) > 1:
        with open(path, "w", encoding="utf-8") as f:
            f.write(choose(sys.argv[1]) + "\n")
    with open(path, encoding="utf-8") as f:
        chars = f.read().strip()
    # The two cells fonts map differently: keep both code points so either mapping survives.
    unicodes = sorted(set(map(ord, chars)) | {0x00B7, 0x30FB, 0x2014, 0x2015})
    for src, number, out in FONTS:
        opts = subset.Options()
        opts.font_number = number
        opts.layout_features = []
        opts.name_IDs = ["*"]
        opts.name_languages = ["*"]
        opts.notdef_outline = True
        opts.glyph_names = False
        opts.hinting = False
        opts.desubroutinize = False
        font = subset.load_font(os.path.join(FULL, src), opts)
        sub = subset.Subsetter(opts)
        sub.populate(unicodes=unicodes)
        sub.subset(font)
        subset.save_font(font, os.path.join(HERE, out), opts)
        print(out, len(TTFont(os.path.join(HERE, out)).getGlyphOrder()), "glyphs")


if __name__ == "__main__":
    main()
