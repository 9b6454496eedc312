"""The build of ppsfda-derive; its metadata is in ``pyproject.toml`` beside this file.

Its two import packages are folders at the repository's top, two levels up: ``derive/``
(imported as ``ppsfda_derive``) and ``tools/`` (``ppsfda_tools``).  Setuptools leaves
files outside the project's folder out of an sdist, so this sdist copies the files the
wheel ships from those folders into its own ``derive/`` and ``tools/``, and a build from
the unpacked sdist takes those copies: the sdist builds alone
(``tests/packaging/test_runtime_alone.py``).
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from setuptools import setup
from setuptools.command.sdist import sdist

HERE = Path(__file__).resolve().parent
#: the import package -> its folder at the repository's top (pyproject.toml's
#: [tool.ppsfda-derive.folders])
FOLDERS: dict[str, str] = tomllib.loads((HERE / "pyproject.toml").read_text())["tool"]["ppsfda-derive"]["folders"]
#: where those folders are from this file in the repository
REPOSITORY = Path("..") / ".."


def folder_of(package: str) -> str:
    """The source folder of ``package``, relative to this file: the sdist's own copy when
    building from an unpacked sdist, the repository's folder otherwise."""
    folder = FOLDERS[package]
    return folder if (HERE / folder).is_dir() else str(REPOSITORY / folder)


class SdistWithSources(sdist):
    """``sdist`` that also ships the packages' files (sources and package data) under the
    folders' own names, where :func:`folder_of` finds them."""

    def make_release_tree(self, base_dir: str, files: list[str]) -> None:
        super().make_release_tree(base_dir, files)
        build_py = self.get_finalized_command("build_py")
        for package, folder in FOLDERS.items():
            source = Path(folder_of(package))
            shipped = [Path(f) for f in build_py.get_source_files() if Path(f).is_relative_to(source)]
            shipped += [
                Path(src)
                for pkg, src_dir, _, names in build_py.data_files
                if pkg.split(".")[0] == package
                for src in (os.path.join(src_dir, n) for n in names)
            ]
            for path in sorted(set(shipped)):
                target = Path(base_dir) / folder / path.relative_to(source)
                self.mkpath(str(target.parent))
                self.copy_file(str(path), str(target))


setup(package_dir={package: folder_of(package) for package in FOLDERS}, cmdclass={"sdist": SdistWithSources})
