"""Analysis commands: ``stats`` (every test as CSV) and ``report`` (self-contained HTML).

The analysis stack (pandas, SciPy, matplotlib) is imported only when one of these
commands runs, so that other commands start fast.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path



def _load(args):
    """Load the directories and analyse them (imports pandas/SciPy only when a command runs)."""
    from ..analysis.config import AnalysisConfig
    from ..analysis.load import load_campaigns
    from ..analysis.run import analyse
    config = AnalysisConfig(n_boot=args.n_boot, seed=args.seed)
    data = load_campaigns(args.dirs)
    return data, analyse(data.trials, data.prealloc, config)


def cmd_stats(args) -> int:
    _, analysis = _load(args)
    table = analysis.stats_table()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out, index=False)
    print(f"wrote {len(table)} tests to {args.out}")
    return 0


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


def cmd_report(args) -> int:
    from ..analysis.report import build_report
    data, analysis = _load(args)
    out = args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    page = build_report(analysis, out, data.manifests)
    print(f"report: {out.resolve()}")
    print(f"figures and tables: {page.files_dir.resolve()} ({len(page.figures)} figures, {page.n_tables} tables)")
    if page.missing:
        print(f"not shown ({len(page.missing)}): see the report's last section")
    if args.pdf:
        pdf = print_pdf(out, out.with_suffix(".pdf"))
        print(f"pdf: {pdf.resolve()}")
    return 0


def _common(p) -> None:
    p.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="results directory (several are concatenated)")
    p.add_argument("--n-boot", type=int, default=10_000, help="bootstrap resamples per CI (default 10000)")
    p.add_argument("--seed", type=int, default=20260630, help="root seed of the bootstrap streams")


def register(sub) -> None:
    p = sub.add_parser("stats", help="every SPEC 10 test of a results directory, one CSV row per test")
    _common(p)
    p.add_argument("--out", type=Path, required=True, help="CSV file to write")
    p.set_defaults(func=cmd_stats)

    p = sub.add_parser("report", help="self-contained HTML report (tables, figures) of a results directory")
    _common(p)
    p.add_argument("--out", type=Path, required=True, help="HTML file; figures/tables go to <stem>_files/")
    p.add_argument("--pdf", action="store_true", help="also print the report to PDF with headless Chromium")
    p.set_defaults(func=cmd_report)
