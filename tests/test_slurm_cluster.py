"""The throw-away SLURM cluster's care for the machine (tests/slurm_cluster.py): a cluster of ours
that was killed leaves /etc/slurm/slurm.conf linked to its directory; the next cluster removes
the link and the directory instead of skipping, and a running cluster's link is left alone."""
import socket
import tempfile

import slurm_cluster


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_killed_clusters_link_is_stale_a_running_ones_is_not(tmp_path, monkeypatch):
    base = tmp_path / "reflexlib-slurm-abc123"
    base.mkdir()
    (base / "slurm.conf").write_text("ClusterName=reflexlib\n")
    link = tmp_path / "slurm.conf"
    link.symlink_to(base / "slurm.conf")
    port = free_port()
    assert slurm_cluster._stale_link(link, port)               # nothing listens: killed
    with socket.socket() as s:
        s.bind(("127.0.0.1", port))
        s.listen()
        assert not slurm_cluster._stale_link(link, port)       # its slurmctld still runs
    other = tmp_path / "site.conf"
    other.symlink_to(tmp_path / "site-slurm.conf")              # a machine's own: never ours
    assert not slurm_cluster._ours(other) and not slurm_cluster._stale_link(other, port)

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    slurm_cluster._remove_stale(link)
    assert not link.is_symlink() and not base.exists()
