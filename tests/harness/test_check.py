"""nedyn check, the release gate: records, statuses, causes, JSON, baseline, exit codes,
and the HTML report in a real browser."""

import json
import shutil
import subprocess
import sys

import pytest

import nedyn
from nedyn.cli import main
from reference.check import output

FAST = ["--engines", "pinocchio,rtb,published", "--samples", "2"]


def run_check(*argv):
    return subprocess.run([sys.executable, "-m", "nedyn", "check", *argv], capture_output=True, text=True)


def test_check_puma560_passes_and_writes_every_field(tmp_path):
    out = tmp_path / "check.json"
    run = run_check("puma560", *FAST, "--json", str(out))
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.startswith("nedyn check: 1 models, ") and "; 0 unexplained" in run.stdout.splitlines()[0]
    doc = json.loads(out.read_text())
    assert doc["seed"] == 0 and doc["command"][:3] == ["nedyn", "check", "puma560"]
    assert {"python", "numpy", "nedyn", "pinocchio", "mujoco", "pybullet", "rtb"} <= set(doc["versions"])
    fields = {"model", "engine", "mode", "quantity", "max_abs_err", "max_rel_err", "worst_state", "worst_joint",
              "status", "cause", "evidence"}
    assert all(fields <= set(r) for r in doc["records"])
    statuses = {(r["engine"], r["mode"], r["quantity"]): r["status"] for r in doc["records"]}
    assert statuses["published", "native", "gravity"] == "agree"
    assert statuses["rtb", "native", "inverse_dynamics"] == "agree"
    assert statuses["pinocchio", "native", "inverse_dynamics"] == "unsupported"   # a DH model has no URDF
    assert statuses["nedyn", "identity", "Mdot_minus_2S_skew"] == "agree"
    assert doc["models"]["puma560"]["lint"]                 # Corke's inertias that break the triangle inequality


def test_same_command_same_json_byte_for_byte(tmp_path):
    outputs = []
    for k in range(2):
        out = tmp_path / "check.json"
        assert run_check("ur5", "planar2r", "--samples", "2", "--json", str(out)).returncode == 0
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]


def test_records_do_not_depend_on_jobs_or_on_the_other_models(tmp_path):
    def records(*argv):
        out = tmp_path / "x.json"
        assert run_check(*argv, "--samples", "2", "--json", str(out)).returncode == 0
        return {f"{r['model']}/{r['engine']}/{r['mode']}/{r['quantity']}": r for r in json.loads(out.read_text())["records"]}

    together = records("ur5", "planar2r", "double_pendulum")
    assert records("ur5", "planar2r", "double_pendulum", "--jobs", "2") == together
    alone = {**records("double_pendulum"), **records("ur5"), **records("planar2r")}
    assert alone == together


def test_a_wrong_copy_of_a_published_model_fails_the_gate_as_not_the_published_model(tmp_path):
    """Published figures follow the robot by name: a puma560 file with a wrong mass is caught,
    and since the file's own independent readings (the toolbox's, the Euler-Lagrange
    witness's) agree with nedyn, the verdict is that the file is not the published model."""
    text = nedyn.builtin_models()["puma560"].read_text().replace("mass = 17.4", "mass = 17.0")
    (tmp_path / "puma.toml").write_text(text)
    out = tmp_path / "check.json"
    run = run_check(str(tmp_path / "puma.toml"), *FAST, "--json", str(out))
    assert run.returncode == 1
    assert "not-published-model puma560/published/native/gravity" in run.stdout
    assert "nedyn-fails 0" in run.stdout
    record = next(r for r in json.loads(out.read_text())["records"]
                  if r["engine"] == "published" and r["quantity"] == "gravity")
    assert record["cause"].startswith("the file is not the published model: its independent readings (")
    assert "rtb native" in record["evidence"]["independent readings agreeing with nedyn"]


def test_a_disagreement_gets_its_cause_by_ablation(tmp_path):
    """MuJoCo's import of bolt's URDF drops the inertia of its massless feet (fusestatic);
    Pinocchio's import agrees with nedyn: an engine outlier whose cause names the links."""
    out = tmp_path / "bolt.json"
    run = run_check("bolt", "--engines", "mujoco,pinocchio", "--samples", "2", "--json", str(out))
    assert run.returncode == 0, run.stdout
    record = next(r for r in json.loads(out.read_text())["records"]
                  if r["engine"] == "mujoco" and r["mode"] == "native" and r["quantity"] == "inverse_dynamics")
    assert record["status"] == "engine-outlier"
    assert record["cause"].startswith("MuJoCo's fusing of fixed links (compiler fusestatic) drops the inertia "
                                      "of massless links 'FL_FOOT', 'FR_FOOT'")
    assert record["evidence"]["before"] > 1e-9 > record["evidence"]["after"]
    assert record["evidence"]["witnesses agreeing with nedyn"] == ["pinocchio native"]


def test_baseline_catches_what_got_worse(tmp_path):
    baseline = tmp_path / "baseline.json"
    assert run_check("ur5", *FAST, "--baseline", str(baseline), "--update-baseline").returncode == 0
    assert run_check("ur5", *FAST, "--baseline", str(baseline)).returncode == 0
    doc = json.loads(baseline.read_text())
    # a baseline in which the toolbox answered for ur5 (it cannot: ur5 is a URDF): the run
    # now reports 'unsupported', a status that moved toward nedyn-fails
    doc["records"]["ur5/rtb/native/gravity"]["status"] = "agree"
    # and one in which Pinocchio's error was within budget while now it is past it
    doc["records"]["ur5/pinocchio/native/inverse_dynamics"]["budget"] = 1e-30
    baseline.write_text(json.dumps(doc))
    run = run_check("ur5", *FAST, "--baseline", str(baseline))
    assert run.returncode == 1
    assert "regressed: ur5/rtb/native/gravity: status agree -> unsupported" in run.stdout
    assert json.loads(baseline.read_text()) == doc                     # --baseline never overwrites it


CHROMIUM = shutil.which("chromium")


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (.ci/run installs it)")
def test_report_renders_in_headless_chromium(tmp_path):
    report = tmp_path / "report"
    run = run_check("puma560", "ur5", "bolt", "--samples", "2", "--report", str(report))
    assert run.returncode == 0, run.stdout + run.stderr
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}"]
    for page in ("index.html", "model-bolt.html"):
        dom = subprocess.run([CHROMIUM, *flags, "--dump-dom", f"file://{report / page}"],
                             capture_output=True, text=True, timeout=120)
        assert dom.returncode == 0 and "</html>" in dom.stdout
        if page == "index.html":
            assert '<table id="matrix">' in dom.stdout and '<table id="quantities">' in dom.stdout
            assert "model-bolt.html" in dom.stdout and "Reproduce this report" in dom.stdout
        else:
            assert "Reproduce this page" in dom.stdout and "engine-outlier" in dom.stdout
            for image in ("bolt-by-joint.png", "bolt-distribution.png", "bolt-worst-state.png", "bolt-contributions.png"):
                assert image in dom.stdout and (report / image).stat().st_size > 5000
    shot = tmp_path / "index.png"
    subprocess.run([CHROMIUM, *flags, "--window-size=1400,900", f"--screenshot={shot}", f"file://{report / 'index.html'}"],
                   capture_output=True, timeout=120, check=True)
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 20000


def test_a_difference_of_readings_needs_an_independent_witness():
    """If only a canonical build agrees, nedyn's reading is as suspect as the engine's."""
    from reference.check.compare import Record
    from reference.check.verdict import decide

    native = Record("m", "mujoco", "native", "gravity", max_rel_err=1e-3, budget=1e-12, cause="readings differ",
                    evidence={"explains": "reading"})
    canonical = Record("m", "mujoco", "canonical", "gravity", max_rel_err=1e-16, budget=1e-12)
    alone = decide([native, canonical])
    assert alone[0].status == "nedyn-fails"
    witness = Record("m", "pinocchio", "native", "gravity", max_rel_err=1e-16, budget=1e-12)
    assert decide([native, canonical, witness])[0].status == "engine-outlier"
    engine_side = Record("m", "pybullet", "native", "gravity", max_rel_err=2e-9, budget=1e-9,
                         cause="PyBullet diagonalises", evidence={"explains": "engine"})
    assert decide([engine_side])[0].status == "engine-outlier"




def test_the_report_is_rebuilt_from_the_json_alone(tmp_path):
    """`nedyn report CHECK.json --out DIR` writes the same pages the run wrote (the models read
    again from the recorded specs, sampled with the recorded samples and seed)."""
    first, again, out = tmp_path / "first", tmp_path / "again", tmp_path / "check.json"
    run = run_check("planar2r", "bolt", *FAST, "--report", str(first), "--json", str(out))
    assert run.returncode == 0, run.stdout + run.stderr
    assert json.loads(out.read_text())["format_version"] == output.FORMAT_VERSION
    rebuilt = subprocess.run([sys.executable, "-m", "nedyn", "report", str(out), "--out", str(again)],
                             capture_output=True, text=True)
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert rebuilt.stdout.strip() == f"report: {again / 'index.html'}"
    assert sorted(p.name for p in first.iterdir()) == sorted(p.name for p in again.iterdir())
    for page in first.glob("*.html"):
        assert (again / page.name).read_text().replace(str(again), str(first)) == page.read_text(), page.name


def test_a_check_reads_each_model_once(tmp_path, monkeypatch, capsys):
    """The cases are built once and handed on: neither the engine processes, nor the verdict,
    nor the report read a model again."""
    import nedyn.loading
    from reference.check import cases

    calls = tmp_path / "loads.txt"
    real = nedyn.loading.load

    def counted(spec, base=None):
        with open(calls, "a") as f:          # the forked engine processes append here too
            f.write(f"{spec}:{base}\n")
        return real(spec, base=base)

    monkeypatch.setattr(cases.nedyn, "load", counted)
    monkeypatch.setattr(nedyn, "load", counted)
    status = main(["check", "ur5", "planar2r", "solo@floating", *FAST, "--report", str(tmp_path / "report")])
    capsys.readouterr()
    assert status == 0
    assert sorted(calls.read_text().split()) == ["planar2r:None", "solo:floating", "ur5:None"]


def test_a_model_whose_answers_overflow_fails_instead_of_agreeing(tmp_path):
    """Masses of 1e308 overflow every engine and nedyn: a nan error is never an agreement,
    and a nan from nedyn fails the gate whatever the engines say."""
    from robot_texts import BRANCHY

    path = tmp_path / "huge.urdf"
    path.write_text(BRANCHY.replace('<mass value="2.0"/>', '<mass value="1e308"/>'))
    out = tmp_path / "huge.json"
    run = run_check(str(path), "--samples", "2", "--json", str(out))
    assert run.returncode == 1 and "RuntimeWarning" not in run.stderr
    records = json.loads(out.read_text())["records"]
    for r in records:
        if r["max_rel_err"] is not None and r["max_rel_err"] != r["max_rel_err"]:        # nan
            assert r["status"] in ("nedyn-fails", "engine-outlier") and "is not finite" in r["cause"], r
    failed = [r for r in records if r["status"] == "nedyn-fails"]
    assert any(r["cause"].startswith("nedyn's answer is not finite") for r in failed)


def test_report_escapes_the_text_of_files_and_causes(tmp_path):
    """A cause quotes '<inertial>' and a link may be named like markup: the report shows
    both as text and never runs them."""
    from robot_texts import BRANCHY

    hostile = "&lt;img src=x onerror=alert(1)&gt;"            # the link's name is <img src=x onerror=alert(1)>
    path = tmp_path / "branchy.urdf"
    path.write_text(BRANCHY.replace('"tool"', f'"{hostile}"'))
    report = tmp_path / "report"
    run = run_check(str(path), "--engines", "pybullet,pinocchio", "--samples", "2", "--report", str(report))
    assert run.returncode == 0, run.stdout + run.stderr
    page = (report / "model-branchy.html").read_text()
    assert "(no &lt;inertial&gt;) 1 kg" in page and "&lt;img src=x onerror=alert(1)&gt;" in page
    assert "<img src=x" not in page and "<inertial>" not in page
