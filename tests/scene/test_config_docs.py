"""The shipped default config and docs/config.md agree with the keyword table.

Run this file as a script to regenerate both (with refrender installed, or PYTHONPATH=.):
python tests/scene/test_config_docs.py
"""

import re
from pathlib import Path

from refrender.scene.config import BY_NAME, DEFAULT_PATH, Config, format_config, keywords_markdown
from refrender.scene.config.keywords import KEYWORDS
from refrender.scene.config.limits import costs_markdown

DOCS = Path(__file__).resolve().parents[2] / "docs" / "config.md"
BEGIN = "<!-- BEGIN keyword tables: generated, regenerate with python tests/scene/test_config_docs.py -->\n"
END = "<!-- END keyword tables -->\n"
COSTS_BEGIN = "<!-- BEGIN cost table: generated, regenerate with python tests/scene/test_config_docs.py -->\n"
COSTS_END = "<!-- END cost table -->\n"
REGENERATE = "out of date: run python tests/scene/test_config_docs.py"

# docs/original.md section 2's keywords, spelled as there (with the sample file's alias).
ORIGINAL = ("winSize textureWHD pointsNum stretch raysNum bGenNum bDepth rocksNum rpOctaves rpPersist "
            "rpFreq rpAmpl rpHeighConst rDepth sClustersNum swNum swObj sWidth sHeight swDepth swFogPos "
            "spOctaves spPersist spFreq spAmpl spHeighConst sDepth srFog wLvlHeight").split()


def _replaced(text: str, begin: str, end: str, block: str) -> str:
    head, rest = text.split(begin)
    _, tail = rest.split(end)
    return head + begin + block + end + tail


def docs_with_current_tables(text: str) -> str:
    """docs/config.md with its keyword tables and its cost table (refrender.scene.config.limits) regenerated."""
    costs = costs_markdown(Config(), Config(bubblesPerGen=10000, raysNum=100000))
    return _replaced(_replaced(text, BEGIN, END, keywords_markdown()), COSTS_BEGIN, COSTS_END, costs)


def test_shipped_default_is_the_table_formatted():
    assert DEFAULT_PATH.read_text(encoding="utf-8") == format_config(Config()), REGENERATE


def test_docs_tables_are_up_to_date():
    text = DOCS.read_text(encoding="utf-8")
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    assert text.count(COSTS_BEGIN) == 1 and text.count(COSTS_END) == 1
    assert text == docs_with_current_tables(text), REGENERATE


def test_table_has_the_original_keywords_first_with_their_spellings():
    originals = [kw.name for kw in KEYWORDS if not kw.own]
    assert originals == ORIGINAL
    assert [kw.own for kw in KEYWORDS] == sorted(kw.own for kw in KEYWORDS)  # own ones after
    assert BY_NAME["sHeigh"].name == "sHeight"


def test_table_is_consistent():
    names = [n for kw in KEYWORDS for n in (kw.name, *kw.aliases)]
    assert len(names) == len(set(names)), "a name or alias is used twice"
    for kw in KEYWORDS:
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9]*", kw.name), kw.name
        assert kw.type in ("uint", "float", "vec3"), kw.name
        assert kw.doc, kw.name
        assert not kw.lo_open or kw.lo is not None, kw.name
        assert not kw.direction or kw.type == "vec3", kw.name
        assert kw.lo is None or kw.hi is None or kw.lo <= kw.hi, kw.name
        if kw.type == "uint":
            assert kw.lo is not None and kw.lo >= 0, kw.name
    reserved = {"source", "replace", "digest", "items"}  # Config's own attributes
    assert not reserved & set(names)
    Config()  # every default passes its own limits


if __name__ == "__main__":
    DEFAULT_PATH.write_text(format_config(Config()), encoding="utf-8")
    DOCS.write_text(docs_with_current_tables(DOCS.read_text(encoding="utf-8")), encoding="utf-8")
    print(f"wrote {DEFAULT_PATH} and {DOCS}")
