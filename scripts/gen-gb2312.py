#!/usr/bin/env python3
"""Writes data/gb2312.txt: the GB2312 character set in code order.

Line 1 holds the 682 symbols (rows 0xA1-0xA9), line 2 the 6763 hanzi (rows 0xB0-0xF7),
decoded with Python's strict `gb2312` codec, which knows exactly which cells are assigned.
Run from the repository root: python3 scripts/gen-gb2312.py
"""
symbols, hanzi = [], []
for hi in range(0xA1, 0xF8):
    for lo in range(0xA1, 0xFF):
        try:
            ch = bytes([hi, lo]).decode("gb2312")
        except UnicodeDecodeError:
            continue
        (hanzi if hi >= 0xB0 else symbols).append(ch)
assert len(symbols) == 682 and len(hanzi) == 6763
with open("data/gb2312.txt", "w", encoding="utf-8") as f:
    f.write("".join(symbols) + "\n" + "".join(hanzi) + "\n")
