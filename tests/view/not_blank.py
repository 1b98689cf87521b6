#!/usr/bin/env python3
"""Exit 0 when a screenshot of plc-view's page is not blank, 1 when it is,
2 when it cannot be read; one line on stdout says what was measured.

    not_blank.py SHOT.png

Not blank: the whole image has more than 200 distinct colours and less than
90 % of its pixels in its most common colour; and the 3D view (the left
two thirds of the band from 8 % to 50 % of the height, where the page puts
it) has more than 100 distinct colours, so WebGL drew shaded capsules there,
not just its clear colour.
"""
import sys

from PIL import Image

try:
    image = Image.open(sys.argv[1]).convert("RGB")
except (OSError, IndexError) as err:
    print(f"not_blank.py: {err}")
    sys.exit(2)


def colours(img):
    counts = img.getcolors(maxcolors=1 << 24)
    return len(counts), max(c for c, _ in counts) / (img.width * img.height)


width, height = image.size
distinct, dominant = colours(image)
view = image.crop((int(0.02 * width), int(0.08 * height), int(0.66 * width), int(0.50 * height)))
view_distinct, _ = colours(view)
ok = distinct > 200 and dominant < 0.90 and view_distinct > 100
print(f"{sys.argv[1]}: {width}x{height}, {distinct} colours, most common {dominant:.0%}; "
      f"3D view {view_distinct} colours -> {'not blank' if ok else 'BLANK'}")
sys.exit(0 if ok else 1)
