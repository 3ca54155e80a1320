# Copyright 2026 Chariot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Install script of the chariot ament_python package (colcon build / pip install)."""

from concurrent.futures import ThreadPoolExecutor
import configparser
from glob import glob
import os
import sys

from setuptools import find_packages, setup
from setuptools.command.build_ext import build_ext

PACKAGE_NAME = 'chariot'
HERE = os.path.dirname(os.path.abspath(__file__))

# Every executable of the package, in one place: installed into lib/chariot (ros2 run chariot
# NAME, see setup.cfg) by colcon, and into the venv's bin/ by pip.
CONSOLE_SCRIPTS = [
    'chariot-scenario = chariot_sim.scenario:main',
    'chariot-paper = chariot_sim.paper:main',
    'chariot-sweep = chariot_sim.sweep:main',
    'gait_node = chariot_ros.gait_node:main',
    'chariot-run = chariot_ros.run:main',
    'hw_bridge = chariot_ros.bridge_node:main',
    'chariot-hil = chariot_ros.hil_node:main',
    'sim_node = chariot_ros.sim_node:main',
    'chariot-urdf = chariot_model.urdf:main',
]


def _files(pattern):
    """Return the regular files matching a glob pattern, sorted (relative to this dir)."""
    return sorted(p for p in glob(pattern) if os.path.isfile(p))


def compiled_modules():
    """Return the module files of setup.cfg's ``[chariot.compiled]`` list."""
    parser = configparser.ConfigParser()
    parser.read(os.path.join(HERE, 'setup.cfg'), encoding='utf-8')
    return parser.get('chariot.compiled', 'modules').split()


# The commands that build extensions; the others (egg_info, dist_info, --name, colcon's
# --dry-run look-up of the package) need no mypyc run, which costs some 12 s of CPU.
BUILD_COMMANDS = {'build', 'build_ext', 'install', 'bdist', 'bdist_wheel', 'bdist_egg'}


def ext_modules():
    """
    Return the mypyc extensions of the control cycle's modules, or none.

    None with ``CHARIOT_PURE_PYTHON`` set (not 0), without mypyc, for an in-place (develop /
    editable, colcon --symlink-install) install, where a compiled module would shadow its
    edited source, and for a command that builds nothing (metadata: egg_info, dist_info).
    """
    if os.environ.get('CHARIOT_PURE_PYTHON', '0') != '0':
        return []
    commands = set(sys.argv[1:])
    if {'develop', 'editable_wheel'} & commands or not BUILD_COMMANDS & commands:
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        return []
    # one C file per module (multi_file), so that ParallelBuildExt compiles them side by side
    return mypycify(compiled_modules(), opt_level='3', multi_file=True)


class ParallelBuildExt(build_ext):
    """
    build_ext compiling each extension's C files in parallel, one job per processor.

    mypyc puts the whole control cycle into one extension of 17 C files, and build_ext's own
    ``--parallel`` only runs extensions side by side: this halves the compile on two cores.
    The first file is compiled alone, so that the object directory exists before the others.
    """

    def build_extension(self, ext):
        """Build ``ext`` with the compiler's ``compile`` spread over a thread pool."""
        compile_sources = self.compiler.compile

        def compile_parallel(sources, *args, **kwargs):
            objects = compile_sources(sources[:1], *args, **kwargs)
            with ThreadPoolExecutor(os.cpu_count() or 1) as pool:
                for part in pool.map(lambda s: compile_sources([s], *args, **kwargs),
                                     sources[1:]):
                    objects.extend(part)
            return objects

        self.compiler.compile = compile_parallel
        try:
            super().build_extension(ext)
        finally:
            del self.compiler.compile


DATA_FILES = [
    ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
    ('share/' + PACKAGE_NAME, ['package.xml']),
    ('share/' + PACKAGE_NAME + '/config', _files('config/*')),
    ('share/' + PACKAGE_NAME + '/launch', _files('launch/*.py')),
]
if _files('urdf/*'):
    DATA_FILES.append(('share/' + PACKAGE_NAME + '/urdf', _files('urdf/*')))

setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    # every top-level package (chariot_gait, chariot_hw, chariot_sim, ...), never the tests
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=DATA_FILES,
    ext_modules=ext_modules(),
    cmdclass={'build_ext': ParallelBuildExt},
    install_requires=['setuptools'],
    # chariot-sweep --ray: run campaigns on a Ray cluster (pip install "chariot[ray]")
    extras_require={'ray': ['ray==2.60.0']},
    zip_safe=False,      # the compiled modules are shared libraries
    maintainer='Chariot contributors',
    maintainer_email='chariot@example.com',
    description='Free gait for the leg-wheel hybrid robot Chariot 3 (ROS 2 Jazzy).',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': CONSOLE_SCRIPTS,
    },
)
