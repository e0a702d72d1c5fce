"""``calib batch`` with a campaign file: a group is the joint fit ``calib fit`` makes; bad files
are refused with one line naming the key, before anything is written."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest
from smacal_testing import EXAMPLES

from calib.batch import BatchSettings, run_batch
from calib.cleaning_stage import CleaningChoice
from calib.cli import main

FAST = CleaningChoice(enabled=True, sensitivity=False)  # the refits add nothing to these checks
# the same fit by two paths in one process: only the floating-point order could differ
SAME_FIT_RTOL = 1e-9
NFEV = 40  # a short fit: the comparison needs equal arithmetic, not a converged optimum


@pytest.fixture()
def root(tmp_path: Path) -> Path:
    """Two blocked-wire sessions (one warmer lab), one bias-spring session, one spare."""
    root = tmp_path / "campaign"
    shutil.copytree(EXAMPLES / "wire-blocked", root / "day1" / "blocked")
    shutil.copytree(EXAMPLES / "wire-blocked", root / "day2" / "blocked")
    manifest = root / "day2" / "blocked" / "session.yaml"
    text = manifest.read_text().replace("ambient_c: 23.0", "ambient_c: 25.0")
    manifest.write_text(text.replace("session: wire-blocked", "session: wire-blocked-warm"))
    shutil.copytree(EXAMPLES / "wire-bias-spring", root / "spring")
    shutil.copytree(EXAMPLES / "wire-blocked", root / "spare")
    return root


def write_campaign(root: Path, text: str) -> Path:
    path = root / "campaign.yaml"
    path.write_text(text)
    return path


GROUP = f"""
groups:
  blocked-pair:
    sessions: [day1/blocked, day2/blocked]
    validate: [spring]
    per_session: [ambient_c]
    free: [As, Af, CA]
    max_nfev: {NFEV}
"""


def test_a_group_is_the_joint_fit_of_calib_fit_and_the_others_fit_alone(root, tmp_path):
    write_campaign(root, GROUP)
    out = tmp_path / "out"
    summary = run_batch(root, out, settings=BatchSettings(cleaning=FAST))
    names = [e.row.session for e in summary.entries]
    assert names == ["blocked-pair", "spare", "spring"]  # the group where its first session is
    direct_out = tmp_path / "direct"
    argv = ["fit", str(root / "day1/blocked"), str(root / "day2/blocked"), "--validate",
            str(root / "spring"), "--per-session", "ambient_c", "--free", "As,Af,CA",
            "--max-nfev", str(NFEV), "--no-sensitivity", "--out", str(direct_out)]  # fmt: skip
    main(argv)
    batch = json.loads((out / "blocked-pair" / "fit.json").read_text())
    direct = json.loads((direct_out / "fit.json").read_text())
    assert set(batch["parameters"]) == set(direct["parameters"])
    for name, p in direct["parameters"].items():
        assert batch["parameters"][name]["value"] == pytest.approx(p["value"], rel=SAME_FIT_RTOL)
    assert batch["sessions"].keys() == direct["sessions"].keys()
    assert batch["validation"].keys() == direct["validation"].keys()
    db = sqlite3.connect(out / "catalog.sqlite")
    members = db.execute(
        "SELECT m.session, m.label, m.role FROM members m JOIN fits f USING (fit_id) "
        "WHERE f.session = 'blocked-pair' ORDER BY m.rowid"
    ).fetchall()
    assert members == [("day1/blocked", "wire-blocked", "fitted"),
                       ("day2/blocked", "wire-blocked-warm", "fitted"),
                       ("spring", "wire-bias-spring", "held_out")]  # fmt: skip
    kinds = dict(db.execute("SELECT session, kind FROM fits").fetchall())
    assert kinds == {"blocked-pair": "group", "spare": "session", "spring": "session"}
    again = run_batch(root, out, settings=BatchSettings(cleaning=FAST))
    assert again.skipped == 3  # the group's key: its sessions' files and its settings


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("groups:\n  g:\n    sessions: [day1/blocked, nowhere]\n",
         "groups.g.sessions[1]: unknown session 'nowhere'"),
        ("groups:\n  g:\n    sessions: [day1/blocked]\n  h:\n    sessions: [spare, day1/blocked]\n",
         "groups.h.sessions: 'day1/blocked' is already in group 'g'"),
        ("groups:\n  g:\n    sessions: [spare]\n    emcee_steps: 100\n",
         "groups.g.emcee_steps: applies only to method emcee"),
        ("groups:\n  g:\n    sessions: [spare]\n    validate: [spare]\n",
         "groups.g.validate: 'spare' is also fitted by this group"),
        ("groups:\n  g:\n    sessions: [spare]\n    free_set: [As]\n",
         "groups.g.free_set: unknown key"),
        ("groups:\n  g:\n    sessions: [spare]\n    free: [As, Bogus]\n",
         "groups.g.free: "),
        ("groups:\n  g:\n    sessions: [spare]\n    per_session: [humidity]\n",
         "groups.g.per_session: "),
        ("groups:\n  g:\n    sessions: [spare]\n    method: newton\n",
         "groups.g.method: "),
        ("groups:\n  spare:\n    sessions: [day1/blocked]\n",
         "groups.spare: is also a session's path"),
        ("groups: [a, b]\n", "groups: expected"),
    ],
)  # fmt: skip
def test_a_bad_campaign_file_exits_2_naming_the_key_and_writes_nothing(
    root, tmp_path, capsys, text, message
):
    path = write_campaign(root, text)
    out = tmp_path / "out"
    assert main(["batch", str(root), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if x.startswith("calib batch: error: ")]
    assert f"{path}: {message}" in line, err
    assert not out.exists()
