"""examples/first_gait.ipynb runs as it stands: its code cells are executed
in order in one namespace (as a kernel would, without needing Jupyter), each
cell's last expression shown through its rich HTML repr, and the numbers
the notebook talks about are checked."""
import ast
import json
from pathlib import Path

import numpy as np

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "first_gait.ipynb"


def run_notebook(path: Path) -> tuple[dict, list]:
    """Execute the code cells of ``path``; returns the namespace and, per
    code cell, the HTML (or repr) of its last expression, or None."""
    nb = json.loads(path.read_text())
    assert nb["nbformat"] == 4
    namespace: dict = {"__name__": "__main__"}
    shown = []
    for i, cell in enumerate(c for c in nb["cells"] if c["cell_type"] == "code"):
        tree = ast.parse("".join(cell["source"]), filename=f"{path.name}[{i}]")
        last = tree.body.pop() if tree.body and isinstance(tree.body[-1], ast.Expr) else None
        exec(compile(tree, f"{path.name}[{i}]", "exec"), namespace)
        if last is None:
            shown.append(None)
            continue
        value = eval(compile(ast.Expression(last.value), f"{path.name}[{i}]", "eval"), namespace)
        shown.append(value._repr_html_() if hasattr(value, "_repr_html_") else repr(value))
    return namespace, shown


def test_first_gait_notebook_runs_and_finds_a_stable_gait():
    ns, shown = run_notebook(NOTEBOOK)
    fp, st, st_var = ns["fp"], ns["st"], ns["st_var"]
    assert fp.converged and abs(fp.z[0] - 0.9402671443) < 1e-8
    assert st.verdict == "stable" and abs(st.eigenvalues[0] - st_var.eigenvalues[0]) < 1e-5
    # on the gait the apex heights stay put; off it the deviation shrinks by lambda per stride
    assert np.ptp(ns["on_gait"]) < 1e-8
    assert np.all(np.abs(ns["ratios"]) < 1) and abs(ns["ratios"][-1] - st.eigenvalues[0].real) < 0.05
    branch = ns["branch"]
    assert branch.points and min(branch.params) < 67.0 < 69.0 < max(branch.params)
    pd = branch.special("period-doubling")
    assert len(pd) == 1 and abs(pd[0].param - 68.854) < 1e-3        # as the notebook says
    htmls = [h for h in shown if h is not None]
    assert any('class="lm-player"' in h for h in htmls)          # the animation
    assert any(f"{fp.z[0]:.12g}" in h for h in htmls)             # the fixed point's table
    assert any(">stable<" in h and "<svg" in h for h in htmls)    # the stability table and figure
