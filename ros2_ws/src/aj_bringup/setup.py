from glob import glob

from setuptools import find_packages, setup

package_name = 'aj_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/sweeps', glob('config/sweeps/*.yaml')),
        ('share/' + package_name + '/config/tune', glob('config/tune/*.yaml')),
        ('share/' + package_name + '/config/foxglove', glob('config/foxglove/*.json')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Actor-Judge developers',
    maintainer_email='maintainers@actor-judge.invalid',
    description='Graph supervisor, batch runner, experiments, sweeps, benchmarks, presets and the aj command line.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'aj = aj_bringup.cli:main',
            # The recorder and replay under their names from before aj_bag (the same mains as
            # `ros2 run aj_bag recorder` / `replay`), so existing `ros2 run aj_bringup` lines work.
            'recorder = aj_bag.ros.recorder_node:main',
            'replay = aj_bag.ros.replay:main',
        ],
    },
)
