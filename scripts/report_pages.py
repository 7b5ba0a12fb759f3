"""Regenerate the page images of docs/report.md: the PDF reports of two shipped cases rendered by
``designcalc report`` and converted page by page with poppler's ``pdftoppm`` (installed by
scripts/install-system-deps.sh) at a low resolution.

    python scripts/report_pages.py            # writes docs/images/report-<case>-page-<n>.png

The images are looked at, not compared: a change of the report's layout changes them, and the
diff of the PNGs is reviewed with the change.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "images"
#: shipped case -> how many of its pages to keep (None: all)
CASES = {"krak2016-single": None, "datasheet-rig": 2}
#: resolution [dpi]: an A4 page of about 250 × 350 pixels, enough to see the layout
RESOLUTION = 30


def main() -> int:
    if shutil.which("pdftoppm") is None:
        print("report_pages: pdftoppm not found (poppler-utils; scripts/install-system-deps.sh)", file=sys.stderr)
        return 2
    from designcalc.cli import main as designcalc

    OUT.mkdir(parents=True, exist_ok=True)
    for old in OUT.glob("report-*-page-*.png"):
        old.unlink()
    env_date = os.environ.setdefault("SOURCE_DATE_EPOCH", "1798070400")  # a fixed date on the pages
    for case, keep in CASES.items():
        with tempfile.TemporaryDirectory() as tmp:
            code = designcalc(["report", str(ROOT / "cases" / f"{case}.toml"), "--out", tmp])
            if code != 0:
                print(f"report_pages: designcalc report {case} exited {code}", file=sys.stderr)
                return code
            last = ["-l", str(keep)] if keep else []
            subprocess.run(["pdftoppm", "-r", str(RESOLUTION), "-png", *last, str(Path(tmp) / "report.pdf"),
                            str(Path(tmp) / "page")], check=True)
            for k, png in enumerate(sorted(Path(tmp).glob("page-*.png")), start=1):
                shutil.copyfile(png, OUT / f"report-{case}-page-{k}.png")
    print(f"report_pages: {len(list(OUT.glob('report-*-page-*.png')))} pages in {OUT} (SOURCE_DATE_EPOCH={env_date})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
