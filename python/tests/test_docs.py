"""The docstrings' examples, and the README's Python script, are true."""

import doctest
import re
import subprocess
import sys

import carrot
import carrot.experiments
from conftest import ROOT


def test_the_docstring_examples_hold():
    result = doctest.testmod(carrot, extraglobs={"carrot": carrot}, verbose=False)
    assert result.attempted >= 8 and result.failed == 0


def test_the_readme_python_script_learns_solves_and_prints_both_grades():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Python"):readme.index("## Environment programs")]
    script = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(script.strip().splitlines()) <= 10
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True).stdout
    lines = out.strip().splitlines()
    assert [l.split(":")[0] for l in lines] == ["learned", "solved"]
    assert all("of the optimum" in l for l in lines)


def test_every_public_function_has_a_docstring():
    for name in carrot.__all__:
        obj = getattr(carrot, name)
        if callable(obj) and not isinstance(obj, type):
            assert (obj.__doc__ or "").strip(), name
    for obj in (carrot.Mdp.from_arrays, carrot.Mdp.from_gymnasium, carrot.Mdp.save, carrot.Mdp.transitions,
                carrot.experiments.run):
        assert len(obj.__doc__ or "") > 200, obj
