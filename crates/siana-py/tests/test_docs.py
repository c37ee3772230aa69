"""docs/python.md's example is real: each ```python block after a
`<!-- python-example -->` marker runs and prints the ```text block after it."""

import contextlib
import io
import re

from conftest import ROOT


def examples():
    text = (ROOT / "docs" / "python.md").read_text()
    pattern = r"<!-- python-example -->\s*```python\n(.*?)```.*?```text\n(.*?)```"
    return re.findall(pattern, text, flags=re.S)


def test_python_md_examples_print_what_the_doc_says():
    found = examples()
    assert found, "docs/python.md has no <!-- python-example --> block"
    for code, expected in found:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, "docs/python.md", "exec"), {})
        assert out.getvalue() == expected


def test_docstring_examples_run():
    """The `>>>` examples in the package's docstrings give what they show."""
    import doctest

    import siana

    failures, tried = doctest.testmod(siana, extraglobs={"siana": siana}, optionflags=doctest.ELLIPSIS)
    assert tried >= 8 and failures == 0
