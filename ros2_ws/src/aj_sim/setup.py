from glob import glob

from setuptools import find_packages, setup

package_name = 'aj_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # The C substep kernel's source, built on first use (aj_sim/native.py).
    package_data={package_name: ['dynamics_kernel.c']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/worlds', glob('config/worlds/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Actor-Judge developers',
    maintainer_email='maintainers@actor-judge.invalid',
    description='Simulated UAV in a building interior: world, dynamics, sensors, battery, rewards; the env node.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'env = aj_sim.ros.env_node:main',
        ],
        # Gymnasium's plugin group (read by Gymnasium releases that load plugins; the pinned
        # 1.4 does not: import aj_sim.gym_env, or make 'aj_sim.gym_env:aj/UavNav-v0').
        'gymnasium.envs': [
            'aj_sim = aj_sim.gym_env:register_envs',
        ],
    },
)
