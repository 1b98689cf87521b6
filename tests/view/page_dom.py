#!/usr/bin/env python3
"""Read plc-view's page as Chromium dumped it (--dump-dom): the text of
every element with an id of docs/VIEW.md's DOM table, one `id=text` line
each, in the table's order. An id the page does not have is printed as
`id=` with nothing after it.

    chromium --headless --dump-dom URL | page_dom.py
"""
import sys
from html.parser import HTMLParser

IDS = ("notice", "torque", "sto-a", "sto-b", "state", "cause", "tcp-speed",
       "min-distance", "approach", "time", "counter", "status")
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link",
        "meta", "source", "track", "wbr"}


class Texts(HTMLParser):
    def __init__(self):
        super().__init__()
        self.open = []      # [id or None] per open element
        self.text = {}

    def handle_starttag(self, tag, attrs):
        if tag in VOID:
            return
        ident = dict(attrs).get("id")
        self.open.append(ident if ident in IDS else None)
        if ident in IDS:
            self.text.setdefault(ident, "")

    def handle_endtag(self, tag):
        if tag not in VOID and self.open:
            self.open.pop()

    def handle_data(self, data):
        for ident in self.open:
            if ident is not None:
                self.text[ident] += data


parser = Texts()
parser.feed(sys.stdin.read())
for ident in IDS:
    print(f"{ident}={' '.join(parser.text.get(ident, '').split())}")
