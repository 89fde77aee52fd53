"""The CI gate as a team runs it: the committed baseline (baselines/default.json, which
the README's main command and so .ci/run gate on), the configuration in pyproject.toml,
JUnit and Markdown outputs, the JSON schema, and shards merged into one run."""

from __future__ import annotations

import json
import os
import re
import xml.etree.ElementTree as ET

import jsonschema

from nedyn.cli import main
from reference.check import cli, config as configuration

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BASELINE = os.path.join(ROOT, "baselines", "default.json")
SCHEMAS = os.path.join(ROOT, "reference", "check", "schema")


def check(capsys, *argv) -> tuple:
    status = main(["check", *argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def schema(name: str):
    with open(os.path.join(SCHEMAS, name)) as f:
        return jsonschema.Draft202012Validator(json.load(f))


def puma_copy(tmp_path, factor: float = 1.0):
    """models/puma560.toml copied, link 2's mass times factor (the robot keeps its name, so
    its records are the baseline's puma560 records)."""
    with open(os.path.join(ROOT, "models", "puma560.toml")) as f:
        text = f.read()
    masses = list(re.finditer(r"^mass = ([0-9.]+)", text, flags=re.M))
    second = masses[1]
    text = text[:second.start(1)] + repr(float(second.group(1)) * factor) + text[second.end(1):]
    path = tmp_path / "puma560.toml"
    path.write_text(text)
    return path


# -- the committed baseline catches a planted change, naming the record ----------------------


def test_the_committed_baseline_is_of_this_tree():
    doc = json.load(open(BASELINE))
    assert not list(schema("baseline.schema.json").iter_errors(doc))
    assert doc["samples"] == 8 and doc["seed"] == 0
    assert configuration.load(folder=ROOT).baseline == BASELINE        # the README's main command finds it


def test_a_one_percent_mass_change_in_a_model_copy_fails_the_gate(tmp_path, capsys):
    status, out, _ = check(capsys, str(puma_copy(tmp_path, 1.01)), "--jobs", "2", "--baseline", BASELINE)
    assert status == 1
    assert re.search(r"regressed: puma560/published/native/(gravity|inverse_dynamics): status agree -> "
                     r"(not-published-model|nedyn-fails)", out), out
    assert "baseline: model puma560 changed since the baseline" in out


def test_a_sign_flipped_in_an_engine_adapter_fails_the_gate(capsys, monkeypatch):
    """MuJoCo's frame answers turned into the world's with the rotation's transpose: ur5's
    base is the identity, so flip a sign instead, as a careless edit would."""
    from reference.mujoco_adapter import MujocoInstance

    original = MujocoInstance._to_world
    monkeypatch.setattr(MujocoInstance, "_to_world", lambda self, x: -original(self, x))
    status, out, _ = check(capsys, "ur5", "--jobs", "2", "--baseline", BASELINE)
    assert status == 1
    assert "regressed: ur5/mujoco/native/jacobian: status agree -> engine-outlier" in out, out
    assert "regressed: ur5/mujoco/canonical/frame_acceleration_bias: status agree -> engine-outlier" in out


def test_an_error_that_shrank_is_an_improvement_that_update_baseline_takes_in(tmp_path, capsys):
    baseline = tmp_path / "baseline.json"
    fast = ("planar2r", "--engines", "pinocchio", "--samples", "2", "--baseline", str(baseline))
    assert check(capsys, *fast, "--update-baseline")[0] == 0
    doc = json.loads(baseline.read_text())
    shrunk = "planar2r/pinocchio/canonical/mass_matrix"
    doc["records"][shrunk]["max_rel_err"] = 5e-13               # it was far larger: it shrank
    baseline.write_text(json.dumps(doc))
    status, out, _ = check(capsys, *fast)
    assert status == 0 and f"improved: {shrunk}: error 5.00e-13 -> " in out and ", 1 improved" in out
    assert check(capsys, *fast, "--update-baseline")[0] == 0
    status, out, _ = check(capsys, *fast)
    assert status == 0 and "0 regressed, 0 improved" in out


def test_growth_is_a_regression_past_the_rounding_floor():
    from reference.check.baseline import _change
    from reference.check.compare import Record

    record = Record("arm", "pinocchio", "native", "gravity", max_rel_err=5e-14, budget=1e-12)
    worse, better = _change(record, {"status": "agree", "max_rel_err": 1e-16, "budget": 1e-12}, 10.0)
    assert worse.startswith("error 1.00e-16 -> 5.00e-14, 50 times (more than 10") and better is None
    # rounding below a thousandth of the budget grows freely
    quiet = Record("arm", "pinocchio", "native", "gravity", max_rel_err=8e-16, budget=1e-12)
    assert _change(quiet, {"status": "agree", "max_rel_err": 1e-17, "budget": 1e-12}, 10.0) == (None, None)


# -- the configuration -----------------------------------------------------------------------


def write_config(tmp_path, text: str):
    path = tmp_path / "nedyn.toml"
    path.write_text("[tool.nedyn.check]\n" + text)
    return str(path)


def selected(tmp_path, text: str) -> list:
    args = cli_args("--config", write_config(tmp_path, text))
    return [c.label for c in cli._validated(args)[1]]


def cli_args(*argv):
    import argparse

    parser = argparse.ArgumentParser()
    cli.add_check_arguments(parser)
    return parser.parse_args(list(argv))


def test_the_configured_models_by_name_glob_and_tag(tmp_path):
    labels = selected(tmp_path, 'models = ["ur5*", "puma560", "tag:prismatic"]\nexclude = ["*@floating"]\n')
    assert {"ur5", "ur5_gripper", "ur5_joint_limited", "puma560", "stanford"} <= set(labels)
    assert "ur10" not in labels and "puma560akb" not in labels and not any(x.endswith("@floating") for x in labels)
    from nedyn.catalogue import catalogue

    dh = selected(tmp_path, 'models = ["tag:dh"]\n')
    assert set(dh) == {name for name, entry in catalogue().items() if str(entry.path).endswith(".toml")}


def test_a_configuration_error_names_the_file_the_key_and_the_value(tmp_path, capsys):
    for text, message in (('samples = "8"\n', "[tool.nedyn.check] samples = '8': an integer >= 1"),
                          ('colour = 1\n', "[tool.nedyn.check] has no key 'colour'"),
                          ('models = ["nothing*"]\n', "select no model"),
                          ('models = ["tag:arm"]\n', "no tag 'arm' (tags: dh, urdf, xacro, mjcf, chain, tree, prismatic"),
                          ('[[tool.nedyn.check.accepted]]\nmodel = "ur5"\n', "entry 1 has no reason"),
                          ('[[tool.nedyn.check.budgets]]\nbudget = 2\nreason = "x"\n',
                           "budget = 2: a number between 0 and 1")):
        status, _, err = check(capsys, "--config", write_config(tmp_path, text))
        assert status == 2 and message in err and "nedyn.toml" in err, err
        assert len(err.strip().splitlines()) == 1


def test_an_accepted_disagreement_shows_but_does_not_fail_and_a_stale_one_is_said(tmp_path, capsys):
    model = str(puma_copy(tmp_path, 1.05))                 # misses the published figures
    assert check(capsys, model, "--engines", "published", "--samples", "2")[0] == 1
    config = write_config(tmp_path, '''
[[tool.nedyn.check.accepted]]
model = "puma560"
engine = "published"
reason = "our Puma carries a heavier upper arm than Corke's"

[[tool.nedyn.check.accepted]]
model = "puma560"
engine = "mujoco"
cause = "fusestatic"
reason = "an old finding"
''')
    status, out, _ = check(capsys, model, "--engines", "published", "--samples", "2", "--config", config,
                           "--json", str(tmp_path / "c.json"))
    assert status == 0, out
    assert re.search(r"(not-published-model|nedyn-fails) +puma560/published/native/gravity: .*; accepted", out)
    assert "stale accepted disagreement: puma560/mujoco/*/* (cause containing 'fusestatic') matches no record" in out
    records = json.loads((tmp_path / "c.json").read_text())["records"]
    assert any("our Puma carries" in (r["evidence"] or {}).get("accepted", "") for r in records)


def test_a_budget_override_applies_with_its_reason(tmp_path, capsys):
    tight = write_config(tmp_path, '''
[[tool.nedyn.check.budgets]]
engine = "published"
budget = 1e-10
reason = "a test: tighter than the 7 printed digits"
''')
    status, out, _ = check(capsys, "puma560", "--engines", "published", "--samples", "2", "--config", tight,
                           "--json", str(tmp_path / "c.json"))
    assert status == 1 and "budget 1e-10" in out and "budgets overridden by the configuration" in out
    record = next(r for r in json.loads((tmp_path / "c.json").read_text())["records"] if r["engine"] == "published"
                  and r["quantity"] == "gravity")
    assert record["budget"] == 1e-10 and "5e-07 -> 1e-10" in record["evidence"]["budget override"]


# -- CI-native outputs and the schema ----------------------------------------------------------


def test_junit_summary_and_json_of_a_failing_run(tmp_path, capsys):
    model = str(puma_copy(tmp_path, 1.05))
    junit, md, js = tmp_path / "out.xml", tmp_path / "summary.md", tmp_path / "check.json"
    status, out, _ = check(capsys, model, "--engines", "published,pinocchio", "--samples", "2", "--junit",
                           str(junit), "--summary-md", str(md), "--json", str(js), "--report", str(tmp_path / "r"))
    assert status == 1
    doc = json.loads(js.read_text())
    assert not list(schema("check.schema.json").iter_errors(doc))
    root = ET.parse(junit).getroot()
    cases = root.findall("./testsuite/testcase")
    assert len(cases) == len(doc["records"]) == int(root.get("tests"))
    by_name = {(c.get("classname"), c.get("name")): c for c in cases}
    failed = by_name["puma560", "published/native/gravity"]
    assert failed.find("failure") is not None and "puma560/published/native/gravity" in failed.find("failure").get(
        "message")
    skipped = [c for c in cases if c.find("skipped") is not None]
    assert len(skipped) == sum(r["status"] == "unsupported" for r in doc["records"]) == int(root.get("skipped"))
    assert all(c.find("skipped").get("message") for c in skipped)
    props = {p.get("name"): p.get("value") for p in by_name["puma560", "pinocchio/canonical/gravity"].iter("property")}
    assert props["status"] == "agree" and float(props["max_rel_err"]) < 1e-12 and props["budget"] == "1e-12"
    text = md.read_text()
    assert text.startswith("## nedyn check: 1 models, ") and "fails the gate" in text
    assert "### Failing the gate" in text and "| puma560/published/native/gravity |" in text
    assert "Report: [" in text and "r/index.html" in text


def test_the_outputs_of_a_run_against_a_baseline(tmp_path, capsys):
    baseline = tmp_path / "b.json"
    assert check(capsys, "planar2r", "--engines", "pinocchio", "--samples", "2", "--baseline", str(baseline),
                 "--update-baseline")[0] == 0
    assert not list(schema("baseline.schema.json").iter_errors(json.loads(baseline.read_text())))
    doc = json.loads(baseline.read_text())
    doc["records"]["planar2r/pinocchio/native/lost"] = {"status": "agree", "max_rel_err": 0.0, "budget": 1e-12}
    baseline.write_text(json.dumps(doc))
    md, junit = tmp_path / "s.md", tmp_path / "j.xml"
    status, out, _ = check(capsys, "planar2r", "--engines", "pinocchio", "--samples", "2", "--baseline",
                           str(baseline), "--summary-md", str(md), "--report", str(tmp_path / "r"), "--junit",
                           str(junit))
    assert status == 1 and "regressed: planar2r/pinocchio/native/lost: vanished" in out
    root = ET.parse(junit).getroot()
    vanished = root.find("./testsuite[@name='baseline']/testcase[@name='planar2r/pinocchio/native/lost']/failure")
    assert vanished is not None and "vanished" in vanished.get("message") and root.get("failures") == "1"
    assert "### Since the baseline" in md.read_text() and "planar2r/pinocchio/native/lost: vanished" in md.read_text()
    page = (tmp_path / "r" / "index.html").read_text()
    assert "<h2>Since the baseline</h2>" in page and "planar2r/pinocchio/native/lost: vanished" in page


def test_an_older_baseline_is_read_and_a_newer_one_refused(tmp_path, capsys):
    old = tmp_path / "old.json"
    old.write_text(json.dumps({"records": {"planar2r/pinocchio/canonical/gravity":
                                           {"status": "agree", "max_rel_err": 0.0, "budget": 1e-12}}}))
    status, out, _ = check(capsys, "planar2r", "--engines", "pinocchio", "--samples", "2", "--baseline", str(old))
    assert status == 0 and "baseline: 1 records matched" in out
    new = tmp_path / "new.json"
    new.write_text(json.dumps({"format_version": 99, "records": {}}))
    status, _, err = check(capsys, "planar2r", "--baseline", str(new))
    assert status == 2 and "format_version 99, written by a newer nedyn; this one reads 1, 2" in err


def test_a_json_of_a_newer_format_is_refused_by_report(tmp_path, capsys):
    js = tmp_path / "c.json"
    assert check(capsys, "planar2r", "--engines", "pinocchio", "--samples", "2", "--json", str(js))[0] == 0
    doc = json.loads(js.read_text())
    doc["format_version"] = 99
    doc["records"][0]["a_field_of_format_99"] = 1          # the version is said first, not the field
    js.write_text(json.dumps(doc))
    status = main(["report", str(js), "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert status == 2 and "format_version 99, written by a newer nedyn" in err


# -- shards ----------------------------------------------------------------------------------


MODELS = ["puma560", "planar2r", "ur5", "solo@floating", "stanford"]


def test_shards_merged_are_the_single_run_byte_for_byte(tmp_path, capsys, monkeypatch):
    single, shards, merged = (tmp_path / d for d in ("single", "shards", "merged"))
    for d in (single, shards, merged):
        d.mkdir()
    options = ["--engines", "pinocchio,mujoco,rtb", "--samples", "2"]
    monkeypatch.chdir(single)
    assert check(capsys, *MODELS, *options, "--json", "check.json")[0] == 0
    monkeypatch.chdir(shards)
    for k in (1, 2, 3):
        assert check(capsys, *MODELS, *options, "--shard", f"{k}/3", "--json", f"part{k}.json")[0] == 0
        part = json.loads((shards / f"part{k}.json").read_text())
        assert not list(schema("check.schema.json").iter_errors(part))
        assert part["shard"]["models"] == [m for m in MODELS[k - 1::3]]
    monkeypatch.chdir(merged)
    status = main(["merge", *(str(shards / f"part{k}.json") for k in (3, 1, 2)), "--json", "check.json"])
    capsys.readouterr()
    assert status == 0
    assert (merged / "check.json").read_bytes() == (single / "check.json").read_bytes()


def test_merge_refuses_an_incomplete_set_of_shards(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert check(capsys, "planar2r", "puma560", "--engines", "pinocchio", "--samples", "2", "--shard", "1/2",
                 "--json", "p1.json")[0] == 0
    status = main(["merge", "p1.json", "--json", "m.json"])
    assert status == 2 and "give every shard of one check once (1 to 2)" in capsys.readouterr().err


def test_a_json_read_back_keeps_the_runs_order_floating_cases_after_their_fixed_ones():
    """The default set runs each mobile robot fixed, then floating: a report rebuilt from the
    JSON, and a merge, keep that order (the JSON's own table of models is sorted by name)."""
    from nedyn.catalogue import catalogue
    from reference.check.cases import default_cases
    from reference.check.report import _run_position

    labels = [c.spec for c in default_cases(1, 0)]
    order = list(catalogue())
    assert sorted(sorted(labels), key=lambda s: _run_position(s, order)) == labels
