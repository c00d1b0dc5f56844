"""ament_python package definition of dh_kinematics."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'dh_kinematics'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench', 'bench.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*')),
        # dh-kinematics on the PATH once the workspace is sourced (colcon adds bin/)
        ('bin', ['scripts/dh-kinematics']),
    ],
    install_requires=['setuptools', 'numpy', 'numba', 'PyYAML'],
    package_data={package_name: ['py.typed']},
    zip_safe=True,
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
