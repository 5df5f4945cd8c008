"""Where a TOML text nests too deeply, found by scanning the text (the parser itself may recurse out)."""

from __future__ import annotations

import tomllib

from synbench.config.toml_depth import Nesting, too_deep


def test_the_line_and_key_path_where_an_inline_chain_starts():
    chain = "{a = " * 50 + "1" + "}" * 50
    text = "seeds = 1\n[[agents]]\nname = 'a'\n[[agents]]\nname = 'b'\nparams = " + chain
    assert too_deep(text, 32) == Nesting(line=6, path="agents[1].params", depth=33)


def test_headers_count_their_levels_and_arrays_their_indices():
    text = "[a.b]\nc = {d = [1, {e = [[[2]]]}]}\n"
    tomllib.loads(text)  # valid TOML
    assert too_deep(text, 4) == Nesting(line=2, path="a.b.c", depth=5)
    assert too_deep(text, 8) is None  # a.b, c, d, the table in d, e and its three arrays: 8 levels


def test_brackets_inside_strings_and_comments_do_not_nest():
    text = "s = \"{{{{ [[[[\"\nt = '}}]]'\nu = '''\n{{{{\n''' # [[[[\nv = [[1]]\n"
    tomllib.loads(text)
    assert too_deep(text, 2) is None
    assert too_deep(text, 1) == Nesting(line=6, path="v", depth=2)


def test_dotted_and_quoted_keys_make_one_path():
    text = '[suite]\n"odd key".inner = {x = [[1]]}\n'
    assert too_deep(text, 3) == Nesting(line=2, path="suite.odd key.inner", depth=4)
