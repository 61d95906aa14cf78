"""Every Python example of the README and of docs/python.md runs as written (from a folder
where examples/ is the repo's), and the C++ example of docs/cpp.md is the program the SDK
test builds, so the documentation cannot drift from the code."""
import os
import re

import pytest

from conftest import SOURCE


def python_examples():
    readme = (SOURCE / "README.md").read_text()
    section = readme.split("\n## Python and C++\n", 1)[1].split("\n## ", 1)[0]
    found = [("README.md", code) for code in re.findall(r"```python\n(.*?)```", section, flags=re.S)]
    docs = (SOURCE / "docs" / "python.md").read_text()
    return found + [("docs/python.md", code) for code in re.findall(r"```python\n(.*?)```", docs, flags=re.S)]


def test_the_docs_have_python_examples():
    sources = [source for source, _ in python_examples()]
    assert sources.count("README.md") >= 1
    assert sources.count("docs/python.md") >= 3


@pytest.mark.parametrize("index", range(len(python_examples())))
def test_python_example_runs(index, tmp_path, monkeypatch):
    (tmp_path / "examples").symlink_to(SOURCE / "examples")
    monkeypatch.chdir(tmp_path)
    source, code = python_examples()[index]
    exec(compile(code, f"{source} Python example {index + 1}", "exec"), {"__name__": "__readme__"})
    written = re.findall(r'"(\w+\.(?:bvh|glb|gltf|npz|csv|exr))"', code)  # outputs: plain names, inputs are under examples/
    for name in written:
        assert os.path.getsize(name) > 0, name


def test_the_cpp_example_is_the_one_the_sdk_test_builds():
    code = re.findall(r"```cpp\n(.*?)```", (SOURCE / "docs" / "cpp.md").read_text(), flags=re.S)
    assert len(code) == 1
    assert code[0] in (SOURCE / "examples" / "library" / "filter_to_glb.cpp").read_text()
