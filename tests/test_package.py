import subprocess
import sys

import sketch2pose


def test_every_public_name_resolves():
    for name in sketch2pose.__all__:
        assert getattr(sketch2pose, name) is not None, name


def test_mujoco_imported_first_without_backend_is_explained():
    code = "import os; os.environ.pop('MUJOCO_GL', None); import mujoco; import sketch2pose"
    env = {k: v for k, v in __import__("os").environ.items() if k != "MUJOCO_GL"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode != 0 and "MUJOCO_GL" in r.stderr
