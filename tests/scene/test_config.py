"""The config parser (docs/original.md section 2, docs/config.md): values, defaults, aliases and every error.

Expected values are written by hand from docs/original.md section 2 and docs/config.md's table and docs/config.md's
rules, not taken from the parser.
"""

import dataclasses
import math

import numpy as np
import pytest

from refrender.errors import UserError
from refrender.scene.config import Config, format_config, load_config, parse_config

# docs/original.md section 2, the original's sample file (docs/original.md section 2), typed by hand.
SAMPLE = {
    "winSize": 800, "textureWHD": 32, "pointsNum": 70, "stretch": 0.1, "raysNum": 500,
    "bGenNum": 25, "bDepth": 20.0, "rocksNum": 30, "rpOctaves": 4, "rpPersist": 2.0,
    "rpFreq": 1.0, "rpAmpl": 0.7, "rpHeighConst": 10.0, "rDepth": 42.0, "sClustersNum": 20,
    "swNum": 18, "swObj": 12, "sWidth": 8.0, "sHeight": 120.0, "swDepth": 25.0,
    "swFogPos": 140.0, "spOctaves": 4, "spPersist": 2.9, "spFreq": 1.8, "spAmpl": 0.8,
    "spHeighConst": 1.5, "sDepth": 20.0, "srFog": 85.0, "wLvlHeight": 100.0,
}


def error_of(text, filename="scene.cfg") -> str:
    with pytest.raises(UserError) as info:
        parse_config(text, filename)
    return str(info.value)


# ----------------------------------------------------------------- values and defaults

def test_defaults_are_the_original_sample_values():
    cfg = Config()
    for name, value in SAMPLE.items():
        assert getattr(cfg, name) == value, name
        assert type(getattr(cfg, name)) is type(value), name
    assert cfg.seed == 1
    assert cfg.source is None


def test_empty_file_and_comments_only_give_the_defaults():
    assert parse_config("", "scene.cfg") == Config()
    assert parse_config("# nothing\n\n   # indented comment\n\t\n", "scene.cfg") == Config()


def test_values_have_their_types():
    cfg = parse_config("winSize=64\nstretch=.25\nbDepth=-3\nlightDir=1, 2,3e0\nseed=007\n", "scene.cfg")
    assert cfg.winSize == 64 and type(cfg.winSize) is int
    assert cfg.stretch == 0.25 and type(cfg.stretch) is float
    assert cfg.bDepth == -3.0 and type(cfg.bDepth) is float
    assert cfg.lightDir == (1.0, 2.0, 3.0) and all(type(v) is float for v in cfg.lightDir)
    assert cfg.seed == 7
    assert cfg.textureWHD == 32  # absent: default


def test_alias_means_its_keyword():
    cfg = parse_config("sHeigh=100\n", "scene.cfg")
    assert cfg.sHeight == 100.0
    assert not hasattr(cfg, "sHeigh")


def test_trailing_comments_crlf_bom_and_whitespace():
    text = "\ufeff  winSize=256  # px\r\n\tpointsNum=9\t#generators\r\n  # c\r\n"
    cfg = parse_config(text, "scene.cfg")
    assert (cfg.winSize, cfg.pointsNum) == (256, 9)
    assert parse_config(text.encode("utf-8"), "scene.cfg") == cfg
    assert parse_config(b"\xef\xbb\xbfwinSize=256\n", "scene.cfg").winSize == 256


@pytest.mark.parametrize("text", ["1", "-0.5", "+0.5", ".5", "2.", "1e-3", "+4E2", "0.1e+1"])
def test_float_spellings_accepted(text):
    assert parse_config(f"bDepth={text}", "s.cfg").bDepth == float(text)


@pytest.mark.parametrize("text", ["-3", "+3", "3.0", "0x10", "1e3", "1_000", "3 4", "٣", "80x"])
def test_uint_rejects(text):
    message = error_of(f"winSize={text}\n")
    assert message.startswith("scene.cfg:1: winSize: expected an unsigned integer")


@pytest.mark.parametrize("text", ["abc", "0x1p3", "1_0", "1,5", "1e", "--1", ". 5", "1.2.3"])
def test_float_rejects(text):
    message = error_of(f"\nbDepth={text}")
    assert message.startswith("scene.cfg:2: bDepth: expected a finite decimal number")


@pytest.mark.parametrize("text", ["nan", "NaN", "inf", "-inf", "+Infinity"])
def test_nan_and_infinity_rejected(text):
    message = error_of(f"# c\n\nstretch={text}\n")
    assert message.startswith("scene.cfg:3: stretch: expected a finite number")
    assert "NaN and infinity are not allowed" in message


def test_nan_in_a_vec3_names_the_component():
    message = error_of("lightDir=1,nan,3")
    assert message.startswith("scene.cfg:1: lightDir: expected a finite number, got 'nan' in '1,nan,3'")


def test_float_beyond_float32_rejected():
    assert parse_config("bDepth=3.4e38", "s.cfg").bDepth == 3.4e38
    for text in ("3.5e38", "1e39", "-1e999"):
        message = error_of(f"bDepth={text}")
        assert message.startswith("scene.cfg:1: bDepth:") and "float32" in message


@pytest.mark.parametrize("text", ["1,2", "1,2,3,4", "1,,2", ",1,2", "1;2;3"])
def test_vec3_needs_three_numbers(text):
    message = error_of(f"seaColor={text}")
    assert message.startswith("scene.cfg:1: seaColor: expected three numbers separated by commas")


def test_direction_of_zero_length_rejected():
    message = error_of("lightDir=0,0,0")
    assert message.startswith("scene.cfg:1: lightDir:") and "non-zero length" in message


# ----------------------------------------------------------------- limits

@pytest.mark.parametrize("line, start, limit", [
    ("winSize=0", "winSize: 0 is out of range", "expected 1 to 4096"),
    ("winSize=5000", "winSize: 5000 is out of range", "expected 1 to 4096"),
    ("textureWHD=1", "textureWHD: 1 is out of range", "expected 2 to 256"),
    ("pointsNum=0", "pointsNum: 0 is out of range", "expected 1 to 100000"),
    ("rpOctaves=0", "rpOctaves: 0 is out of range", "expected 1 to 16"),
    ("rpPersist=0", "rpPersist: 0 is out of range", "expected more than 0.0"),
    ("spPersist=-1", "spPersist: -1 is out of range", "expected more than 0.0"),
    ("srFog=0.0", "srFog: 0.0 is out of range", "expected more than 0.0"),
    ("ambient=1.5", "ambient: 1.5 is out of range", "expected 0.0 to 1.0"),
    ("seaColor=0,0.5,-0.1", "seaColor: -0.1 in '0,0.5,-0.1' is out of range", "expected 0.0 to 1.0"),
    ("seed=9223372036854775808", "seed: 9223372036854775808 is out of range",
     "expected 0 to 9223372036854775807"),
])
def test_out_of_range(line, start, limit):
    message = error_of(f"# c\n{line}\n")
    assert message.startswith(f"scene.cfg:2: {start}")
    assert limit in message


def test_too_large_says_why():
    message = error_of("winSize=4097")
    assert "expected 1 to 4096" in message
    assert "memory" in message  # the table's reason


def test_limits_are_inclusive():
    cfg = parse_config("winSize=4096\ntextureWHD=2\nraysNum=0\nambient=1\nseaColor=0,1,0\n", "s.cfg")
    assert (cfg.winSize, cfg.textureWHD, cfg.raysNum, cfg.ambient) == (4096, 2, 0, 1.0)


# ----------------------------------------------------------------- malformed lines

def test_unknown_keyword_suggests_the_closest():
    assert error_of("winSize=8\nwinsize=8") == "scene.cfg:2: unknown keyword 'winsize' (did you mean 'winSize'?)"
    assert "did you mean 'textureWHD'?" in error_of("textureWDH=8")
    assert "did you mean 'sHeigh'?" in error_of("sHeig=8")
    message = error_of("zzz=8")
    assert message.startswith("scene.cfg:1: unknown keyword 'zzz'") and "did you mean" not in message


def test_line_without_equals():
    assert error_of("\n\nwinSize 800\n") == "scene.cfg:3: 'winSize 800': expected keyword=value, found no '='"


def test_no_keyword_before_equals():
    assert error_of("=800").startswith("scene.cfg:1: '=800': expected keyword=value, found no keyword")


@pytest.mark.parametrize("line", ["winSize = 800", "winSize =800", "winSize= 800", "winSize\t=800"])
def test_spaces_around_equals(line):
    message = error_of(f"#\n{line}\n")
    assert message.startswith(f"scene.cfg:2: {line.strip()!r}: no spaces around '='")
    assert "write winSize=800" in message


@pytest.mark.parametrize("line", ["textureWHD=", "textureWHD=  # no value", "lightDir="])
def test_empty_value(line):
    keyword = line.split("=")[0]
    assert error_of(line).startswith(f"scene.cfg:1: {keyword}: empty value, expected ")


def test_hash_glued_to_the_value_is_not_a_comment():
    assert error_of("winSize=800#px").startswith("scene.cfg:1: winSize: expected an unsigned integer")


def test_keywords_are_case_sensitive():
    assert "did you mean 'rpHeighConst'" in error_of("rpheighconst=1")


# ----------------------------------------------------------------- duplicates

def test_duplicate_keyword_is_an_error_naming_both_lines():
    message = error_of("winSize=8\n# c\nwinSize=16\n")
    assert message.startswith("scene.cfg:3: winSize: duplicate keyword, already set on line 1")


def test_keyword_and_its_alias_are_a_duplicate():
    message = error_of("sHeight=10\nsHeigh=20\n")
    assert message.startswith("scene.cfg:2: sHeigh: duplicate keyword, already set on line 1")
    assert "alias" in message
    assert error_of("sHeigh=10\nsHeigh=20\n").startswith("scene.cfg:2: sHeigh: duplicate keyword")


# ----------------------------------------------------------------- bytes and files

def test_bytes_that_are_not_utf8():
    data = b"winSize=8\n# caf\xc3\xa9\nbDepth=1\xff\n"  # 10 + 8 + 8 bytes before 0xff
    assert error_of(data) == ("scene.cfg:3: byte 0xff at offset 26 (column 9) is not UTF-8; "
                              "save the file as UTF-8")
    # Latin-1 'é' in a comment of the first line: offset and column count bytes
    assert error_of(b"# caf\xe9\n").startswith("scene.cfg:1: byte 0xe9 at offset 5 (column 6)")


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(UserError, match=r"nothere\.cfg: no such config file"):
        load_config(tmp_path / "nothere.cfg")
    with pytest.raises(UserError, match=r": is a directory, expected a config file"):
        load_config(tmp_path)


def test_load_config_names_the_file_as_given(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scene.cfg").write_text("winSize=64\ntextureWHD=1x\n", encoding="utf-8")
    with pytest.raises(UserError) as info:
        load_config("scene.cfg")
    assert str(info.value).startswith("scene.cfg:2: textureWHD: expected an unsigned integer")
    (tmp_path / "scene.cfg").write_text("winSize=64\n", encoding="utf-8")
    cfg = load_config("scene.cfg")
    assert cfg.winSize == 64 and cfg.source == "scene.cfg"
    assert cfg == Config(winSize=64)  # source takes no part in equality


def test_load_config_default_is_the_shipped_file():
    cfg = load_config()
    assert cfg == Config()
    assert cfg.source.endswith("default.cfg")


# ----------------------------------------------------------------- Config object

def test_config_is_frozen():
    cfg = Config()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.winSize = 3


def test_replace_validates_and_accepts_aliases():
    cfg = load_config()
    small = cfg.replace(winSize=64, sHeigh=50, lightDir=[0, 1, 0])
    assert (small.winSize, small.sHeight, small.lightDir) == (64, 50.0, (0.0, 1.0, 0.0))
    assert type(small.sHeight) is float
    assert small.source == cfg.source and cfg.winSize == 800
    for bad, text in [({"winSize": 0}, "winSize: 0 is out of range"),
                      ({"winSize": 8.0}, "winSize: expected an unsigned integer"),
                      ({"winSize": True}, "winSize: expected an unsigned integer"),
                      ({"stretch": float("nan")}, "stretch: expected a finite number"),
                      ({"seaColor": (0, 0)}, "seaColor: expected three numbers"),
                      ({"winsize": 8}, "unknown keyword 'winsize' (did you mean 'winSize'?)")]:
        with pytest.raises(UserError, match=text.replace("(", r"\(").replace(")", r"\)").replace("?", r"\?")):
            cfg.replace(**bad)


def test_replace_accepts_numpy_values_and_stores_python_ones():
    cfg = Config().replace(winSize=np.int64(64), stretch=np.float32(0.5), seaColor=np.array([0, 0.5, 1]))
    assert (cfg.winSize, cfg.stretch, cfg.seaColor) == (64, 0.5, (0.0, 0.5, 1.0))
    assert type(cfg.winSize) is int and type(cfg.stretch) is float and type(cfg.seaColor[0]) is float
    assert cfg == Config(winSize=64, stretch=0.5, seaColor=(0, 0.5, 1))


def test_minus_zero_reads_as_zero():
    cfg = parse_config("bDepth=-0\nlightDir=-0.0,1,0\n", "s.cfg")
    assert math.copysign(1.0, cfg.bDepth) == 1.0 and math.copysign(1.0, cfg.lightDir[0]) == 1.0
    assert cfg.digest() == Config(bDepth=0.0, lightDir=(0.0, 1.0, 0.0)).digest()


def test_constructor_validates():
    with pytest.raises(UserError, match="Config: textureWHD: 512 is out of range"):
        Config(textureWHD=512)


def test_round_trip_of_format_config():
    cfg = Config(winSize=17, stretch=0.1 + 0.2, bDepth=-1e-7, sHeight=1 / 3, seed=2**62 + 1,
                 lightDir=(1e-3, -2.5, 123456.789), seaColor=(0.0, 5e-324, 1.0), timeStep=1 / 24)
    text = format_config(cfg)
    again = parse_config(text, "show.cfg")
    assert again == cfg
    assert format_config(again) == text
    assert "stretch=0.30000000000000004\n" in text  # repr(): exact, not rounded


def test_format_config_lists_every_keyword_with_a_comment():
    lines = format_config(Config()).splitlines()
    settings = [i for i, line in enumerate(lines) if line and not line.startswith("#")]
    assert [lines[i].split("=")[0] for i in settings][:3] == ["winSize", "textureWHD", "pointsNum"]
    assert len(settings) == len(Config().items())
    for i in settings:
        assert lines[i - 1].startswith("# ")
    assert "sHeight=120.0" in lines and "lightDir=0.3,1.0,0.2" in lines


def test_digest_ignores_comments_and_source_and_changes_with_values(tmp_path):
    path = tmp_path / "a.cfg"
    path.write_text("# a different comment\nwinSize=800  # same value as the default\n", encoding="utf-8")
    assert load_config(path).digest() == Config().digest() == load_config().digest()
    assert len(Config().digest()) == 64 and int(Config().digest(), 16) >= 0
    assert Config(winSize=801).digest() != Config().digest()
    assert Config(stretch=0.1 + 1e-18).digest() == Config().digest()  # the same double
    assert format_config(Config(), comments=False).startswith("winSize=800\ntextureWHD=32\npointsNum=70\n")
