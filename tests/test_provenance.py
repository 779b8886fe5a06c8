"""reflexlib.study.provenance: the commit that ran, and a tree dirty only when code differs (results/
are outputs)."""
import subprocess

import pytest

from reflexlib.study.provenance import git_state, manifest


def git(repo, *args):
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True,
                          text=True).stdout.strip()


@pytest.fixture
def repo(tmp_path):
    """A repository with one code commit, then a commit that only touches results/."""
    git(tmp_path, "init", "-q")
    git(tmp_path, "config", "user.email", "t@example.org")
    git(tmp_path, "config", "user.name", "t")
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "code.py").write_text("x = 1\n")
    (tmp_path / "results" / "normal").mkdir(parents=True)
    (tmp_path / "results" / "normal" / "checkpoint.json").write_text("{}\n")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-q", "-m", "code")
    code = git(tmp_path, "rev-parse", "HEAD")
    (tmp_path / "results" / "normal" / "checkpoint.json").write_text('{"g": 1}\n')
    git(tmp_path, "commit", "-q", "-am", "study progress")
    return tmp_path, code, git(tmp_path, "rev-parse", "HEAD")


def test_commit_is_head_and_code_commit_skips_results_commits(repo):
    path, code, head = repo
    st = git_state(path / "pkg")            # from a subfolder, as the installed package does
    assert st["commit"] == head
    assert st["code_commit"] == code
    assert st["dirty"] is False and st["dirty_files"] == []


def test_changed_results_are_not_dirty(repo):
    path, _, _ = repo
    (path / "results" / "normal" / "checkpoint.json").write_text('{"g": 2}\n')   # tracked, changed
    (path / "untracked.txt").write_text("new\n")                                 # untracked
    assert git_state(path)["dirty"] is False


def test_changed_code_is_dirty(repo):
    path, _, _ = repo
    (path / "pkg" / "code.py").write_text("x = 2\n")
    st = git_state(path / "pkg")
    assert st["dirty"] is True
    assert st["dirty_files"] == ["pkg/code.py"]
    git(path, "add", "pkg/code.py")                                              # staged counts too
    assert git_state(path)["dirty"] is True


def test_outside_git(tmp_path):
    assert git_state(tmp_path) == {"commit": None, "code_commit": None, "dirty": None,
                                   "dirty_files": None}


def test_manifest_records_both_commits_when_the_run_began_elsewhere(repo):
    path, code, head = repo
    m = manifest({"run": ["normal"]}, {"job": 1.0}, repo=path, started_commit=code)
    assert m["commit"] == head and m["started_commit"] == code and m["dirty"] is False
    assert m["started_commit_in_history"] is True
    gone = manifest({}, repo=path, started_commit="0" * 40)          # e.g. amended away since
    assert gone["started_commit_in_history"] is False
    assert "started_commit" not in manifest({}, repo=path, started_commit=head)
