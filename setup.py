"""ament_python package definition of dh_kinematics."""
from glob import glob
import os
import sys

import numpy
from setuptools import Extension, find_packages, setup

package_name = 'dh_kinematics'
# colcon runs this file through a symlink in build/dh_kinematics: sources are found from the
# real checkout
ROOT = os.path.dirname(os.path.realpath(__file__))
NATIVE = os.path.join(ROOT, 'native')

# The compiled kernels: one C++17 extension over the CPython and NumPy C APIs (no other
# native dependency), built by `pip install .` and by colcon (ament_python runs setup.py).
# -ffp-contract=off: no fused multiply-add, so results do not depend on the CPU the build ran
# on (nor on the one it runs on: the four-lane kernels, AVX2 where the CPU has it, do the
# same IEEE operations); no -ffast-math (NaN checks and IEEE results are part of the
# contract). -Wno-psabi: the four-lane values never cross a call (always inlined), so GCC's
# note on their calling convention does not apply.


def ros_include_dirs():
    """Return the include folders of the rcl C API where a ROS 2 prefix has it, else [].

    The stream loop (native/stream_loop.hpp) is compiled where rcl's headers are found (the
    colcon build, pypi or system ROS); rcl itself is not linked, but looked up at run time in
    the librcl rclpy loaded, so the extension imports without ROS too.
    """
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes += [sys.prefix, '/opt/ros/jazzy']
    for prefix in prefixes:
        inc = os.path.join(prefix, 'include')
        if os.path.isfile(os.path.join(inc, 'rcl', 'rcl', 'wait.h')):
            return sorted(os.path.join(inc, d) for d in os.listdir(inc)
                          if os.path.isdir(os.path.join(inc, d, d)))
    return []


ROS_INCLUDE = ros_include_dirs()
native = Extension(
    package_name + '._native',
    sources=sorted(glob(os.path.join(NATIVE, 'bind', '*.cpp'))),
    depends=sorted(glob(os.path.join(NATIVE, '**', '*.hpp'), recursive=True)),
    include_dirs=[NATIVE, numpy.get_include()] + ROS_INCLUDE,
    define_macros=[('DHK_WITH_RCL', '1')] if ROS_INCLUDE else [],
    language='c++',
    extra_compile_args=['-std=c++17', '-O3', '-ffp-contract=off', '-fno-math-errno',
                        '-fvisibility=hidden', '-Wall', '-Wextra', '-Wno-psabi'],
)

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    ext_modules=[native],
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*')),
        # dh-kinematics on the PATH once the workspace is sourced (colcon adds bin/)
        ('bin', ['scripts/dh-kinematics']),
    ],
    install_requires=['setuptools', 'numpy', 'PyYAML'],
    extras_require={'bag': ['rosbags>=0.10'], 'collision': ['coal>=3'], 'view': ['viser>=1.0'],
                    'xacro': ['xacro>=2']},
    package_data={package_name: ['py.typed']},
    zip_safe=False,
    maintainer='dh_kinematics maintainers',
    maintainer_email='dh-kinematics@example.com',
    description='Denavit-Hartenberg forward and inverse kinematics node for ROS 2.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'dh_kinematics_node = dh_kinematics.ros.main:main',
            'demo_joint_states = dh_kinematics.ros.demo:main',
            'dh-kinematics = dh_kinematics.cli:main',
        ],
    },
)
