"""Structure figures of the deniednav package, for a redesign's before/after table: files and lines per package,
the longest files and functions, the widest numba kernel (parameters), and ``# fmt: skip`` markers.

Usage: ``python scripts/house_stats.py [ROOT]`` (ROOT: a checkout of the repository, default the current one).
"""

import ast
import collections
import pathlib
import sys


def main() -> None:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".") / "deniednav"
    per: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
    files, funcs, kernels = [], [], []
    for f in sorted(root.rglob("*.py")):
        if "__pycache__" in f.parts:
            continue
        rel = f.relative_to(root)
        pkg = rel.parts[0] if len(rel.parts) > 1 else "(top)"
        text = f.read_text()
        n = text.count("\n")
        per[pkg][0] += 1
        per[pkg][1] += n
        files.append((n, str(rel)))
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert node.end_lineno is not None
                funcs.append((node.end_lineno - node.lineno + 1, f"{rel}:{node.name}"))
                decorators = [ast.unparse(d) for d in node.decorator_list]
                if any("njit" in d or d.startswith("kernel") for d in decorators):
                    a = node.args
                    kernels.append((len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs), f"{rel}:{node.name}"))
    print("| package | files | lines |\n|---|---:|---:|")
    for k in sorted(per):
        print(f"| {k} | {per[k][0]} | {per[k][1]} |")
    print(f"| **total** | {sum(v[0] for v in per.values())} | {sum(v[1] for v in per.values())} |")
    files.sort(reverse=True)
    funcs.sort(reverse=True)
    kernels.sort(reverse=True)
    print("longest files:", files[:3])
    print("files over 500 lines:", [f for f in files if f[0] > 500])
    print("longest functions:", funcs[:3])
    print("widest kernels:", kernels[:3])
    print("fmt: skip markers:", sum(p.read_text().count("# fmt: skip") for p in root.rglob("*.py")))


if __name__ == "__main__":
    main()
