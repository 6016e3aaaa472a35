"""Print a report page to PDF with headless Chromium (the only place that drives a browser)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome binary, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def print_pdf(html_path: Path, pdf_path: Path, timeout_s: float = 120.0) -> Path:
    """Print the report to PDF with headless Chromium, folded tables unfolded (ValueError without Chromium)."""
    import tempfile
    browser = find_chromium()
    if browser is None:
        raise ValueError("--pdf needs Chromium (apt-get install chromium)")
    with tempfile.TemporaryDirectory() as profile:
        printable = html_path.with_name(f".{html_path.stem}.print.html")  # beside it: relative links resolve
        printable.write_text(html_path.read_text(encoding="utf-8").replace("<details>", "<details open>"),
                             encoding="utf-8")
        try:
            subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                            f"--user-data-dir={profile}", "--no-pdf-header-footer", f"--print-to-pdf={pdf_path}",
                            printable.resolve().as_uri()], check=True, capture_output=True, timeout=timeout_s)
        finally:
            printable.unlink(missing_ok=True)
    return pdf_path
