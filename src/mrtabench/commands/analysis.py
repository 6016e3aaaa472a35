"""Analysis commands: ``stats`` (every test as CSV) and ``report`` (self-contained HTML).

The analysis stack (pandas, SciPy, matplotlib) is imported only when one of these
commands runs, so that other commands start fast.
"""

from __future__ import annotations

from pathlib import Path

from .core import DeprecatedAlias


def _load(args):
    """Load the directories and analyse them (imports pandas/SciPy only when a command runs)."""
    from ..analysis.config import AnalysisConfig
    from ..analysis.load import load_campaigns
    from ..analysis.run import analyse
    config = AnalysisConfig(n_boot=args.n_boot, seed=args.boot_seed)
    data = load_campaigns(args.dirs)
    return data, analyse(data.trials, data.prealloc, config)


def cmd_stats(args) -> int:
    _, analysis = _load(args)
    table = analysis.stats_table()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.out, index=False)
    print(f"wrote {len(table)} tests to {args.out}")
    return 0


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
        from ..analysis.pdf import print_pdf
        pdf = print_pdf(out, out.with_suffix(".pdf"))
        print(f"pdf: {pdf.resolve()}")
    return 0


def _common(p) -> None:
    p.add_argument("dirs", nargs="+", type=Path, metavar="DIR", help="results directory (several are concatenated)")
    p.add_argument("--n-boot", type=int, default=10_000, help="bootstrap resamples per CI (default 10000)")
    p.add_argument("--boot-seed", "--seed", dest="boot_seed", type=int, default=20260630, action=DeprecatedAlias,
                   help="root seed of the bootstrap streams (--seed: deprecated spelling)")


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
