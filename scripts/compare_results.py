"""Whether two evaluation results directories hold the same records, every row and column: the check that a
refactor changed nothing a seeded evaluation measures (issue 17 compared a 2,000-episode evaluation this way).

Usage: ``python scripts/compare_results.py A B`` (exit status 0 when identical, 1 otherwise).
"""

import pathlib
import sys

import pandas as pd

FILES = ("episodes.parquet", "steps.parquet", "summary.csv", "repeats.csv", "robustness.csv")


def read(path: pathlib.Path) -> pd.DataFrame:
    return pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)


def main() -> int:
    a, b = (pathlib.Path(arg) for arg in sys.argv[1:3])
    same_everywhere = True
    for name in FILES:
        x, y = read(a / name), read(b / name)
        same = x.shape == y.shape and list(x.columns) == list(y.columns) and x.equals(y)
        if same:
            verdict = "identical"
        elif x.shape == y.shape and list(x.columns) == list(y.columns):
            verdict = f"DIFFERENT in {[c for c in x.columns if not x[c].equals(y[c])]}"
        else:
            verdict = f"DIFFERENT shape or columns: {x.shape} vs {y.shape}"
        print(f"{name}: {x.shape} {verdict}")
        same_everywhere &= same
    return 0 if same_everywhere else 1


if __name__ == "__main__":
    sys.exit(main())
