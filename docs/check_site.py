"""Open the built documentation in headless Chromium and check that it renders.

For the front page, one user-guide page and one gallery page: serve the built site on
localhost, load each page in Chromium (Debian's ``chromium``), take a screenshot, and check

- the page was served and its screenshot is not blank (enough non-background pixels);
- every image the page references was requested by the browser and served (HTTP 200), so the
  figures render (a missing figure is a 404 in the server's log);
- every internal link of the page resolves to a file of the built site.

Usage: ``python docs/check_site.py [BUILD_DIR] [--out SCREENSHOT_DIR]``; exit 1 on a failure.
"""

from __future__ import annotations

import argparse
import functools
import http.server
import pathlib
import posixpath
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import urllib.parse

import numpy as np

PAGES = ("index.html", "guide/mpc.html", "auto_examples/cartpole_swingup.html")
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars")


class _Log(http.server.SimpleHTTPRequestHandler):
    served: list[tuple[str, int]] = []

    def log_request(self, code: int | str = "-", size: int | str = "-") -> None:
        path = urllib.parse.unquote(urllib.parse.urlsplit(self.path).path)
        self.served.append((path, int(code) if str(code).isdigit() else 0))

    def log_message(self, *args: object) -> None:
        pass


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    sys.exit("check_site: no Chromium found (apt-get install chromium)")


def _screenshot(browser: str, url: str, png: pathlib.Path) -> None:
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                        "--window-size=1280,1600", "--virtual-time-budget=5000",
                        f"--screenshot={png}", url], check=True, capture_output=True,
                       timeout=120)


def _ink(png: pathlib.Path) -> float:
    """Fraction of pixels that differ from the page background (the most common colour)."""
    import matplotlib.image as mpimg

    img = mpimg.imread(str(png))[..., :3]
    flat = (img.reshape(-1, 3) * 255).astype(int)
    keys = flat[:, 0] * 65536 + flat[:, 1] * 256 + flat[:, 2]
    background = np.bincount(keys).argmax()
    return float(np.mean(keys != background))


def check(build: pathlib.Path, out: pathlib.Path) -> list[str]:
    """Problems found on the checked pages (empty when all render)."""
    problems: list[str] = []
    handler = functools.partial(_Log, directory=str(build))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    browser = _chromium()
    out.mkdir(parents=True, exist_ok=True)
    try:
        for page in PAGES:
            html_file = build / page
            if not html_file.exists():
                problems.append(f"{page}: not built")
                continue
            html = html_file.read_text(errors="replace")
            _Log.served.clear()
            png = out / (page.replace("/", "_").replace(".html", ".png"))
            _screenshot(browser, base + page, png)
            served = dict(_Log.served)
            if served.get("/" + page) != 200:
                problems.append(f"{page}: not served ({served.get('/' + page)})")
            ink = _ink(png)
            if ink < 0.02:
                problems.append(f"{page}: screenshot nearly blank ({ink:.1%} ink)")
            images = [src for src in re.findall(r'<img[^>]+src="([^"]+)"', html)
                      if not src.startswith(("http:", "https:", "data:"))]
            if page.startswith(("auto_examples", "guide/mpc")) and not images:
                problems.append(f"{page}: no figure on the page")
            for src in images:
                path = posixpath.normpath("/" + posixpath.join(posixpath.dirname(page), src))
                if served.get(path) != 200:
                    problems.append(f"{page}: image {src} not served ({served.get(path)})")
            for href in re.findall(r'href="([^"#:]+\.html)(?:#[^"]*)?"', html):
                target = (html_file.parent / href).resolve()
                if not target.exists():
                    problems.append(f"{page}: broken internal link {href}")
            print(f"{page}: {ink:.1%} ink, {len(images)} images, screenshot {png}")
    finally:
        server.shutdown()
    return problems


def broken_links(build: pathlib.Path) -> list[str]:
    """Internal links of every page of the site whose target file does not exist."""
    problems = []
    for html_file in sorted(build.rglob("*.html")):
        html = html_file.read_text(errors="replace")
        for href in re.findall(r'(?:href|src)="([^"#:?]+)(?:[#?][^"]*)?"', html):
            if not (html_file.parent / href).resolve().exists():
                problems.append(f"{html_file.relative_to(build)}: broken link {href}")
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("build", nargs="?", default="docs/_build/html")
    parser.add_argument("--out", default="docs/_build/screenshots")
    args = parser.parse_args()
    build = pathlib.Path(args.build).resolve()
    problems = broken_links(build) + check(build, pathlib.Path(args.out))
    if problems:
        print("\n".join(problems))
        sys.exit(1)
    print("site renders: every checked page has its figures and internal links")


if __name__ == "__main__":
    main()
