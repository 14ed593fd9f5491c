from setuptools import find_packages, setup

package_name = 'aj_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Actor-Judge developers',
    maintainer_email='maintainers@actor-judge.invalid',
    description='Bags: MCAP writer, reader and reindex, the recorder node and bag replay.',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'recorder = aj_bag.ros.recorder_node:main',
            'replay = aj_bag.ros.replay:main',
        ],
    },
)
