"""Every Python example of the README's "Python" section runs as written (from a folder
where examples/ is the repo's), so the documentation cannot drift from the module."""
import os
import re

import pytest

from conftest import SOURCE


def readme_examples():
    text = (SOURCE / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_the_readme_has_python_examples():
    assert len(readme_examples()) >= 3


@pytest.mark.parametrize("index", range(len(readme_examples())))
def test_readme_example_runs(index, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(SOURCE / "examples")
    monkeypatch.chdir(tmp_path)
    code = readme_examples()[index]
    exec(compile(code, f"README.md Python example {index + 1}", "exec"), {"__name__": "__readme__"})
    written = re.findall(r'"(\w+\.(?:bvh|glb|gltf|npz|csv|exr))"', code)  # outputs: plain names, inputs are under examples/
    for name in written:
        assert os.path.getsize(name) > 0, name
