"""Build hook: mypyc compiles fc.accel.COMPILED_MODULES where it can; elsewhere they stay pure Python."""

import logging
import os
import runpy

from setuptools import setup

log = logging.getLogger("quadsitl.setup")


def ext_modules() -> list:
    """mypyc's extensions (optional: a failed C build installs the Python source instead); none with
    QUADSITL_PURE=1 or without mypyc."""
    accel = runpy.run_path(os.path.join("fc", "accel.py"))
    if os.environ.get(accel["PURE_ENV"], "") not in ("", "0"):
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        log.warning("mypyc not found: the cores stay pure Python")
        return []
    paths = [m.replace(".", "/") + ".py" for m in accel["COMPILED_MODULES"]]
    exts = mypycify(["--ignore-missing-imports", "--follow-imports=silent", *paths], group_name=accel["GROUP"])
    for ext in exts:
        ext.optional = True
    return exts


setup(ext_modules=ext_modules())
