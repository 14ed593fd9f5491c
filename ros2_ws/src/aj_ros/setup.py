from setuptools import find_packages, setup

package_name = 'aj_ros'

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
    description='The node infrastructure every actor-judge node shares: entry point, parameters, executors, QoS, record messages.',
    license='Apache-2.0',
    tests_require=['pytest'],
)
