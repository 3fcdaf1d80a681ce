"""Build hook: mypyc compiles fc.platform.accel.COMPILED_MODULES where it can (elsewhere they stay pure Python),
and the build records what it compiled from (fc.platform.accel.manifest) beside the extensions."""

import json
import logging
import os
import runpy

from setuptools import setup
from setuptools.command.build_ext import build_ext

log = logging.getLogger("quadsitl.setup")
ACCEL = runpy.run_path(os.path.join("fc", "platform", "accel.py"))  # on its own: it imports nothing of the project
MANIFEST = {}  # the sources mypyc reads, hashed when it reads them (ext_modules)


def _remove_extensions(why: str) -> None:
    """Take compiled cores out of the source tree (an earlier editable build), so the Python source runs."""
    for path in [*ACCEL["extension_files"](), ACCEL["MANIFEST"]]:
        if path.exists():
            log.warning("removing %s (%s)", path, why)
            path.unlink()


class AllOrNothing(build_ext):
    """Builds the group's extensions and writes the manifest, or none: without its shared library the modules
    would not import."""

    def run(self) -> None:
        try:
            super().run()
        except Exception as exc:  # CompileError, LinkError, a missing compiler, ...
            log.warning("compiling the cores failed, they stay pure Python: %s", exc)
            for ext in self.extensions:
                for path in (self.get_ext_fullpath(ext.name), self.get_ext_filename(ext.name)):
                    if os.path.exists(path):
                        os.remove(path)
            self.extensions = []
            _remove_extensions("not rebuilt")
            return
        if self.extensions and MANIFEST:
            where = ACCEL["MANIFEST"] if self.inplace else os.path.join(self.build_lib, "fc", "platform",
                                                                       ACCEL["MANIFEST"].name)
            with open(where, "w", encoding="utf-8") as f:
                json.dump(MANIFEST, f, indent=1, sort_keys=True)


def ext_modules() -> list:
    """mypyc's extensions; none with QUADSITL_PURE=1, without mypyc, or if mypy rejects the sources."""
    if ACCEL["pure_requested"]():
        _remove_extensions(f"{ACCEL['PURE_ENV']}=1")
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        log.warning("mypyc not found: the cores stay pure Python")
        return []
    MANIFEST.update(ACCEL["manifest"]())
    paths = [m.replace(".", "/") + ".py" for m in ACCEL["COMPILED_MODULES"]]
    try:
        return mypycify(["--ignore-missing-imports", "--follow-imports=silent", *paths], group_name=ACCEL["GROUP"])
    except (Exception, SystemExit) as exc:  # mypy's type errors end in sys.exit(1)
        log.warning("mypyc refused the cores (%r), they stay pure Python", exc)
        _remove_extensions("not rebuilt")
        return []


setup(ext_modules=ext_modules(), cmdclass={"build_ext": AllOrNothing})
