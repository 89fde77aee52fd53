"""The harness as a CI tool under hostile input (issue 13): models that collide by name,
broken baselines, outputs that cannot be written, reports replaced whole, interruptions,
engine processes that outlive their parent or their answer, faults that must show."""

import json
import os
import re
import signal
import stat
import subprocess
import sys
import time

import pytest

import fault_engines
import reference
from nedyn.cli import main
from robot_texts import BRANCHY

FAST = ["--engines", "pinocchio", "--samples", "2"]
SUPPORT = os.path.dirname(fault_engines.__file__)


def check(capsys, *argv) -> tuple:
    """(exit status, stdout, stderr) of `nedyn check ARGV` in this process."""
    status = main(["check", *argv])
    out = capsys.readouterr()
    return status, out.out, out.err


def one_line_error(status, err, *fragments) -> bool:
    return status == 2 and err.count("\n") == 1 and "Traceback" not in err and all(f in err for f in fragments)


# -- 2. models keyed by a unique label --------------------------------------------------


def test_two_files_with_one_robot_name_keep_apart(tmp_path, capsys):
    for side, mass in (("left", "2.0"), ("right", "3.0")):
        (tmp_path / side).mkdir()
        (tmp_path / side / "arm.urdf").write_text(BRANCHY.replace('<mass value="2.0"/>', f'<mass value="{mass}"/>'))
    out = tmp_path / "check.json"
    status, stdout, _ = check(capsys, str(tmp_path / "left" / "arm.urdf"), str(tmp_path / "right" / "arm.urdf"),
                              *FAST, "--json", str(out), "--report", str(tmp_path / "report"))
    assert status == 0, stdout
    doc = json.loads(out.read_text())
    assert sorted(doc["models"]) == ["branchy (left/arm.urdf)", "branchy (right/arm.urdf)"]
    assert doc["models"]["branchy (left/arm.urdf)"]["card"]["file"] == str(tmp_path / "left" / "arm.urdf")
    assert len({r["model"] for r in doc["records"]}) == 2
    pages = sorted(p.name for p in (tmp_path / "report").glob("model-*.html"))
    assert pages == ["model-branchy__left_arm.urdf_.html", "model-branchy__right_arm.urdf_.html"]


def test_a_model_or_an_engine_given_twice_is_refused(tmp_path, capsys):
    (tmp_path / "arm.urdf").write_text(BRANCHY)
    status, _, err = check(capsys, str(tmp_path / "arm.urdf"), str(tmp_path / "." / "arm.urdf"), *FAST)
    assert one_line_error(status, err, "is given twice")
    assert one_line_error(*check(capsys, "ur5", "ur5", *FAST)[::2], "model 'ur5' is given twice")
    assert one_line_error(*check(capsys, "ur5", "--engines", "rtb,rtb")[::2], "engine 'rtb' is given twice")
    assert one_line_error(*check(capsys, "ur5", "--engines", "")[::2], "--engines ''", "an empty engine name")


# -- 3. baselines -----------------------------------------------------------------------


@pytest.mark.parametrize("content,message", [
    (b'{"records": {"ur5/pinocchio/native/gravity": {"status": "agr', "not JSON"),
    (b"\x89PNG\r\n\x1a\n\x00\x00", "not text"),
    (b'[1, 2, 3]', "no 'records' table"),
    (b'{"records": {"k": {"status": "fine", "max_rel_err": 0, "budget": 1}}}', "status 'fine'"),
    (b'{"records": {"k": {"status": "agree", "max_rel_err": "small", "budget": 1}}}', "max_rel_err 'small'"),
    (b'{"format_version": 99, "records": {}}', "format_version 99"),
])
def test_a_broken_baseline_is_refused_before_any_work(tmp_path, capsys, content, message):
    baseline, out = tmp_path / "baseline.json", tmp_path / "check.json"
    baseline.write_bytes(content)
    status, _, err = check(capsys, "ur5", *FAST, "--baseline", str(baseline), "--json", str(out))
    assert one_line_error(status, err, f"--baseline {baseline}", message)
    assert not out.exists()                         # refused before the run


def test_a_baseline_says_what_matched_what_is_new_what_vanished_and_what_changed(tmp_path, capsys):
    model = tmp_path / "arm.urdf"
    model.write_text(BRANCHY)
    baseline = tmp_path / "baseline.json"
    status, out, _ = check(capsys, str(model), *FAST, "--baseline", str(baseline), "--update-baseline")
    assert status == 0
    n = int(re.search(r"(\d+) comparisons", out).group(1))         # every record, each in the baseline
    assert oct(stat.S_IMODE(baseline.stat().st_mode)) == oct(0o666 & ~_umask())     # the user's umask
    doc = json.loads(baseline.read_text())
    assert doc["models"]["branchy"]["sha256"] and doc["versions"]["pinocchio"]
    status, out, _ = check(capsys, str(model), *FAST, "--baseline", str(baseline))
    assert status == 0 and f"baseline: {n} records matched, 0 new, 0 vanished" in out
    # a record that vanished, a version that changed, a model file that changed
    doc["records"]["branchy/pinocchio/native/lost_quantity"] = {"status": "agree", "max_rel_err": 0.0, "budget": 1e-12}
    doc["versions"]["pinocchio"] = "0.0.1"
    baseline.write_text(json.dumps(doc))
    model.write_text(BRANCHY.replace("<robot", "<!-- edited -->\n<robot"))
    status, out, _ = check(capsys, str(model), *FAST, "--baseline", str(baseline))
    assert status == 1
    assert f"{n} records matched, 0 new, 1 vanished" in out
    assert "regressed: branchy/pinocchio/native/lost_quantity: vanished (it was agree in the baseline)" in out
    assert "baseline: pinocchio 0.0.1 -> " in out
    assert f"baseline: model branchy changed since the baseline (file {model}, sha256 " in out
    # a baseline made from other models matches nothing: that is no pass
    status, out, _ = check(capsys, "planar2r", *FAST, "--baseline", str(baseline))
    assert status == 1 and re.search(r"0 records matched, [1-9]\d* new", out) and "1 baseline models not checked" in out
    assert "regressed: the baseline matches no record of this run" in out


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# -- 4. output paths checked before any work ------------------------------------------------


@pytest.mark.parametrize("argv,message", [
    (["--json", "/sys/check.json"], "--json /sys/check.json: cannot write in /sys"),
    (["--json", "{tmp}"], "is a folder, not a file"),
    (["--report", "/sys/nedyn-report"], "--report /sys/nedyn-report: cannot write in /sys"),
    (["--report", "{tmp}/file.txt"], "is a file, not a folder"),
    (["--report", "{tmp}"], "is not a nedyn report"),
    (["--baseline", "/proc/baseline.json", "--update-baseline"], "--baseline /proc/baseline.json: cannot write"),
])
def test_outputs_that_cannot_be_written_are_refused_before_any_work(tmp_path, capsys, argv, message):
    (tmp_path / "file.txt").write_text("a user's file")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    status, out, err = check(capsys, "ur5", *FAST, *argv)
    assert one_line_error(status, err, message.replace("{tmp}", str(tmp_path))) and out == ""
    assert (tmp_path / "file.txt").read_text() == "a user's file"


def test_json_into_a_missing_folder_makes_it(tmp_path, capsys):
    out = tmp_path / "new" / "deeper" / "check.json"
    assert check(capsys, "planar2r", *FAST, "--json", str(out))[0] == 0 and out.exists()


def test_report_out_of_nedyn_report_is_checked_before_reading(tmp_path, capsys):
    assert main(["report", str(tmp_path / "missing.json"), "--out", "/sys/nedyn-report"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out /sys/nedyn-report: cannot write in /sys" in err


# -- 5. reports replaced whole ----------------------------------------------------------------


def test_a_report_is_replaced_whole_never_mixed_nor_stale(tmp_path, capsys, monkeypatch):
    report = tmp_path / "report"
    assert check(capsys, "planar2r", "ur5", *FAST, "--report", str(report))[0] == 0
    assert (report / "model-ur5.html").exists() and (report / ".nedyn-report").exists()
    mode = stat.S_IMODE((report / "index.html").stat().st_mode)
    assert mode == 0o666 & ~_umask() and stat.S_IMODE(report.stat().st_mode) == 0o777 & ~_umask()
    before = {p.name: p.read_bytes() for p in report.iterdir()}
    # interrupted half way through the pages: the old report stays as it was, no temporary folder
    from reference.check import report as report_module
    real = report_module._write

    def interrupted(folder, name, text):
        if name.startswith("model-"):
            raise KeyboardInterrupt
        real(folder, name, text)

    monkeypatch.setattr(report_module, "_write", interrupted)
    assert check(capsys, "planar2r", *FAST, "--report", str(report))[0] == 130
    assert {p.name: p.read_bytes() for p in report.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    monkeypatch.undo()
    # a run of fewer models leaves no stale page of the other ones
    assert check(capsys, "planar2r", *FAST, "--report", str(report))[0] == 0
    assert not (report / "model-ur5.html").exists() and (report / "model-planar2r.html").exists()


def test_the_page_command_reruns_the_model_as_the_run_did(tmp_path, capsys):
    (tmp_path / "arm.urdf").write_text(BRANCHY)
    report = tmp_path / "report"
    assert check(capsys, str(tmp_path / "arm.urdf"), "--engines", "pinocchio,mujoco", "--mode", "native",
                 "--samples", "2", "--report", str(report))[0] == 0
    page = (report / "model-branchy.html").read_text()
    expected = (f"nedyn check {tmp_path / 'arm.urdf'} --engines pinocchio,mujoco --mode native --samples 2 "
                f"--seed 0 --report {report}-branchy")
    assert expected in page


# -- 6. processes ended with the run --------------------------------------------------------


def _spawn(tmp_path, fault: str, *argv):
    pidfile = tmp_path / "pids.txt"
    # SIGINT as a terminal's Ctrl-C finds it: a test run started in the background of a
    # non-interactive shell (nohup ... &) has SIGINT ignored, and its children inherit that
    process = subprocess.Popen([sys.executable, os.path.join(SUPPORT, "fault_engines.py"), fault, str(pidfile), "--",
                                "ur5", "--engines", "fault", "--samples", "2", *argv],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not (pidfile.exists() and pidfile.read_text().strip()):
        assert time.monotonic() < deadline and process.poll() is None, process.communicate()
        time.sleep(0.05)
    return process, [int(p) for p in pidfile.read_text().split()]


def _gone(pid: int, within: float = 10.0) -> bool:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
            with open(f"/proc/{pid}/stat") as f:        # a zombie has exited
                if f.read().split(")")[-1].split()[0] == "Z":
                    return True
        except (ProcessLookupError, FileNotFoundError):
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("how,code,word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_ctrl_c_or_sigterm_ends_the_run_and_its_engines_in_one_line(tmp_path, how, code, word):
    process, children = _spawn(tmp_path, "hang")
    process.send_signal(how)
    out, err = process.communicate(timeout=30)
    assert process.returncode == code, err
    assert err.count("\n") == 1 and f"nedyn: {word}" in err and "Traceback" not in err
    assert all(_gone(pid) for pid in children)


def test_engine_processes_die_with_a_killed_parent(tmp_path):
    process, children = _spawn(tmp_path, "hang")
    process.kill()
    process.wait(timeout=30)
    assert all(_gone(pid) for pid in children)


def test_a_process_that_leaves_a_thread_behind_does_not_hold_the_run(tmp_path):
    started = time.monotonic()
    process, children = _spawn(tmp_path, "thread", "--timeout", "30")
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, out + err
    assert time.monotonic() - started < 25          # the process is killed 2 s after it answered
    assert all(_gone(pid) for pid in children)


# -- 7. faults shown, and --strict -------------------------------------------------------------


def test_a_hung_engine_is_listed_and_strict_fails_the_gate(tmp_path):
    for strict, code in (([], 0), (["--strict"], 1)):
        process, _ = _spawn(tmp_path, "hang", "--timeout", "2", *strict)
        out, err = process.communicate(timeout=60)
        assert process.returncode == code, out + err
        assert "engine faults: 1 (their records are unsupported; " in out
        assert "    fault on ur5: the fault process did not finish within 2 s on ur5" in out


# -- 10. the smaller ones of the harness ------------------------------------------------------


def test_closest_to_its_budget_is_chosen_among_the_records_that_agree():
    from reference.check.compare import Record
    from reference.check.output import summary
    from reference.check.run import ModelResult

    records = [Record("arm", "pybullet", "native", "gravity", max_rel_err=0.2, budget=1e-9, status="engine-outlier",
                      cause="PyBullet gives link 'tool' 1 kg"),
               Record("arm", "pinocchio", "native", "gravity", max_rel_err=3e-14, budget=1e-12)]
    text = summary([ModelResult("arm", records, [], {})])
    assert "closest to its budget: arm/pinocchio/native/gravity 3.00e-14 (budget 1e-12)" in text


def test_engines_read_what_nedyn_tolerates_before_the_declaration_and_after_the_end(tmp_path, capsys):
    """Blank lines before <?xml ...?> and NUL bytes at the end: nedyn reads them with a lint
    warning, and so must the engines' stripped copies (the engines themselves read past them)."""
    (tmp_path / "blank.urdf").write_text("\n\n  " + BRANCHY)          # BRANCHY starts with <?xml ...?>
    (tmp_path / "nul.urdf").write_bytes(BRANCHY.encode() + b"\0\0")
    out = tmp_path / "check.json"
    status, stdout, _ = check(capsys, str(tmp_path / "blank.urdf"), str(tmp_path / "nul.urdf"), "--engines",
                              "pinocchio,mujoco,pybullet", "--mode", "native", "--samples", "2", "--json", str(out))
    assert status == 0 and "engine faults" not in stdout, stdout
    doc = json.loads(out.read_text())
    answered = [r for r in doc["records"] if r["engine"] in ("mujoco", "pybullet")
                and r["quantity"] in reference.engine(r["engine"]).quantities
                and "undefined" not in (r["evidence"] or {})]          # the model defines it (a Lambda needs 6 joints)
    assert answered and {r["status"] for r in answered} <= {"agree", "engine-outlier"}
    assert all(any("read without" in m for m in model["lint"]) for model in doc["models"].values())


def test_a_report_rebuilt_in_place_keeps_the_json_it_was_built_from(tmp_path, capsys):
    report = tmp_path / "report"
    assert check(capsys, "planar2r", *FAST, "--report", str(report), "--json", str(report / "check.json"))[0] == 0
    text = (report / "check.json").read_text()
    assert main(["report", str(report / "check.json"), "--out", str(report)]) == 0
    capsys.readouterr()
    assert (report / "check.json").read_text() == text and (report / "index.html").exists()
