#!/usr/bin/python3
"""HTML pages opened in headless Chromium (Debian's `chromium`), and PNGs decoded without an
imaging library: shared by the tests that check skelpipe's report pages (tests/cli/test_report.py,
tests/acceptance/test_default_pipeline.py).

- decode_png(bytes): an (h, w, channels) uint8 array (ISO/IEC 15948: chunks, CRCs, zlib, filters).
- reference_errors(text, page_dir, what): what a self-contained page must not have (scripts,
  frames, links; any URL that is not data: or a relative .html / .png that exists).
- Opened(page, work): the page's DOM, console lines, the requests it made (NetLog, through a proxy
  that refuses everything) and a screenshot.
- open_errors(page, work): all of the above for one page as a list of messages (empty: clean).
"""

import html.parser
import json
import os
import re
import shutil
import struct
import subprocess
import urllib.parse
import zlib

import numpy as np

CHROMIUM = shutil.which("chromium")
INSTALL_HINT = ("headless Chromium is needed to open the HTML reports: install Debian's `chromium` "
                "package (`apt-get install -y --no-install-recommends chromium`, which "
                "scripts/install-deps.sh does)")
WINDOW = (1100, 2400)
CHROMIUM_TIMEOUT = 180

# --------------------------------------------------------------------------------------------
# PNG decoding (ISO/IEC 15948: chunks, zlib, per-row filters)
# --------------------------------------------------------------------------------------------


def decode_png(data):
    """(height, width, channels) uint8 of an 8-bit, non-interlaced grey / RGB / RGBA PNG; raises
    ValueError on anything else or a broken file (signature, chunk CRCs, data size)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG (signature)")
    at, idat, ihdr, end = 8, [], None, False
    while at + 12 <= len(data):
        n, = struct.unpack(">I", data[at:at + 4])
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + n]
        if at + 12 + n > len(data):
            raise ValueError(f"{kind!r} chunk runs past the end")
        crc, = struct.unpack(">I", data[at + 8 + n:at + 12 + n])
        if zlib.crc32(kind + body) != crc:
            raise ValueError(f"{kind!r} chunk CRC mismatch")
        if ihdr is None and kind != b"IHDR":
            raise ValueError("the first chunk is not IHDR")
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            end = True
            break
        at += 12 + n
    if not end:
        raise ValueError("no IEND chunk")
    w, h, depth, colour, _, _, interlace = ihdr
    if depth != 8 or interlace != 0 or colour not in (0, 2, 6):
        raise ValueError(f"unsupported PNG: depth {depth}, colour type {colour}, interlace {interlace}")
    bpp = {0: 1, 2: 3, 6: 4}[colour]
    stride = w * bpp
    raw = zlib.decompress(b"".join(idat))
    if len(raw) != h * (stride + 1):
        raise ValueError(f"{len(raw)} bytes of image data, expected {h * (stride + 1)}")
    out = np.zeros((h, stride), dtype=np.uint8)
    prior = np.zeros(stride, dtype=np.int64)
    for y in range(h):
        kind = raw[y * (stride + 1)]
        line = np.frombuffer(raw, dtype=np.uint8, count=stride, offset=y * (stride + 1) + 1).astype(np.int64)
        if kind == 0:
            cur = line
        elif kind == 1:  # Sub: a running sum per channel
            cur = np.cumsum(line.reshape(w, bpp), axis=0).reshape(-1) & 255
        elif kind == 2:  # Up
            cur = (line + prior) & 255
        elif kind in (3, 4):  # Average, Paeth: sequential along the row
            row, up, filt = bytearray(stride), prior.tolist(), line.tolist()
            for i in range(stride):
                a = row[i - bpp] if i >= bpp else 0
                b = up[i]
                if kind == 3:
                    row[i] = (filt[i] + ((a + b) >> 1)) & 255
                    continue
                c = up[i - bpp] if i >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (filt[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
            cur = np.frombuffer(bytes(row), dtype=np.uint8).astype(np.int64)
        else:
            raise ValueError(f"row {y}: unknown filter type {kind}")
        out[y] = cur
        prior = cur
    return out.reshape(h, w, bpp)


# --------------------------------------------------------------------------------------------
# what a page refers to
# --------------------------------------------------------------------------------------------

URL_ATTRIBUTES = {"src", "href", "xlink:href", "srcset", "poster", "data", "action", "formaction",
                  "background", "cite", "longdesc", "manifest", "ping", "lowsrc", "dynsrc"}
FORBIDDEN_TAGS = {"script", "iframe", "frame", "object", "embed", "link", "base", "applet", "audio",
                  "video", "source", "track", "portal"}
CSS_URL = re.compile(r"url\(\s*(['\"]?)(.*?)\1\s*\)|@import\s+(['\"])(.*?)\3", re.I | re.S)


class References(html.parser.HTMLParser):
    """Every URL an HTML document names (attributes, style attributes and elements), and the
    tags a self-contained page must not have."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.urls, self.forbidden, self.imgs, self.svgs, self.links = [], [], [], 0, []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        if tag in FORBIDDEN_TAGS:
            self.forbidden.append(tag)
        if tag == "svg":
            self.svgs += 1
        if tag == "style":
            self._in_style = True
        for name, value in attrs:
            if value is None:
                continue
            if name.startswith("on"):
                self.forbidden.append(f"{tag} {name}=")
            if name in URL_ATTRIBUTES:
                for v in (value.split(",") if name == "srcset" else [value]):
                    self.urls.append((tag, name, v.strip().split(" ")[0]))
            if name == "style":
                self.css(tag, value)
        if tag == "img":
            self.imgs.append(dict(attrs))
        if tag == "a":
            self.links.append(dict(attrs).get("href"))

    def handle_endtag(self, tag):
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.css("style", data)

    def css(self, tag, text):
        for m in CSS_URL.finditer(text):
            self.urls.append((tag, "css", m.group(2) if m.group(2) is not None else m.group(4)))


def references(text):
    r = References()
    r.feed(text)
    r.close()
    return r


def reference_errors(text, page_dir, what):
    """What is wrong with the URLs of one document: anything not data: nor a relative .html /
    .png that exists beside the page."""
    r = references(text)
    errs = [f"{what}: has <{t}>" for t in r.forbidden]
    for tag, attr, url in r.urls:
        if url.startswith("data:"):
            continue
        parts = urllib.parse.urlsplit(url)
        if parts.scheme or parts.netloc or url.startswith("/") or url.startswith("\\"):
            errs.append(f"{what}: <{tag} {attr}> names {url!r}: not relative")
            continue
        path = urllib.parse.unquote(parts.path)
        if not (path.endswith(".html") or path.endswith(".png")):
            errs.append(f"{what}: <{tag} {attr}> names {url!r}: not an .html or .png file")
        elif not os.path.isfile(os.path.join(page_dir, path)):
            errs.append(f"{what}: <{tag} {attr}> names {url!r}, which does not exist")
    return errs


# --------------------------------------------------------------------------------------------
# Chromium
# --------------------------------------------------------------------------------------------


class Opened:
    """One page opened in headless Chromium: its DOM, console lines, page-initiated network
    requests (from the NetLog) and screenshot."""

    def __init__(self, page, work, window=WINDOW):
        os.makedirs(work, exist_ok=True)
        self.screenshot = os.path.join(work, "screenshot.png")
        netlog = os.path.join(work, "netlog.json")
        argv = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                "--enable-logging=stderr", "--v=0",
                f"--user-data-dir={os.path.join(work, 'profile')}",
                # Everything over the network goes to a proxy that refuses it, and is logged.
                "--proxy-server=127.0.0.1:9", f"--log-net-log={netlog}",
                # Chromium's own background traffic (updates, sync) off, so the log is the page's.
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--no-first-run", "--disable-default-apps", "--disable-extensions",
                f"--window-size={window[0]},{window[1]}", f"--screenshot={self.screenshot}",
                "--dump-dom", "file://" + urllib.parse.quote(os.path.abspath(page))]
        p = subprocess.run(argv, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT)
        self.returncode, self.dom, self.stderr = p.returncode, p.stdout, p.stderr
        self.console = [line for line in p.stderr.splitlines() if ":CONSOLE" in line]
        self.requests = page_requests(netlog)


def page_requests(netlog):
    """URLs of the requests a page made (those whose network isolation key is the page's file://
    site; Chromium's own requests have none), from a NetLog file."""
    try:
        with open(netlog) as f:
            text = f.read()
    except OSError as e:
        return [f"(no NetLog: {e})"]
    try:
        log = json.loads(text)
    except json.JSONDecodeError:  # cut short at exit: close it
        log = json.loads(text.rstrip().rstrip(",") + "]}")
    types = {v: k for k, v in log["constants"]["logEventTypes"].items()}
    urls = []
    for e in log.get("events", []):
        p = e.get("params") or {}
        if types.get(e["type"]) == "URL_REQUEST_START_JOB" and "file://" in str(p.get("network_isolation_key", "")):
            urls.append(p.get("url"))
    return urls


def open_errors(page, work, window=WINDOW):
    """(errors, opened, screenshot) of one page: self-contained in its text and in the DOM
    Chromium builds, no console message, no request, a screenshot of the window's size that is
    not blank."""
    with open(page, encoding="utf-8") as f:
        text = f.read()
    o = Opened(page, work, window)
    if o.returncode != 0:
        return [f"chromium exit {o.returncode}: {o.stderr[-2000:]}"], o, None
    where, name = os.path.dirname(page), os.path.basename(page)
    errs = reference_errors(text, where, name) + reference_errors(o.dom, where, name + " (DOM)")
    if not o.dom.strip():
        errs.append("chromium dumped an empty DOM")
    errs += [f"console: {c}" for c in o.console]
    errs += [f"network request: {u}" for u in o.requests]
    with open(o.screenshot, "rb") as f:
        shot = decode_png(f.read())
    if shot.shape[:2] != (window[1], window[0]):
        errs.append(f"screenshot is {shot.shape[1]} x {shot.shape[0]}, expected {window[0]} x {window[1]}")
    # Ink: pixels that are not (nearly) white; the index, a short table, has ~0.7%; a page that
    # rendered nothing has none.
    ink = float((shot[..., :3].min(axis=-1) < 235).mean())
    if ink < 0.002:
        errs.append(f"screenshot is blank: {ink:.3%} of its pixels are not white")
    return errs, o, shot
