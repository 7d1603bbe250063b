#!/usr/bin/env python3
"""Check one mountopt report page in headless Chromium (issue 16, item 1).

    python3 scripts/report/check_page.py PAGE.html KIND [KIND...] [--chromium BIN] [--keep DIR]
    python3 scripts/report/check_page.py --self-test [--chromium BIN]

KIND is the command whose output the page shows (analyze, optimize, robust, vehicle);
each kind names the plots its page must have. Checks, each failing loudly:

1. the page text: no http(s) URL, no script, no src= / href= / url(), no @import; its
   <svg> count; every <svg>'s first child is a non-empty <title>;
2. Chromium (--headless --no-sandbox --disable-gpu --disable-background-networking)
   loads it (--dump-dom) with no console message at all (a blocked fetch under the
   page's CSP is a console message too) and, in its network log (--log-net-log), no
   request made by the page (requests whose network isolation key is the page's
   file:// site; the browser's own component requests are not the page's);
3. the DOM Chromium built has the same number of <svg> as the text, each with its
   <title>, and the titles that KIND requires;
4. a screenshot (PNG) is not blank (many colours, a spread of grey levels);
5. the page printed to PDF has the page count the page states
   (<meta name="mountopt-pages">, one A4 page per section).

--self-test runs the checks on pages made to fail (an external image, a console
message, an SVG without a title, a blank page) and fails unless each is caught.
Prints one line per check; exit 1 on any failure.
"""
import argparse
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

# The plots each command's page must have (title prefixes), shared with tests/html_report.rs.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "required_titles.json"), encoding="utf-8") as _f:
    REQUIRED = json.load(_f)


class Failure(Exception):
    pass


class SvgTitles(html.parser.HTMLParser):
    """The <svg> elements of a document and the text of each one's first-child <title>."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.svgs = []  # title text or None
        self.depth = 0  # inside an svg
        self.first_child = False
        self.in_title = False

    def handle_starttag(self, tag, attrs):
        if tag == "svg":
            self.svgs.append(None)
            self.depth += 1
            self.first_child = True
            return
        if self.depth:
            if self.first_child and tag == "title":
                self.in_title = True
                self.svgs[-1] = ""
            self.first_child = False

    def handle_endtag(self, tag):
        if tag == "svg" and self.depth:
            self.depth -= 1
        if tag == "title":
            self.in_title = False

    def handle_data(self, data):
        if self.in_title:
            self.svgs[-1] += data
        elif self.depth and self.first_child and data.strip():
            self.first_child = False


def titles_of(text):
    p = SvgTitles()
    p.feed(text)
    return p.svgs


def ok(msg):
    print(f"  ok   {msg}")


def check_text(text):
    bad = []
    for pat, what in [
        (r"https?://", "an http(s) URL"),
        (r"<script", "a script"),
        (r"\s(src|href)\s*=", "a src= or href= attribute"),
        (r"url\(", "a CSS url()"),
        (r"@import", "a CSS @import"),
    ]:
        m = re.search(pat, text, re.I)
        if m:
            bad.append(f"{what} at offset {m.start()}: {text[max(0, m.start() - 40):m.start() + 60]!r}")
    if bad:
        raise Failure("page text: " + "; ".join(bad))
    titles = titles_of(text)
    missing = [i for i, t in enumerate(titles) if not (t or "").strip()]
    if not titles:
        raise Failure("page text: no <svg> at all")
    if missing:
        raise Failure(f"page text: <svg> number(s) {missing} have no <title> as first child")
    ok(f"page text: no URL, script or external reference; {len(titles)} SVGs, each with a <title>")
    return titles


def chromium_run(chromium, args, page, profile):
    cmd = [
        chromium,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--no-first-run",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
    ] + args + ["file://" + os.path.abspath(page)]
    r = subprocess.run(cmd, capture_output=True, timeout=180)
    if r.returncode != 0:
        raise Failure(f"chromium {' '.join(args)} exited {r.returncode}: {r.stderr.decode(errors='replace')[-800:]}")
    return r


def page_requests(netlog_path):
    """URLs requested on behalf of a file:// page (the page's own fetches)."""
    with open(netlog_path) as f:
        text = f.read()
    # A net log cut short at exit lacks its closing brackets.
    try:
        d = json.loads(text)
    except json.JSONDecodeError:
        d = json.loads(text.rstrip().rstrip(",") + "]}")
    urls = set()
    for e in d.get("events", []):
        p = e.get("params", {})
        if "url" in p and "file://" in str(p.get("network_isolation_key", "")):
            if not p["url"].startswith(("file:", "data:")):
                urls.add(p["url"])
    return sorted(urls)


def check_browser(chromium, page, text_titles, kinds, work):
    netlog = os.path.join(work, "net.json")
    r = chromium_run(
        chromium,
        ["--enable-logging=stderr", "--v=0", f"--log-net-log={netlog}", "--dump-dom"],
        page,
        os.path.join(work, "profile-dom"),
    )
    reqs = page_requests(netlog)
    if reqs:
        raise Failure(f"the page made network requests: {reqs[:5]}")
    ok("network log: no request by the page")
    console = [l for l in r.stderr.decode(errors="replace").splitlines() if ":CONSOLE" in l]
    if console:
        raise Failure("console messages: " + " | ".join(console[:5]))
    ok("chromium loaded the page: no console message")
    dom = r.stdout.decode(errors="replace")
    dom_titles = titles_of(dom)
    if len(dom_titles) != len(text_titles):
        raise Failure(f"DOM has {len(dom_titles)} SVGs, the page text {len(text_titles)}")
    if any(not (t or "").strip() for t in dom_titles):
        raise Failure("an <svg> in the DOM has no <title>")
    missing = []
    for k in kinds:
        for req in REQUIRED[k]:
            if not any(t.startswith(req) for t in dom_titles):
                missing.append(req)
    if missing:
        raise Failure(f"plots missing (by title): {missing}; titles: {dom_titles}")
    ok(f"DOM: {len(dom_titles)} SVGs with titles, the required ones of {', '.join(kinds)} present")
    return dom_titles


def check_screenshot(chromium, page, work):
    from PIL import Image, ImageStat

    png = os.path.join(work, "shot.png")
    chromium_run(chromium, [f"--screenshot={png}", "--window-size=1200,2400"], page,
                 os.path.join(work, "profile-shot"))
    im = Image.open(png).convert("RGB")
    colours = len(im.getcolors(1 << 24) or [])
    grey = ImageStat.Stat(im.convert("L"))
    std = grey.stddev[0]
    if colours < 50 or std < 10:
        raise Failure(f"screenshot looks blank: {colours} colours, grey std {std:.1f}")
    ok(f"screenshot {im.size[0]}x{im.size[1]}: {colours} colours, grey std {std:.1f}")
    return png


def pdf_pages(path):
    with open(path, "rb") as f:
        data = f.read()
    return len(re.findall(rb"/Type\s*/Page(?![a-zA-Z])", data))


def check_pdf(chromium, page, text, work):
    m = re.search(r'<meta name="mountopt-pages" content="(\d+)">', text)
    if not m:
        raise Failure("the page states no mountopt-pages count")
    want = int(m.group(1))
    pdf = os.path.join(work, "page.pdf")
    chromium_run(chromium, [f"--print-to-pdf={pdf}", "--no-pdf-header-footer"], page,
                 os.path.join(work, "profile-pdf"))
    got = pdf_pages(pdf)
    if got != want:
        raise Failure(f"PDF has {got} pages, the page is laid out for {want}")
    ok(f"PDF: {got} pages as laid out")


def check(page, kinds, chromium, keep=None):
    print(f"check {page} ({', '.join(kinds)})")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    with tempfile.TemporaryDirectory() as work:
        titles = check_text(text)
        check_browser(chromium, page, titles, kinds, work)
        png = check_screenshot(chromium, page, work)
        check_pdf(chromium, page, text, work)
        if keep:
            os.makedirs(keep, exist_ok=True)
            base = os.path.basename(os.path.dirname(os.path.abspath(page))) or "page"
            shutil.copy(png, os.path.join(keep, base + ".png"))


BAD_PAGES = {
    "external image": '<!DOCTYPE html><html><head><meta http-equiv="Content-Security-Policy" '
    "content=\"default-src 'none'; style-src 'unsafe-inline'\"><title>x</title></head><body>"
    '<svg width="10" height="10"><title>t</title></svg><img src="https://example.com/a.png"></body></html>',
    "page request": "<!DOCTYPE html><html><head><title>x</title></head><body>"
    '<svg width="10" height="10"><title>t</title></svg><img src="http://127.0.0.1:9/a.png"></body></html>',
    "console message": "<!DOCTYPE html><html><head><title>x</title></head><body>"
    '<svg width="10" height="10"><title>t</title></svg><script>console.error("boom")</script></body></html>',
    "svg without title": "<!DOCTYPE html><html><head><title>x</title></head><body>"
    '<svg width="10" height="10"><rect width="5" height="5"/></svg></body></html>',
}


def self_test(chromium):
    failures = 0
    with tempfile.TemporaryDirectory() as work:
        for name, body in BAD_PAGES.items():
            page = os.path.join(work, name.replace(" ", "_") + ".html")
            with open(page, "w") as f:
                f.write(body)
            try:
                titles = titles_of(body)
                # The browser part alone must catch what it can see (skip the static text check).
                if name == "svg without title":
                    check_text(body)
                else:
                    check_browser(chromium, page, titles, [], work)
                print(f"self-test FAILED: '{name}' passed the checks")
                failures += 1
            except Failure as e:
                print(f"self-test ok: '{name}' caught ({str(e)[:100]})")
        blank = os.path.join(work, "blank.html")
        with open(blank, "w") as f:
            f.write("<!DOCTYPE html><html><head><title>x</title></head><body></body></html>")
        try:
            check_screenshot(chromium, blank, work)
            print("self-test FAILED: a blank page passed the screenshot check")
            failures += 1
        except Failure as e:
            print(f"self-test ok: blank page caught ({e})")
    return failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("page", nargs="?")
    ap.add_argument("kinds", nargs="*")
    ap.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser"))
    ap.add_argument("--keep", help="copy the screenshot into this directory")
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    if not a.chromium:
        print("check_page: chromium not found", file=sys.stderr)
        return 2
    if a.self_test:
        return 1 if self_test(a.chromium) else 0
    if not a.page or not a.kinds or any(k not in REQUIRED for k in a.kinds):
        ap.error(f"PAGE and KIND(s) from {sorted(REQUIRED)} required")
    try:
        check(a.page, a.kinds, a.chromium, a.keep)
    except Failure as e:
        print(f"  FAIL {e}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
