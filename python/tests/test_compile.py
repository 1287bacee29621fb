"""ctool.compile, ctool.Program and ctool.SpecError."""

import pathlib

import pytest

import ctool
from conftest import REFERENCE, RADIAL, ROOT, TRACK


def test_compile_a_path_a_pathlike_and_text():
    a = ctool.compile(str(RADIAL))
    b = ctool.compile(RADIAL)
    c = ctool.compile(RADIAL.read_text())
    assert a.hash == b.hash == c.hash
    assert c.name == "<string>"
    assert ctool.compile(a) is a


def test_program_tables():
    p = ctool.compile(RADIAL)
    assert p.tool == "radial"
    assert p.n_actions == len(p.actions) == len(p.action_table) == 35
    assert p.actions[0] == "ATM no_op"
    assert p.actions[9] == "VTM pick arm 1 Airlock_Entry"
    assert p.action_table[1] == ctool.Action("ATM", "pick", 1, "LoadPort")
    assert p.action_table[0].target is None
    assert p.robots == ["ATM", "VTM"]
    assert p.robot_actions == [(0, 8), (8, 35)]
    assert len(p.observation_names) == p.obs_len == 97
    assert p.observation_names[0] == "unit[LoadPort].remaining"
    assert p.observation_names[-1] == "time"
    assert p.run == ctool.RunParams(dt=1.0, horizon=1000.0)
    assert p.reward["completion"] == 1.0
    assert p.warnings == ""


def test_bound_is_the_compilers_lp_bound():
    b = ctool.compile(RADIAL).bound
    assert b.kind == "lp"
    assert abs(b.wafers_per_hour - 117.07) < 0.01
    assert abs(b.within(3600) - 114.53) < 0.01
    assert b.bottleneck == ("Chamber2.*",)
    assert float(b) == b.wafers_per_hour
    assert b.first_done_s > 0
    assert b.within(10) == 0.0
    assert "lines" in b.details
    assert ctool.compile(TRACK).bound.within(3600) > 308.2


def test_mean_bound_is_below_the_bound():
    p = ctool.compile(RADIAL)
    m = p.mean_bound
    assert m is not None and m.kind == "mean"
    assert abs(m.wafers_per_hour - 105.88) < 0.01
    assert abs(m.within(3600) - 103.77) < 0.01
    assert m.within(3600) < p.bound.within(3600)
    assert m.within(10) == 0.0


def test_ceiling_is_the_module_group_ceiling():
    c = ctool.compile(RADIAL).ceiling
    assert c.kind == "ceiling"
    assert abs(c.wafers_per_hour - 105.882) < 1e-3
    assert c.bottleneck == ("Chamber2.*",)
    assert "groups" in c.details


def test_reference_json_and_run_folders():
    p = ctool.compile(REFERENCE / "radial.json")
    assert p.n_actions == 35
    q = ctool.compile(ROOT / "examples" / "policies" / "radial")
    assert q.hash == ctool.compile(RADIAL).hash


def test_a_json_config_error_points_at_the_json(tmp_path):
    # One deadlock pattern's step beyond the recipe: reported on the JSON's own line.
    text = (REFERENCE / "radial.json").read_text().replace('"waypoint": [3]', '"waypoint": [9]')
    bad = tmp_path / "broken.json"
    bad.write_text(text)
    with pytest.raises(ctool.SpecError) as e:
        ctool.compile(bad)
    assert "ctool::resolve::no-such-step" in e.value.codes
    assert '"waypoint": [9]' in e.value.diagnostics
    assert "deadlock {" not in e.value.diagnostics


BAD = """tool bad {
    handling 1.5 s
    loadport LP at (0, 0, 0)
    module PM at (1000, 0, 0) process 30 s
    robot R arms 2 speed 1000 mm/s at (500, 0, 0) {
        pick arm 1, 2 from LP, PM
        place arm 1, 2 into LP, PM
    }
    recipe LP -> PN -> LP
}
"""


def test_bad_spec_raises_with_the_diagnostic():
    with pytest.raises(ctool.SpecError) as e:
        ctool.compile(BAD)
    err = e.value
    assert isinstance(err, ValueError)
    assert "ctool::resolve::unknown-module" in err.codes
    assert "unknown module `PN`" in err.diagnostics
    assert "recipe LP -> PN -> LP" in err.diagnostics  # the source line, rendered by miette
    assert "did you mean" in err.diagnostics.lower() or "help" in err.diagnostics
    assert err.diagnostics in str(err)
    assert str(err).startswith("<string>: 1 error")


def test_syntax_error_and_file_errors(tmp_path):
    f = tmp_path / "broken.ctool"
    f.write_text("tool broken {\n    handling 1.5 s\n")
    with pytest.raises(ctool.SpecError) as e:
        ctool.compile(f)
    assert e.value.codes and e.value.codes[0].startswith("ctool::syntax::")
    assert str(f) in e.value.diagnostics
    with pytest.raises(FileNotFoundError):
        ctool.compile(tmp_path / "missing.ctool")
    with pytest.raises(OSError):
        ctool.compile(tmp_path)
    with pytest.raises(TypeError):
        ctool.compile(42)
    bad_json = tmp_path / "bad.json"
    bad_json.write_text("{not json")
    with pytest.raises(ctool.SpecError):
        ctool.compile(bad_json)


def test_envs_refuse_bad_specs():
    with pytest.raises(ctool.SpecError):
        ctool.Env(BAD)
    with pytest.raises(ctool.SpecError):
        ctool.VecEnv(BAD, 2)


def test_program_json_roundtrip():
    import json

    p = ctool.compile(pathlib.Path(RADIAL))
    assert json.loads(p.to_json())["hash"] == p.hash


def test_programs_pickle_as_their_source():
    import pickle

    p = ctool.compile(REFERENCE / "track.json")
    q = pickle.loads(pickle.dumps(p))
    assert q.hash == p.hash and q.actions == p.actions


def test_synthesised_masks():
    import json
    import pickle

    spec = ctool.compile(RADIAL)
    auto = ctool.compile(RADIAL, masks="auto")
    assert auto.hash != spec.hash and auto.actions == spec.actions
    assert json.loads(auto.to_json())["format_version"] == 2
    assert json.loads(spec.to_json())["format_version"] == 1
    # Pickled as its source: the text with `deadlock auto` in place of the patterns.
    assert pickle.loads(pickle.dumps(auto)).hash == auto.hash
    r = ctool.evaluate(auto, "lookahead", episodes=1, dt=1.0, horizon=600.0)
    assert r.episodes[0]["wafers"] > 0
    with pytest.raises(ValueError, match="masks"):
        ctool.compile(RADIAL, masks="none")
    # The track is too large for the exact supervisor: the compositional
    # synthesis's patterns (with `carrying`: format version 2), no table.
    track = ctool.compile(TRACK, masks="auto")
    assert track.hash != ctool.compile(TRACK).hash
    program = json.loads(track.to_json())
    assert program["format_version"] == 2 and program["masks"].get("supervisor") is None
