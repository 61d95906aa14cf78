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


def test_the_readme_cpp_example_is_the_one_the_sdk_test_builds():
    text = (SOURCE / "README.md").read_text()
    section = text.split("\n## C++ library\n", 1)[1].split("\n## ", 1)[0]
    code = re.findall(r"```cpp\n(.*?)```", section, flags=re.S)
    assert len(code) == 1
    assert code[0] in (SOURCE / "examples" / "library" / "filter_to_glb.cpp").read_text()
