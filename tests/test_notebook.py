"""The tour notebook (``examples/tour.ipynb``) runs as it stands, headless, so it never
goes stale: a physics grasp of the mug with its picture, a recognition with its belief
plot, an object of the user's own from a mesh."""

from __future__ import annotations

from pathlib import Path

import pytest

TOUR = Path(__file__).resolve().parents[1] / "examples" / "tour.ipynb"


@pytest.mark.slow
def test_the_tour_runs_and_shows_what_it_says(tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")  # jupyter_core's path migration warning
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.read(TOUR, as_version=4)
    assert not any(c.get("outputs") for c in notebook.cells if c.cell_type == "code")  # kept clean
    NotebookClient(notebook, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    pictures = [o for o in outputs if "image/png" in o.get("data", {})]
    assert "status: ok, fingers on the mug: 3" in text
    assert "decision: 025_mug after" in text
    assert "my_box: ok, fingers on it: 3" in text
    assert len(pictures) == 2  # the grasp's picture and the belief plot
