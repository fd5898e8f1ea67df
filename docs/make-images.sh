#!/usr/bin/env bash
# Makes the pictures of docs/cleanup-mocap.md from the reports that tutorial writes, with headless
# Chromium (Debian's `chromium`):
#   report-top.png     the top of out/walk/report/walk_clean.html (summary, error chart)
#   contact-sheet.png  that page's contact sheet
#   foot-curves.png    the foot height and speed charts of out/walk/clean/walk_skating.html
#
#   bash docs/make-images.sh [WORKDIR [OUTDIR]]
#
# WORKDIR: a folder where the tutorial's commands ran (tests/docs/test_docs.py passes its own);
# without it, the tutorial runs now in a temporary folder (through tests/docs/test_docs.py --run,
# with build/src/skelpipe or $SKELPIPE_BIN). OUTDIR: where the PNGs go, docs/images by default.
# Run it after a change to the report or to the tutorial, and commit docs/images/.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(dirname "$here")
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
work=${1:-}
out=${2:-$here/images}
if [[ -z $work ]]; then
  work=$scratch/tutorial
  /usr/bin/python3 "$root/tests/docs/test_docs.py" --run "$here/cleanup-mocap.md" --workdir "$work"
fi
mkdir -p "$out"

# Pages that show one part of a report: its own style and its own SVG charts or contact sheet,
# sized to fit the picture (printed as "page width height", one per line).
/usr/bin/python3 - "$work/out/walk" "$scratch" > "$scratch/pages.txt" <<'EOF'
import os, re, struct, sys, base64
walk, scratch = sys.argv[1:]
def page(name, html):
    text = open(os.path.join(walk, html), encoding="utf-8").read()
    style = re.search(r"<style>.*?</style>", text, re.S).group(0)
    return name, text, style
def write(name, style, body, width, height):
    path = os.path.join(scratch, name + ".html")
    with open(path, "w", encoding="utf-8") as f:
        f.write(f'<!doctype html><html><head><meta charset="utf-8">{style}</head><body>{body}</body></html>')
    print(path, width, height)
PAD = 16  # the report's body padding
# The contact sheet at 600 px wide.
_, text, style = page("sheet", "report/walk_clean.html")
img = re.search(r'<img class="sheet"[^>]*src="data:image/png;base64,([^"]+)"[^>]*>', text)
w, h = struct.unpack(">II", base64.b64decode(img.group(1))[16:24])
width = 600
write("contact-sheet", style + "<style>img.sheet{width:600px}</style>", img.group(0),
      width + 2 * PAD + 2, round(width * h / w) + 2 * PAD + 2)
# The charts the ik stage's curves make (the SVGs titled "ik") at 768 px wide.
_, text, style = page("feet", "clean/walk_skating.html")
charts = [s for s in re.findall(r'<svg[^>]*class="chart".*?</svg>', text, re.S) if "<title>ik: foot " in s]
if len(charts) != 2:
    sys.exit(f"expected two ik charts in clean/walk_skating.html, found {len(charts)}")
height = 0
for s in charts:
    _, _, vw, vh = map(float, re.search(r'viewBox="([^"]+)"', s).group(1).split())
    height += round(768 * vh / vw) + 14  # the chart's margins: 4 + 10 px
write("foot-curves", style, "".join(charts), 768 + 2 * PAD, height + 2 * PAD)
EOF
# Headless Chromium can take the screenshot before every tile of the page is painted (seen on a
# busy machine: a chart cut off half way), so a picture counts once two shots in a row agree.
chromium_shot() {  # page width height picture
  chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir="$scratch/profile" \
    --proxy-server=127.0.0.1:9 --disable-background-networking --disable-component-update \
    --disable-sync --no-first-run --disable-default-apps --disable-extensions \
    --window-size="$2,$3" --screenshot="$4" "file://$1" >"$scratch/chromium.log" 2>&1 ||
    { cat "$scratch/chromium.log" >&2; exit 1; }
}
shot() {  # page width height picture
  local try
  chromium_shot "$@"
  for try in 2 3 4 5 6; do
    mv "$4" "$scratch/previous.png"
    chromium_shot "$@"
    if cmp -s "$4" "$scratch/previous.png"; then
      echo "wrote $4 ($2 x $3, $try shots)"
      return
    fi
  done
  echo "error: $1: no two screenshots in a row agree" >&2
  exit 1
}
while read -r page width height; do
  shot "$page" "$width" "$height" "$out/$(basename "$page" .html).png"
done < "$scratch/pages.txt"
shot "$work/out/walk/report/walk_clean.html" 800 640 "$out/report-top.png"
