"""Builds the extension isotet._isotet with the project's CMake (target _isotet) and packages it
with python/isotet/__init__.py. Extra CMake arguments: the CMAKE_ARGS environment variable
(e.g. CMAKE_ARGS=-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)."""
import glob
import os
import shlex
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = os.path.abspath(os.path.join(self.build_temp, "cmake"))
        configure = ["cmake", "-S", ROOT, "-B", build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                     "-DISOTET_BUILD_TESTS=OFF", "-DISOTET_BUILD_BENCH=OFF", "-DISOTET_BUILD_PYTHON=ON",
                     f"-DPython_EXECUTABLE={sys.executable}"] + shlex.split(os.environ.get("CMAKE_ARGS", ""))
        subprocess.check_call(configure)
        subprocess.check_call(["cmake", "--build", build, "--target", "_isotet", "-j", str(os.cpu_count() or 1)])
        built = glob.glob(os.path.join(build, "python", "isotet", "_isotet*.so"))
        if len(built) != 1:
            raise RuntimeError(f"isotet: expected one built extension in {build}/python/isotet, found {built}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)


setup(packages=["isotet"], ext_modules=[Extension("isotet._isotet", sources=[])], cmdclass={"build_ext": CMakeBuild})
