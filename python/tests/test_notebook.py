"""python/examples/notebook_tour.ipynb runs top to bottom in a fresh kernel
(nbclient), and its outputs are the figures: the model, the solution and
the learned table each show an SVG."""

import nbclient
import nbformat

from conftest import ROOT

NOTEBOOK = ROOT / "python" / "examples" / "notebook_tour.ipynb"


def test_the_example_notebook_runs_and_shows_its_figures(tmp_path):
    nb = nbformat.read(str(NOTEBOOK), as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    htmls = [
        "".join(o["data"].get("text/html", "") for o in c.outputs if o.get("output_type") == "execute_result")
        for c in code
    ]
    # the model, the solve result and the learned table each draw the grid (and the curve)
    for i in range(3):
        assert "<svg" in htmls[i] and "</svg>" in htmls[i], "cell %d shows no figure" % i
        assert "<table>" in htmls[i], "cell %d shows no summary" % i
    assert htmls[2].count("<svg") == 2, "the learned table shows its learning curve and its policy"
    assert not any(o.get("output_type") == "error" for c in code for o in c.outputs)
