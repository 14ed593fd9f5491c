from glob import glob

from setuptools import find_packages, setup

package_name = 'aj_judge'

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
    description='The actor-judge safety filter (Algorithm 1, Eq. 4) as a library and as a node for any level.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'judge = aj_judge.ros.judge_node:main',
        ],
    },
)
