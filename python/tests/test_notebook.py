"""python/examples/fig9.ipynb runs top to bottom (nbclient), so the example cannot rot."""

from pathlib import Path

import nbclient
import nbformat

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "fig9.ipynb"


def test_the_figure_9_notebook_executes_and_draws_its_figures():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOK.parent)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2  # Figure 9's panels and the sweep's scatter
    text = "".join(o.get("text", "") for o in outputs)
    assert "3201 rows" in text
