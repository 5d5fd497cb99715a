"""Combined limits, cross-keyword rules and the generators' checks (issue 13 items 1, 2, 8).

Totals are worked out by hand from the formulas in docs/config.md ("Combined limits");
each limit is met exactly (accepted) and passed by one (refused, naming the line, the
keywords and the total against the limit).
"""

import pytest

from refrender.cli import main
from refrender.compile_notice import MESSAGE
from refrender.errors import UserError
from refrender.scene.config import Config, parse_config


def refusal(text: str) -> str:
    with pytest.raises(UserError) as info:
        parse_config(text, "scene.cfg")
    return str(info.value)


@pytest.mark.parametrize("at_limit,over,line,total", [
    # bGenNum * bubblesPerGen <= 1,000,000
    ("bGenNum=1000\nbubblesPerGen=1000\n", "bGenNum=1000\nbubblesPerGen=1001\n", 2, "1,001,000"),
    # sClustersNum * swNum <= 20,000
    ("sClustersNum=200\nswNum=100\n", "swNum=100\nsClustersNum=201\n", 2, "20,100"),
    # 2 sandGrid^2 + 2 rockGrid^2 rocksNum <= 10,000,000: 2*512^2*19 + 2*128^2 = 9,994,240
    ("rockGrid=512\nrocksNum=19\n", "rockGrid=512\nrocksNum=20\n", 2, "10,518,528"),
    # swObj * max(swTexSize, ceil(sHeight)) * min(ceil(sWidth) + 1, swTexSize) <= 2e9
    ("swObj=10000\nswTexSize=4096\nsHeight=4096\nsWidth=47\n",
     "swObj=10000\nswTexSize=4096\nsWidth=47.5\nsHeight=4096\n", 4, "2,007,040,000"),
])
def test_combined_limit_met_is_accepted_and_passed_is_refused(at_limit, over, line, total):
    parse_config(at_limit, "scene.cfg")
    message = refusal(over)
    assert message.startswith(f"scene.cfg:{line}: ")
    assert total in message and "expected at most" in message
    names = [setting.split("=")[0] for setting in over.split()]
    assert all(f"{name}=" in message for name in names)  # every keyword, with its value


def test_every_texture_at_its_own_maximum_stays_within_the_texture_bytes():
    # 4 * (3 * 4096^2 + 4096 * 4096 + 1024^2 + 1024^2 + 256^3) = 343,932,928 <= 512 MiB
    Config(texSize=4096, swTexSize=4096, sHeight=4096.0, bubbleTexSize=1024, rayTexSize=1024, textureWHD=256)


def test_the_issues_examples_are_refused_by_the_loader():
    assert "100,000,000 bubbles" in refusal("bGenNum=10000\nbubblesPerGen=10000\n")
    assert "100,000,000 seaweed bundles" in refusal("sClustersNum=10000\nswNum=10000\n")


def test_api_refuses_what_a_file_refuses():
    with pytest.raises(UserError, match="Config: bubblesPerGen: .* 100,000,000"):
        Config(bGenNum=10000, bubblesPerGen=10000)
    with pytest.raises(UserError, match="Config.replace: .*1,001,000"):
        Config(bGenNum=1000).replace(bubblesPerGen=1001)
    with pytest.raises(UserError, match="rayLifeMin"):
        Config(rayLifeMax=1)
    with pytest.raises(UserError, match="rayLifeMin=200 from Config.replace"):
        Config().replace(rayLifeMin=200)


def test_ray_lifetimes_name_the_line_and_the_default():
    message = refusal("winSize=64\nrayLifeMax=1\n")
    assert message.startswith("scene.cfg:2: rayLifeMax: ")
    assert "rayLifeMin=40 by default" in message and "rayLifeMax=1 on line 2" in message


# ----------------------------------------------------------------- the generators' checks

@pytest.mark.parametrize("text,start", [
    ("rocksNum=500\n", "scene.cfg:1: rocksNum=500: only"),  # about 80 rocks fit by default
    ("rpAmpl=1e30\n", "scene.cfg:1: rpAmpl: "),
    ("winSize=64\nrockSize=1e30\n", "scene.cfg:2: rockSize: "),
    ("srFog=1e-37\n", "scene.cfg:1: srFog: "),
    ("spHeighConst=3e38\nspAmpl=10\n", "scene.cfg:2: spAmpl: the sand mesh has heights beyond float32"),
    # a bundle keeps swQuadWidth / 2 from every rock: with 1e30 none has room, and 2000 tries each
    # would take 70 s (docs/config.md); refused after 100,000 tries beyond two a bundle
    ("sClustersNum=50\nswNum=100\nswQuadWidth=1e30\n", "scene.cfg:3: swQuadWidth: placing 5000 seaweed bundles"),
])
def test_config_check_refuses_what_a_render_refuses(tmp_path, capsys, text, start):
    cfg = tmp_path / "scene.cfg"
    cfg.write_text(text)
    assert main(["config", "check", str(cfg)]) == 2
    err = without_compile_notice(capsys.readouterr().err)
    assert err.startswith(f"refrender: error: {tmp_path / start}") and err.count("\n") == 1
    out = tmp_path / "x.png"
    assert main(["render", "-q", "--size", "8", "--config", str(cfg), "-o", str(out)]) == 2
    assert without_compile_notice(capsys.readouterr().err) == err and not out.exists()


def without_compile_notice(err: str) -> str:
    """stderr less the compile notice's lines: on a cold numba cache the generators' first
    compile is announced before the error (refrender/compile_notice.py)."""
    return "".join(line for line in err.splitlines(True) if not line.startswith(MESSAGE))


def test_rock_placement_has_a_budget_of_tries(tmp_path, capsys, monkeypatch):
    import refrender.scene.config.limits as limits

    cfg = tmp_path / "scene.cfg"
    cfg.write_text("rocksNum=70\n")  # about 80 fit: the last ones take many tries
    assert main(["config", "check", str(cfg)]) == 0
    monkeypatch.setattr(limits, "ROCK_TRIES", 70)  # one try a rock is not enough
    assert main(["config", "check", str(cfg)]) == 2
    assert "scene.cfg:1: rocksNum=70: placing the rocks takes more than 70 tries" in capsys.readouterr().err


# ----------------------------------------------------------------- how far the simulation goes

# docs/config.md: the last frame is min(1,000,000, 300 s / step), the step (30 + 0.13 bubblesPerGen
# + 0.0071 raysNum) us
DEFAULT_LAST = min(1_000_000, int(300e6 / (30 + 0.13 * 16 + 0.0071 * 500)))  # 1,000,000 (8.4 million)


@pytest.mark.parametrize("args,said", [
    (["render", "--frame", "1000000000000"], "--frame 1000000000000"),
    (["render", "--frame", str(DEFAULT_LAST + 1)], f"--frame {DEFAULT_LAST + 1}"),
    (["render", "--time", "1e300"], "--time 1e+300"),
    (["render", "--time", "50000"], "--time 50000: frame 1.25e+06"),
    (["animate", "--start", "1000000000", "-o", "a.gif"], "--start 1000000000"),
])
def test_frames_beyond_the_limit_are_refused_at_once(tmp_path, monkeypatch, capsys, args, said):
    monkeypatch.chdir(tmp_path)
    assert main(args + ["-q", "--size", "8"]) == 2
    err = capsys.readouterr().err
    assert said in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_the_last_frame_follows_the_particle_counts():
    from refrender.scene.config.limits import check_frame, max_frame

    assert max_frame(Config()) == DEFAULT_LAST
    heavy = Config(bubblesPerGen=10000, raysNum=100000)
    assert max_frame(heavy) == int(300e6 / (30 + 0.13 * 10000 + 0.0071 * 100000))  # 147,058
    check_frame(heavy, 147058, "--frame 147058")
    with pytest.raises(UserError, match="at most 147,058"):
        check_frame(heavy, 147059, "--frame 147059")
    assert max_frame(Config(bubblesPerGen=0, raysNum=100000)) == int(300e6 / (30 + 0.0071 * 100000))  # 405,405
    assert max_frame(Config(bubblesPerGen=0, raysNum=0)) == 1_000_000  # 10 million by the step: the cap


def test_time_with_a_zero_time_step_is_refused():
    from refrender.scene.frame.animation import frame_at_time

    with pytest.raises(UserError, match="timeStep is 0"):
        frame_at_time(Config(timeStep=0.0), 1.0)


def test_animated_file_pixels_are_bounded_but_not_a_folder(tmp_path, capsys):
    # 512 Mi pixels: 33 frames of 4096^2 are 553,648,128
    args = ["animate", "-q", "--size", "4096", "--frames", "33"]
    assert main(args + ["-o", str(tmp_path / "a.gif")]) == 2
    err = capsys.readouterr().err
    assert "--frames 33" in err and "553,648,128" in err and "--size 4096" in err
    from refrender.scene.config import Config as C
    from refrender.scene.config.limits import check_animation

    check_animation(C(winSize=4096), 32, "--size 4096")  # 536,870,912: exactly the limit
