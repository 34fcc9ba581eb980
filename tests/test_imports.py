"""Importing this project changes nothing global: numba's configuration and every module
global (and every class attribute) of the other packages loaded stay as they were. What
numba needs is made by an explicit call (roleswitch_robot.compile_setup.set_up)."""
from __future__ import annotations

import json
import subprocess
import sys

_OURS = ("roleswitch_robot", "roleswitch_sim", "roleswitch_msgs")

_IMPORT_ALL = r'''
import importlib, pkgutil, sys
def ours():
    names = []
    for top in ("roleswitch_robot", "roleswitch_sim"):
        pkg = importlib.import_module(top)
        names.append(top)
        names += [m.name for m in pkgutil.walk_packages(pkg.__path__, top + ".") if not m.name.endswith("__main__")]
    return names
'''

_LIST = _IMPORT_ALL + r'''
for name in ours():
    importlib.import_module(name)
print("\n".join(n for n in sys.modules if not n.startswith(("roleswitch_", "__main__", "__mp_main__"))))
'''

_CHECK = _IMPORT_ALL + r'''
import json
others = sys.argv[1:]
for name in others:
    try:
        importlib.import_module(name)
    except Exception:
        pass
import numba
# the libraries' own lazy set-up, done before the first look (it happens at their first use, by anyone)
import concurrent.futures, numba.core.entrypoints
concurrent.futures.ProcessPoolExecutor        # binds the lazily imported class
numba.core.entrypoints.init_all()             # numba's extensions, initialised at its first decoration

def snapshot():
    conf = {k: repr(getattr(numba.config, k)) for k in dir(numba.config) if k.isupper()}
    globs = {}
    for name, m in list(sys.modules.items()):
        if m is None or name.startswith(("roleswitch_", "__main__", "__mp_main__")):
            continue
        d = getattr(m, "__dict__", None)
        if not isinstance(d, dict):
            continue
        globs[name] = {k: id(v) for k, v in list(d.items()) if not k.startswith("__")}
        for k, v in list(d.items()):
            if isinstance(v, type) and getattr(v, "__module__", None) == name:
                globs[name + "." + k] = {a: id(b) for a, b in list(vars(v).items()) if not a.startswith("__")}
    return conf, globs

conf0, globs0 = snapshot()
for name in ours():
    importlib.import_module(name)
conf1, globs1 = snapshot()
changed = sorted(k for k in conf0 if conf0[k] != conf1.get(k))
moved = sorted(f"{m}.{k}" for m in globs0 if m in globs1 for k in set(globs0[m]) | set(globs1[m])
               if globs0[m].get(k) != globs1[m].get(k))
print(json.dumps({"config": changed, "globals": moved}))
'''


def test_importing_every_module_changes_nothing_global(tmp_path):
    listed = subprocess.run([sys.executable, "-c", _LIST], capture_output=True, text=True, timeout=300)
    assert listed.returncode == 0, listed.stderr[-2000:]
    others = listed.stdout.split()          # every other module they load, imported first in the check
    assert "numba" in others and "numpy" in others
    checked = subprocess.run([sys.executable, "-c", _CHECK, *others], capture_output=True, text=True, timeout=300)
    assert checked.returncode == 0, checked.stderr[-2000:]
    found = json.loads(checked.stdout.strip().splitlines()[-1])
    assert found["config"] == [], f"numba.config changed by importing: {found['config']}"
    assert found["globals"] == [], f"other packages' globals changed by importing: {found['globals'][:20]}"


def test_the_compile_set_up_is_what_changes_numba(tmp_path):
    """The set-up, not an import, switches on the cache and the inliner change, and puts
    numba's configuration back as it found it."""
    code = r'''
import os, numba
from numba.core import inline_closurecall as icc
from roleswitch_robot.core import qlearner  # noqa: F401  (decorates compiled functions)
from roleswitch_robot.core.jit import _uncached
before, inline = numba.config.CACHE_DIR, icc.InlineWorker.inline_function
pending = len(_uncached)
from roleswitch_robot.compile_setup import set_up
from roleswitch_robot import numba_inliner
set_up()
print(pending > 0, len(_uncached) == 0, numba.config.CACHE_DIR == before,
      icc.InlineWorker.inline_function is not inline, numba_inliner.applied())
'''
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                         env={**__import__("os").environ, "NUMBA_CACHE_DIR": str(tmp_path)})
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True"] * 5, out.stdout
