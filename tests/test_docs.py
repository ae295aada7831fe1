"""The documentation's Python examples run as written: every ```python block of the READMEs that starts with an
import (a complete example; the others are fragments of one) is executed in a fresh namespace."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ["README.md", "pz_envs/README.md", "pz_envs/FRANKA.md", "marl_consensus/README.md", "algos/README.md"]


def examples() -> list[tuple[str, int, str]]:
    found = []
    for doc in DOCS:
        blocks = re.findall(r"^```python\n(.*?)^```", (ROOT / doc).read_text(), flags=re.S | re.M)
        found += [(doc, k, code) for k, code in enumerate(blocks) if re.match(r"(import|from) ", code)]
    return found


def test_the_docs_have_complete_examples():
    assert len(examples()) >= 4  # the library and task examples of README.md, pz_envs/README.md, FRANKA.md


@pytest.mark.parametrize("doc, k, code", examples(), ids=[f"{d}#{k}" for d, k, _ in examples()])
def test_doc_example_runs(doc, k, code):
    exec(compile(code, f"{doc} (python block {k})", "exec"), {"__name__": "doc_example"})
