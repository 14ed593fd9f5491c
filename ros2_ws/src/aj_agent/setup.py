from glob import glob

from setuptools import find_packages, setup

package_name = 'aj_agent'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Actor-Judge developers',
    maintainer_email='maintainers@actor-judge.invalid',
    description='Random, flat SARSA and HAM-style hierarchical (root, strategist, tactician) agents and their nodes.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'random = aj_agent.ros.random_node:main',
            'flat = aj_agent.ros.flat_node:main',
            'tactician = aj_agent.ros.tactician_node:main',
            'strategist = aj_agent.ros.strategist_node:main',
            'root = aj_agent.ros.root_node:main',
        ],
    },
)
