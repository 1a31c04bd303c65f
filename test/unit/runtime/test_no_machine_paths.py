"""No tracked file names a folder of the machine it was written on (issue 27): a user's clone lives
elsewhere, so paths in code, docs and commands are relative to the repository.  Allowed: /tmp and
the system's own folders (/usr, /etc, /proc, /dev, /opt/ros, ...); refused: the roots where a
checkout or a user's files live.  ROS names (/opspace/force_command) do not start with those."""
import re
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
MACHINE_ROOTS = re.compile(r"(?<![\w.~$-])(/(?:work|home|root|Users|mnt|srv|scratch|data|builds|workspace)/[\w.-]+"
                           r"|/opt/(?!ros\b)[\w.-]+|[A-Z]:\\\\Users)")


def _tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True, text=True)
    if out.returncode == 0:
        return [REPO / f for f in out.stdout.split("\0") if f]
    skip = {".git", ".venv", "out", "build", "install", "log", "__pycache__"}   # not a git checkout
    return [p for p in REPO.rglob("*") if p.is_file() and not skip & set(p.relative_to(REPO).parts)]


def machine_paths(text: str) -> list[str]:
    return MACHINE_ROOTS.findall(text)


def test_the_pattern_finds_machine_folders_and_spares_ros_names_and_system_paths():
    assert machine_paths("cd /work/main && run") == ["/work/main"]
    assert machine_paths('open("/home/ana/seeds/x.txt")') == ["/home/ana"]
    assert machine_paths("/opt/_internal/python") == ["/opt/_internal"]
    assert not machine_paths("/opspace/force_command /tmp/x /usr/bin/python3 /opt/ros/jazzy ~/work/x $HOME/x")


def test_no_tracked_file_names_a_folder_of_the_development_machine():
    this = Path(__file__).resolve()
    found = {}
    for path in _tracked():
        if path.resolve() == this or not path.is_file() or path.suffix in (".mcap", ".png", ".pdf"):
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        hits = machine_paths(text)
        if hits:
            found[str(path.relative_to(REPO))] = sorted(set(hits))[:3]
    assert not found, f"absolute paths of a machine in tracked files (use paths relative to the repository): {found}"
