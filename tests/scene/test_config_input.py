"""Hostile config text (issue 13 items 4, 5, 9): huge integers, line endings, control
characters, very long values. Expected messages are written from docs/config.md."""

import pytest

from refrender.errors import UserError
from refrender.scene.config import Config, load_config, parse_config


def refusal(text, filename="scene.cfg") -> str:
    with pytest.raises(UserError) as info:
        parse_config(text, filename)
    return str(info.value)


# ----------------------------------------------------------------- item 4: huge integers

@pytest.mark.parametrize("digits", [20, 4301, 5000, 100000])
def test_huge_integers_are_out_of_range_not_a_crash(digits):
    message = refusal("seed=" + "9" * digits + "\n")
    assert message.startswith("scene.cfg:1: seed: ") and "out of range" in message
    assert len(message) < 300


def test_leading_zeros_do_not_make_a_number_large():
    assert parse_config("winSize=" + "0" * 5000 + "64\n", "scene.cfg").winSize == 64


@pytest.mark.parametrize("value", [10 ** 5000, -(10 ** 5000)], ids=["plus", "minus"])
def test_huge_integers_in_the_api(value):
    for name in ("winSize", "stretch"):
        with pytest.raises(UserError) as info:
            Config(**{name: value})
        assert "5001-digit integer" in str(info.value) and len(str(info.value)) < 300
    with pytest.raises(UserError, match="5001-digit"):
        Config().replace(lightDir=(1.0, value, 0.0))


def test_long_float_text_is_cut_in_the_message():
    message = refusal("stretch=1" + "0" * 100000 + "\n")
    assert "too large" in message and "(100001 characters)" in message and len(message) < 300


# ----------------------------------------------------------------- item 5: line endings

@pytest.mark.parametrize("ending", ["\n", "\r\n", "\r"])
def test_every_line_ending_gives_every_setting(ending):
    text = ending.join(["winSize=64", "# a comment", "rocksNum=3", "pointsNum=9  # trailing", ""])
    cfg = parse_config(text, "scene.cfg")
    assert (cfg.winSize, cfg.rocksNum, cfg.pointsNum) == (64, 3, 9)


def test_mixed_line_endings_and_the_line_numbers_they_give():
    text = "winSize=64\r# c\r\nrocksNum=3\npointsNum=x\r"
    assert refusal(text).startswith("scene.cfg:4: pointsNum: ")


def test_cr_only_file_with_a_bad_value_after_a_comment_is_refused():
    # the case: read as one line, everything after the first '\r#' was a comment
    assert refusal("winSize=64\r#c\rrocksNum=-3\r").startswith("scene.cfg:3: rocksNum: ")


def test_line_numbers_of_bytes_that_are_not_utf8_count_cr_too():
    assert refusal(b"winSize=64\r\rpointsNum=\xff\r").startswith("scene.cfg:3: byte 0xff")


@pytest.mark.parametrize("char", ["\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\u2029", "\x00", "\x1b", "\x7f"])
def test_control_characters_are_refused_even_in_comments(char):
    message = refusal(f"winSize=64\n# note{char}rocksNum=3\n")
    assert message.startswith("scene.cfg:2: character U+") and f"{ord(char):04X}" in message
    assert char not in message


def test_tab_and_non_ascii_letters_are_text():
    assert parse_config("\twinSize=64\t# café\n", "scene.cfg").winSize == 64


# ----------------------------------------------------------------- item 9: messages

def test_escape_sequences_never_reach_the_message():
    message = refusal("wi\x1b[2JnSize=64\n")
    assert "\x1b" not in message
    message = refusal("winSize = 64\u202e\n")  # a bidi override: not printable either
    assert "\u202e" not in message and message.isprintable()


def test_values_are_quoted_escaped_and_cut():
    from refrender.errors import escaped, one_line, shown

    message = refusal("winSize=" + "x" * 100000 + "\n")
    assert "(100000 characters)" in message and len(message) < 300
    assert shown("a\x1bb") == "'a\\x1bb'"
    assert escaped("tab\there é") == "tab\\there é"
    assert one_line("two\nlines") == "two\\nlines"


def test_file_names_are_escaped(tmp_path):
    name = tmp_path / "bad\x1bname.cfg"
    name.write_text("winSize=x\n")
    with pytest.raises(UserError) as info:
        load_config(name)
    assert "\x1b" not in str(info.value) and "bad\\x1bname.cfg:1: winSize" in str(info.value)


def test_unknown_keyword_that_is_very_long():
    message = refusal("w" * 100000 + "=1\n")
    assert "unknown keyword" in message and len(message) < 300


def test_an_endless_file_is_refused_not_read_to_the_end():
    with pytest.raises(UserError, match="more than 1,048,576 bytes"):
        load_config("/dev/zero")
